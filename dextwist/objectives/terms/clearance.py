"""The release clearance term (design §3.11; :class:`dextwist.pipeline.grip.GripConfig`):
√w max(0, ρ − ‖(I − a aᵀ)(p_i(q) − o)‖) per tripod tip i, a one-sided pull of each tip out of the
cylinder of radius ρ about the line through o along a; weight 0 when off. Frames: the three tripod
tips. Parameters: a (3), o (3), ρ, √w."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dextwist.objectives.terms.base import Kinematics, SymbolicKinematics, Term, sym_dot


class RegraspClearance(Term):
    """Attributes: ``axis`` (3,) unit, ``point`` (3,) m, ``radius`` (m), ``weight`` (per m²)."""

    name = "clearance"
    n_rows, n_params = 3, 8

    def __init__(self, tri: np.ndarray) -> None:
        self.tri = np.asarray(tri, dtype=int)
        self.axis = np.array([0.0, 0.0, 1.0])
        self.point = np.zeros(3)
        self.radius = 0.0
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
            Pt = kin.P[self.tri]
            for i in range(3):
                v = Pr @ (Pt[i] - self.point)
                d = math.sqrt(float(v @ v))
                if d < self.radius:
                    r[i] = sw * (self.radius - d)
                    if J is not None and d > 1e-9:
                        J[i] = -sw * (v / d) @ Pr @ kin.JP[self.tri[i]]

    def params(self, p: np.ndarray) -> None:
        p[:3], p[3:6], p[6], p[7] = self.axis, self.point, self.radius, math.sqrt(self.weight)

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        import casadi as ca

        P = kin.P

        a, o, rho, sw = p[0:3], p[3:6], p[6], p[7]
        rows = []
        for i in self.tri.tolist():
            v = P[i] - o
            v = v - a * sym_dot(a, v)
            rows.append(sw * ca.fmax(0.0, rho - ca.sqrt(ca.fmax(sym_dot(v, v), 1e-24))))
        return ca.vertcat(*rows)

    def structure(self) -> tuple:
        return (self.name, tuple(self.tri.tolist()))
