"""What an objective is: a residual vector r(x) (m,) with Jacobian J(x) (m, n), so J = ‖r‖².

Objectives know the robot and the targets; they know nothing of solvers. They hand a solver a
:class:`dextwist.solvers.LeastSquaresProblem` (the solver contract) through :func:`build_problem`
(or :meth:`Objective.problem`): the one place that problem is made.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from dextwist.solvers.base import LeastSquaresProblem

_symbolic_form: Any = None


class Objective(ABC):
    """A residual objective over a variable vector x (n,)."""

    n_var: int

    @abstractmethod
    def residual(self, x: np.ndarray) -> np.ndarray:
        """r(x) (m,)."""

    @abstractmethod
    def residual_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r(x) (m,) and its Jacobian (m, n)."""

    def problem(
        self, x0: np.ndarray, lower: np.ndarray, upper: np.ndarray, step_max: float | np.ndarray, key: str
    ) -> LeastSquaresProblem:
        """The bounded least-squares problem of this objective in its current state: see
        :func:`build_problem`."""
        return build_problem(self, x0, lower, upper, step_max, key)

    def cost(self, x: np.ndarray) -> float:
        """‖r(x)‖²."""
        r = self.residual(x)
        return float(r @ r)

    def symbolic(self) -> Any:
        """The AD form for symbolic backends: see :func:`dextwist.objectives.symbolic.symbolic_form`.

        Called lazily by backends that need it (``needs_symbolic``); needs CasADi.
        """
        global _symbolic_form
        if _symbolic_form is None:  # imported on first use (CasADi is optional), then kept
            from dextwist.objectives.symbolic import symbolic_form

            _symbolic_form = symbolic_form
        return _symbolic_form(self)


def build_problem(
    objective: Objective,
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    step_max: float | np.ndarray,
    key: str,
) -> LeastSquaresProblem:
    """The :class:`LeastSquaresProblem` of ``objective`` (its residual, Jacobian, symbolic form and,
    when it has one, batched residual) from ``x0`` (n,) within ``lower``/``upper`` (n,), each
    iteration's step bounded by ``step_max``; ``key`` names the problem stream (backends cache and
    warm-start per key)."""
    return LeastSquaresProblem(
        residual=objective.residual,
        residual_jacobian=objective.residual_jacobian,
        x0=x0,
        lower=lower,
        upper=upper,
        step_max=step_max,
        symbolic=objective.symbolic,
        key=key,
        residual_batch=getattr(objective, "residual_batch", None),
    )
