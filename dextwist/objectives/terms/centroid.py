"""The centroid term (design §3.7): √w_pos (c − c_ref), the robot tripod's centroid held where it was
latched (the object does not travel while it turns). Three rows. Reads the tripod. Parameters: c_ref
(3), √w_pos."""

from __future__ import annotations

from typing import Any

import numpy as np

from dextwist.objectives.terms.base import BatchKinematics, Kinematics, ReferenceTerm, SymbolicKinematics


class CentroidHold(ReferenceTerm):
    """Attributes: ``ref`` (the latched reference: c_ref (3,) m), ``weight`` w_pos (per m²)."""

    name = "centroid"
    n_rows, n_params = 3, 4
    needs_tripod = True

    def residual(self, kin: Kinematics, x: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sw * (kin.tripod.tri.centroid - self.ref.c_ref)

    def jacobian(self, kin: Kinematics, x: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        T = kin.tripod
        r[:] = self.sw * (T.tri.centroid - self.ref.c_ref)
        J[:] = self.sw * (T.tri.jac.dc @ T.J)

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sw * (kin.tripod[0] - self.ref.c_ref)

    def params(self, p: np.ndarray) -> None:
        p[0:3] = self.ref.c_ref
        p[3] = self.sw

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        return p[3] * (kin.tripod["c"] - p[0:3])
