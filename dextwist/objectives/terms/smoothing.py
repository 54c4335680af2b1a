"""The smoothing term: √β (q − q_prev), every joint pulled toward the previous command (per rad²).
Parameters: q_prev (n), √β."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dextwist.objectives.terms.base import Kinematics, Term


class Smoothing(Term):
    """n rows. Attributes: ``q_prev`` (n,) rad, ``beta`` (per rad²)."""

    name = "smoothing"

    def __init__(self, n: int, beta: float, q_prev: np.ndarray) -> None:
        self.n, self.beta = n, float(beta)
        self.sqrt_beta = math.sqrt(self.beta)
        self._jac = self.sqrt_beta * np.eye(n)
        self.q_prev = q_prev
        self.n_rows, self.n_params = n, n + 1

    def residual(self, kin: Kinematics, q: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sqrt_beta * (q - self.q_prev)

    def jacobian(self, kin: Kinematics, q: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        r[:] = self.sqrt_beta * (q - self.q_prev)
        J[:] = self._jac

    def params(self, p: np.ndarray) -> None:
        p[: self.n] = self.q_prev
        p[self.n] = self.sqrt_beta

    def symbolic(self, P: list[Any], q: Any, p: Any) -> Any:
        return p[self.n] * (q - p[: self.n])

    def structure(self) -> tuple:
        return (self.name, self.n)
