"""The axis term (design §3.7): √w_axis (a × a_ref), the robot tripod's oriented normal kept along
the latched screw axis. Three rows. Reads the oriented tripod. Parameters: a_ref (3), √w_axis."""

from __future__ import annotations

from typing import Any

import numpy as np

from dextwist.geometry.symbolic import sym_cross
from dextwist.geometry.tripod import cross
from dextwist.objectives.terms.base import BatchKinematics, Kinematics, ReferenceTerm, SymbolicKinematics


class AxisAlignment(ReferenceTerm):
    """Attributes: ``ref`` (the latched reference: a_ref (3,) unit, and the normal's sign),
    ``weight`` w_axis (per unit²)."""

    name = "axis"
    n_rows, n_params = 3, 4
    needs_tripod = True

    def residual(self, kin: Kinematics, x: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sw * cross(kin.tripod.a, self.ref.a_ref)

    def jacobian(self, kin: Kinematics, x: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        T, ref = kin.tripod, self.ref
        r[:] = self.sw * cross(T.a, ref.a_ref)
        da = ref.sign * T.tri.jac.da  # of the oriented normal
        a = ref.a_ref
        a_x = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        J[:] = self.sw * (-a_x @ da @ T.J)  # d(a × a_ref) = −[a_ref]× da

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray, r: np.ndarray) -> None:
        r[:] = self.sw * np.cross(kin.tripod[1], self.ref.a_ref)

    def params(self, p: np.ndarray) -> None:
        p[0:3] = self.ref.a_ref
        p[3] = self.sw

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        return p[3] * sym_cross(kin.tripod["a"], p[0:3])
