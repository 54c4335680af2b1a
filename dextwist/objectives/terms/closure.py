"""The closure term (design §3.7): √w_conn (e − squeeze·e_ref), the robot tripod's pairwise tip
distances (th–ind, th–mid, ind–mid) against the latched ones, scaled by the squeeze factor (below 1:
the grip presses). Three rows. Reads the tripod. Parameters: e_ref (3), squeeze, √w_conn."""

from __future__ import annotations

from typing import Any

import numpy as np

from dextwist.objectives.terms.base import BatchKinematics, Kinematics, ReferenceTerm, SymbolicKinematics


class TripodClosure(ReferenceTerm):
    """Attributes: ``ref`` (the latched reference: e_ref (3,) m), ``weight`` w_conn (per m²),
    ``squeeze`` (> 0)."""

    name = "closure"
    n_rows, n_params = 3, 5
    needs_tripod = True

    def __init__(self, weight: float, squeeze: float) -> None:
        super().__init__(weight)
        self.squeeze = float(squeeze)

    def residual(self, kin: Kinematics, x: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sw * (kin.tripod.tri.closure - self.squeeze * self.ref.e_ref)

    def jacobian(self, kin: Kinematics, x: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        T = kin.tripod
        r[:] = self.sw * (T.tri.closure - self.squeeze * self.ref.e_ref)
        J[:] = self.sw * (T.tri.jac.de @ T.J)

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sw * (kin.tripod[2] - self.squeeze * self.ref.e_ref)

    def params(self, p: np.ndarray) -> None:
        p[0:3] = self.ref.e_ref
        p[3], p[4] = self.squeeze, self.sw

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        return p[4] * (kin.tripod["e"] - p[3] * p[0:3])
