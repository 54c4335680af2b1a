"""The solver contract: bounded nonlinear least squares, knowing nothing of hands (design §4).

minimise ‖r(x)‖² subject to lower ≤ x ≤ upper, starting at x0, each iteration's step bounded by
``step_max`` (per coordinate). Backends receive a :class:`LeastSquaresProblem` and return a
:class:`SolveResult`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np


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


@dataclass
class SolveResult:
    """What a backend returns: solution x (n,), cost ‖r(x)‖², iterations used, and a status word."""

    x: np.ndarray
    cost: float
    iterations: int
    status: str = "ok"
    info: dict[str, Any] = field(default_factory=dict)


class Solver(ABC):
    """A backend. Subclasses set ``name`` and accept their options as keyword arguments.

    A solver instance may keep warm-start data between calls; give each problem stream its own.
    """

    name: ClassVar[str] = ""
    needs_jacobian: ClassVar[bool] = False
    needs_symbolic: ClassVar[bool] = False

    def __init__(self, **options: Any) -> None:
        self.options = options

    @abstractmethod
    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        """Solve ``problem``; the result is always inside the bounds and finite."""

    def reset(self) -> None:
        """Forget warm-start data."""


def clip_box(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """x clipped into [lower, upper]."""
    return np.minimum(np.maximum(x, lower), upper)
