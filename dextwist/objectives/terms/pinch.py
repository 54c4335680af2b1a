"""The pinch term (DexPilot's idea, design §3.11 lever 1): tip-to-tip vectors of pairs of fingertips
against targets, √w (p_j − p_i − û_ij) per pair; weight 0 when the operator does not pinch (the rows
stay, so the residual's shape does not change).

Frames: indices i, j into the stack's frame positions. Parameters: the targets (M·3), √w.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dextwist.objectives.terms.base import Kinematics, SymbolicKinematics, Term


class PinchPairs(Term):
    """M pairs (i, j) of frames. Attributes: ``target`` (M, 3) m, ``weight`` (per m²)."""

    name = "pinch"

    def __init__(self, pi: np.ndarray, pj: np.ndarray) -> None:
        self.pi, self.pj = np.asarray(pi, dtype=int), np.asarray(pj, dtype=int)
        m = len(self.pi)
        self.n_rows, self.n_params = 3 * m, 3 * m + 1
        self.target = np.zeros((m, 3))
        self.weight = 0.0

    def residual(self, kin: Kinematics, q: np.ndarray, r: np.ndarray) -> None:
        if self.n_rows:
            P = kin.P
            r[:] = (math.sqrt(self.weight) * (P[self.pj] - P[self.pi] - self.target)).ravel()

    def jacobian(self, kin: Kinematics, q: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        if self.n_rows:
            P, JP = kin.P, kin.JP
            sp = math.sqrt(self.weight)
            r[:] = (sp * (P[self.pj] - P[self.pi] - self.target)).ravel()
            J[:] = (sp * (JP[self.pj] - JP[self.pi])).reshape(self.n_rows, -1)

    def params(self, p: np.ndarray) -> None:
        p[: self.n_rows] = self.target.ravel()
        p[self.n_rows] = math.sqrt(self.weight)

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        import casadi as ca

        P = kin.P

        sw = p[self.n_rows]
        rows = [sw * (P[j] - P[i] - p[3 * t : 3 * t + 3]) for t, (i, j) in enumerate(zip(self.pi, self.pj))]
        return ca.vertcat(*rows)

    def structure(self) -> tuple:
        return (self.name, tuple(self.pi.tolist()), tuple(self.pj.tolist()))
