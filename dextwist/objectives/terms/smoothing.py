"""The smoothing term: √β (x − x_prev), every variable pulled toward a reference (per unit²): the
vector stage's joints toward the previous command (β per rad²), the twist stage's refinement δ toward
0, the nominal pose (its regularisation w_reg). Parameters: x_prev (n), √β."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dextwist.objectives.terms.base import BatchKinematics, Kinematics, SymbolicKinematics, Term


class Smoothing(Term):
    """n rows. Attributes: ``q_prev`` (n,) the reference, ``beta`` (the weight)."""

    name = "smoothing"

    def __init__(self, n: int, beta: float, q_prev: np.ndarray) -> None:
        self.n, self.beta = n, float(beta)
        self.sqrt_beta = math.sqrt(self.beta)
        self._jac = self.sqrt_beta * np.eye(n)
        self.q_prev = q_prev
        self.n_rows, self.n_params = n, n + 1

    def residual(self, kin: Kinematics, x: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sqrt_beta * (x - self.q_prev)

    def jacobian(self, kin: Kinematics, x: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        r[:] = self.sqrt_beta * (x - self.q_prev)
        J[:] = self._jac

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sqrt_beta * (X - self.q_prev)

    def params(self, p: np.ndarray) -> None:
        p[: self.n] = self.q_prev
        p[self.n] = self.sqrt_beta

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        return p[self.n] * (x - p[: self.n])

    def structure(self) -> tuple:
        return (self.name, self.n)
