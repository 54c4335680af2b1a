"""The solver contract: bounded nonlinear least squares, knowing nothing of hands (design §4).

minimise ‖r(x)‖² subject to lower ≤ x ≤ upper, starting at x0, each iteration's step bounded by
``step_max`` (per coordinate). Backends receive a :class:`LeastSquaresProblem` and return a
:class:`SolveResult`.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

import numpy as np

from dextwist.errors import ConfigError


@dataclass
class LeastSquaresProblem:
    """One bounded least-squares problem.

    Attributes:
        residual: x (n,) → r (m,).
        residual_jacobian: x → (r (m,), J (m, n)), or None for derivative-free backends.
        x0: starting point (n,), inside the bounds.
        lower, upper: bounds (n,) (joint limits intersected with any residual box).
        step_max: largest change of any coordinate in one iteration (scalar or (n,)).
        symbolic: an AD-ready form for backends that want one (see dextwist.objectives.symbolic).
        key: identifies problems of the same structure (backends may cache per key).
    """

    residual: Callable[[np.ndarray], np.ndarray]
    x0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    residual_jacobian: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
    step_max: float | np.ndarray = 0.1
    symbolic: Any | None = None
    key: str = ""
    residual_batch: Callable[[np.ndarray], np.ndarray] | None = None  # X (B, n) -> R (B, m)

    def cost(self, x: np.ndarray) -> float:
        r = self.residual(x)
        return float(r @ r)


class SolveStatus(str, Enum):
    """How a solve ended (compares equal to its value: ``SolveStatus.CONVERGED == "converged"``).

    ``OK`` (no criterion reported), ``CONVERGED`` (step or decrease under tol), ``MAX_ITER`` (the
    iteration budget ran out), ``STALLED`` (no step lowered the cost), ``NONFINITE`` (the residual was
    not finite: ``x`` is the clipped start), ``FAILED`` (the backend gave up; ``x`` must not be used).
    """

    OK = "ok"
    CONVERGED = "converged"
    MAX_ITER = "max_iter"
    STALLED = "stalled"
    NONFINITE = "nonfinite"
    FAILED = "failed"

    @property
    def usable(self) -> bool:
        """The result's ``x`` may be used (every status but FAILED: the others return a feasible
        iterate, at worst the start)."""
        return self is not SolveStatus.FAILED


@dataclass
class SolveResult:
    """What a backend returns: solution x (n,), cost ‖r(x)‖², iterations used, and a
    :class:`SolveStatus` (a status word is converted; an unknown word becomes FAILED, kept in
    ``info["status_detail"]``)."""

    x: np.ndarray
    cost: float
    iterations: int
    status: SolveStatus = SolveStatus.OK
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.status, SolveStatus):
            try:
                self.status = SolveStatus(self.status)
            except ValueError:
                self.info["status_detail"] = self.status
                self.status = SolveStatus.FAILED

    @property
    def usable(self) -> bool:
        """``x`` may be used: the status allows it and x is finite."""
        return self.status.usable and bool(np.isfinite(self.x).all())


class Solver(ABC):
    """A backend. Subclasses set ``name`` and accept their options as keyword arguments.

    A solver instance may keep warm-start data between calls; give each problem stream its own.
    """

    name: ClassVar[str] = ""
    needs_jacobian: ClassVar[bool] = False
    needs_symbolic: ClassVar[bool] = False
    # option → (lowest, highest) allowed value (None: unbounded); checked by :meth:`check_options`
    option_ranges: ClassVar[dict[str, tuple[float | None, float | None]]] = {}
    # option → the names it may take (or a function giving them, e.g. the QP solvers installed)
    option_choices: ClassVar[dict[str, Collection[str] | Callable[[], Collection[str]]]] = {}

    def __init__(self, **options: Any) -> None:
        self.options = options

    @classmethod
    def option_defaults(cls) -> dict[str, Any] | None:
        """The options the backend's constructor takes, with their defaults (None: a backend that
        does not declare them, taking any keyword)."""
        if cls.__init__ is Solver.__init__:
            return None
        sig = inspect.signature(cls.__init__)
        kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        return {n: p.default for n, p in sig.parameters.items() if n != "self" and p.kind in kinds}

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """A ConfigError naming the option unless every one is known (the valid ones are listed), of
        its default's type (bool, int, number, string), within :attr:`option_ranges` and among
        :attr:`option_choices`."""
        known = cls.option_defaults()
        if known is None:
            return
        bad = sorted(set(options) - set(known))
        if bad:
            raise ConfigError(
                f"unknown option(s) {bad} for solver {cls.name!r}; valid options: {sorted(known)}"
            )
        for k, v in options.items():
            _check_option(cls.name, k, v, known[k], cls.option_ranges.get(k), cls.option_choices.get(k))

    @abstractmethod
    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        """Solve ``problem``; the result is always inside the bounds and finite."""

    def reset(self) -> None:
        """Forget warm-start data."""


def clip_box(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """x clipped into [lower, upper]."""
    return np.minimum(np.maximum(x, lower), upper)


def _check_option(solver: str, k: str, v: Any, default: Any, span: tuple | None, choices: Any = None) -> None:
    where = f"option {k} of solver {solver!r}"
    number = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
    if isinstance(default, bool):
        if not isinstance(v, bool):
            raise ConfigError(f"{where} must be true or false, got {v!r}")
    elif isinstance(default, int):
        if not number or not float(v).is_integer():
            raise ConfigError(f"{where} must be an integer, got {v!r}")
    elif isinstance(default, float):
        if not number or not math.isfinite(v):
            raise ConfigError(f"{where} must be a finite number, got {v!r}")
    elif isinstance(default, str) and not isinstance(v, str) and not (k == "codegen" and isinstance(v, bool)):
        raise ConfigError(f"{where} must be a string, got {v!r}")
    if span is not None and number:
        lo, hi = span
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            span = f"[{lo}, {'inf)' if hi is None else f'{hi}]'}"
            raise ConfigError(f"{where} must be in {span}, got {v!r}")
    if choices is not None and isinstance(v, str):
        names = sorted(choices() if callable(choices) else choices)
        if v not in names:
            raise ConfigError(f"{where} must be one of {names}, got {v!r}")
