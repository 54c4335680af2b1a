"""The twist term (design §3.6–3.7): √w_rot (θ_r − θ_target), the robot tripod's turn since the
latched reference against the target angle, θ_r = a_refᵀ log(R_T R_refᵀ) (palm coordinates) with R_T
the oriented tool frame. One row. Reads the oriented tripod. Parameters: θ_target, R_ref (9,
row-major), a_ref (3), √w_rot."""

from __future__ import annotations

from typing import Any

import numpy as np

from dextwist.geometry.batch import log3_batch
from dextwist.geometry.so3 import Jlog3, log3
from dextwist.geometry.symbolic import log3_sym, sym_dot
from dextwist.objectives.terms.base import BatchKinematics, Kinematics, ReferenceTerm, SymbolicKinematics


class TwistRotation(ReferenceTerm):
    """Attributes: ``ref`` (the latched :class:`~dextwist.objectives.twist.TwistReference`: R_ref,
    a_ref), ``theta_target`` (rad), ``weight`` w_rot (per rad²)."""

    name = "rotation"
    n_rows, n_params = 1, 14
    needs_tripod = True

    def __init__(self, weight: float) -> None:
        super().__init__(weight)
        self.theta_target = 0.0

    def residual(self, kin: Kinematics, x: np.ndarray, r: np.ndarray) -> None:
        R = kin.tripod.R @ self.ref.R_ref.T
        r[0] = self.sw * (float(self.ref.a_ref @ log3(R)) - self.theta_target)

    def jacobian(self, kin: Kinematics, x: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        T, a_ref = kin.tripod, self.ref.a_ref
        R = T.R @ self.ref.R_ref.T
        r[0] = self.sw * (float(a_ref @ log3(R)) - self.theta_target)
        dth = a_ref @ Jlog3(R) @ R.T @ T.tri.jac.dw  # (9,): dθ_r / d(stacked tips)
        J[0] = self.sw * (dth @ T.J)

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray, r: np.ndarray) -> None:
        th = log3_batch(kin.tripod[3] @ self.ref.R_ref.T) @ self.ref.a_ref
        r[:, 0] = self.sw * (th - self.theta_target)

    def params(self, p: np.ndarray) -> None:
        p[0] = self.theta_target
        p[1:10] = self.ref.R_ref.ravel()
        p[10:13] = self.ref.a_ref
        p[13] = self.sw

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        import casadi as ca

        R_ref = ca.reshape(p[1:10], 3, 3).T  # row-major in p
        th = sym_dot(p[10:13], log3_sym(ca.mtimes(kin.tripod["R"], R_ref.T)))
        return p[13] * (th - p[0])
