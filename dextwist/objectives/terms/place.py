"""The re-grasp place term (design §3.11; :class:`dextwist.pipeline.grip.GripConfig`):
√w (I − a aᵀ)(c(q) − ĉ), the tripod centroid c against a target ĉ, across the axis a only; weight 0
when off. Frames: the three tripod tips. Parameters: a (3), ĉ (3), √w."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dextwist.objectives.terms.base import Kinematics, SymbolicKinematics, Term, sym_dot


class RegraspPlace(Term):
    """Attributes: ``axis`` (3,) unit, ``target`` (3,) m, ``weight`` (per m²)."""

    name = "place"
    n_rows, n_params = 3, 7

    def __init__(self, tri: np.ndarray) -> None:
        self.tri = np.asarray(tri, dtype=int)
        self.axis = np.array([0.0, 0.0, 1.0])
        self.target = np.zeros(3)
        self.weight = 0.0

    def residual(self, kin: Kinematics, q: np.ndarray, r: np.ndarray) -> None:
        self._rows(kin, r, None)

    def jacobian(self, kin: Kinematics, q: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        self._rows(kin, r, J)

    def _rows(self, kin: Kinematics, r: np.ndarray, J: np.ndarray | None) -> None:
        r[:] = 0.0
        if J is not None:
            J[:] = 0.0
        if self.weight > 0.0:
            a = self.axis
            Pr = np.eye(3) - np.outer(a, a)
            sw = math.sqrt(self.weight)
            r[:] = sw * Pr @ (kin.P[self.tri].mean(axis=0) - self.target)
            if J is not None:
                J[:] = sw * Pr @ kin.JP[self.tri].mean(axis=0)

    def params(self, p: np.ndarray) -> None:
        p[:3], p[3:6], p[6] = self.axis, self.target, math.sqrt(self.weight)

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        P = kin.P
        a, c_t, sw = p[0:3], p[3:6], p[6]
        t0, t1, t2 = (int(i) for i in self.tri)
        u = (P[t0] + P[t1] + P[t2]) / 3.0 - c_t
        return sw * (u - a * sym_dot(a, u))

    def structure(self) -> tuple:
        return (self.name, tuple(self.tri.tolist()))
