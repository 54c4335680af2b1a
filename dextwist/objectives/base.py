"""What an objective is: a residual vector r(x) (m,) with Jacobian J(x) (m, n), so J = ‖r‖².

Objectives know the robot and the targets; they know nothing of solvers. They hand a solver a
:class:`dextwist.solvers.LeastSquaresProblem` through :meth:`Objective.problem`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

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
