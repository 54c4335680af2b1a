"""`RobotHand`: a robot hand over Pinocchio — fingertips in the palm frame, their Jacobians, limits.

All positions are in the robot palm frame (metres); joint vectors ``q`` (n,) follow the Pinocchio
model's order, named by :attr:`RobotHand.joint_names`. Only revolute/prismatic (1-DoF) joints are
supported; the palm frame must be fixed to the model root (a hand, not a whole arm).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from dextwist.errors import RobotDescriptionError
from dextwist.robot.description import RobotDescription, load_description

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
DEFAULT_VELOCITY_LIMIT = 2.0 * np.pi  # rad/s, where neither the role file nor the URDF gives one


class RobotHand:
    """Kinematics of one robot hand, configured by its role file."""

    def __init__(self, desc: RobotDescription) -> None:
        self.desc = desc
        self.model = pin.buildModelFromUrdf(str(desc.urdf))
        if self.model.nq != self.model.nv:
            raise RobotDescriptionError(f"{desc.urdf.name}: only 1-DoF joints are supported")
        self.data = self.model.createData()
        self.n = self.model.nq
        self.joint_names: tuple[str, ...] = tuple(self.model.names[1:])
        self.q_lower = np.asarray(self.model.lowerPositionLimit, dtype=float).copy()
        self.q_upper = np.asarray(self.model.upperPositionLimit, dtype=float).copy()
        if not (np.all(np.isfinite(self.q_lower)) and np.all(np.isfinite(self.q_upper))):
            raise RobotDescriptionError(f"{desc.urdf.name}: every joint needs finite limits")
        self.v_max = self._velocity_limits(desc)
        self._fid = {f.name: i for i, f in enumerate(self.model.frames)}
        self.palm_fid = self._frame_id(desc.palm_frame)
        if self.model.frames[self.palm_fid].parentJoint != 0:
            raise RobotDescriptionError(f"palm frame {desc.palm_frame!r} must be fixed to the root")
        q0 = self.neutral()
        pin.framesForwardKinematics(self.model, self.data, q0)
        self.T_palm_to_root = self.data.oMf[self.palm_fid].homogeneous.copy()
        self._R_root_to_palm = self.T_palm_to_root[:3, :3].T.copy()
        self._o_palm = self.T_palm_to_root[:3, 3].copy()
        self.tip_fids = {r: self._frame_id(f.tip) for r, f in desc.fingers.items()}
        self.origin_fid = self._frame_id(desc.vector_origin)
        self.mount_fid = self._frame_id(desc.mount_frame)
        self._palm_is_root_aligned = bool(np.allclose(self._R_root_to_palm, np.eye(3), atol=1e-12))

    @classmethod
    def load(cls, name_or_path: str | os.PathLike) -> RobotHand:
        """Load a bundled robot by name (``allegro_right``) or a role file by path."""
        return cls(load_description(name_or_path))

    def _velocity_limits(self, desc: RobotDescription) -> np.ndarray:
        """(n,) joint velocity limits (rad/s): the role file's ``velocity_limit`` (a number, or per
        joint), else the URDF's ``velocity``, else ``DEFAULT_VELOCITY_LIMIT``."""
        v = np.asarray(self.model.velocityLimit, dtype=float).copy()
        v[~(np.isfinite(v) & (v > 0))] = DEFAULT_VELOCITY_LIMIT
        over = desc.velocity_limit
        if isinstance(over, dict):
            for name, x in over.items():
                if name not in self.joint_names:
                    raise RobotDescriptionError(
                        f"velocity_limit names {name!r}, not a joint of {desc.urdf.name}"
                    )
                v[self.joint_names.index(name)] = x
        elif over is not None:
            v[:] = over
        return v

    # ---- names and subsets -------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.desc.name

    def _frame_id(self, name: str) -> int:
        try:
            return self._fid[name]
        except KeyError:
            raise RobotDescriptionError(f"{self.desc.urdf.name} has no frame {name!r}") from None

    def joint_index(self, names: Sequence[str]) -> np.ndarray:
        """Indices into q of the named joints."""
        out = []
        for nm in names:
            if nm not in self.joint_names:
                raise RobotDescriptionError(f"{self.desc.urdf.name} has no joint {nm!r}")
            out.append(self.model.idx_qs[self.model.getJointId(nm)])
        return np.asarray(out, dtype=int)

    def finger_joints(self, roles: Sequence[str]) -> np.ndarray:
        """Indices into q of the joints of the given finger roles, in role order."""
        return self.joint_index([j for r in roles for j in self.desc.fingers[r].joints])

    def neutral(self) -> np.ndarray:
        """Mid-range configuration clipped to the limits (n,)."""
        return np.clip(np.zeros(self.n), self.q_lower, self.q_upper)

    def clip(self, q: np.ndarray) -> np.ndarray:
        """q clipped to the joint limits."""
        return np.minimum(np.maximum(q, self.q_lower), self.q_upper)

    # ---- kinematics --------------------------------------------------------------------------
    def frame_positions(self, q: np.ndarray, fids: Sequence[int]) -> np.ndarray:
        """(k, 3) positions of frames ``fids`` in the palm frame."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, np.asarray(q, dtype=float))
        P = np.array([pin.updateFramePlacement(m, d, f).translation for f in fids])
        if self._palm_is_root_aligned:
            return P - self._o_palm
        return (P - self._o_palm) @ self._R_root_to_palm.T

    def frame_jacobians(self, q: np.ndarray, fids: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Positions (k, 3) in the palm frame and their Jacobians (k, 3, n) with respect to q."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, np.asarray(q, dtype=float))
        P = np.array([pin.updateFramePlacement(m, d, f).translation for f in fids])
        J = np.array([pin.getFrameJacobian(m, d, f, _LWA)[:3] for f in fids])
        if self._palm_is_root_aligned:
            return P - self._o_palm, J
        R = self._R_root_to_palm
        return (P - self._o_palm) @ R.T, np.einsum("ij,kjn->kin", R, J)

    def tips_in_palm(self, q: np.ndarray, roles: Sequence[str]) -> np.ndarray:
        """(k, 3) fingertip positions of the given roles in the palm frame."""
        return self.frame_positions(q, [self.tip_fids[r] for r in roles])

    def tips_jacobian(self, q: np.ndarray, roles: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Fingertips (k, 3) in the palm frame and their Jacobians (k, 3, n)."""
        return self.frame_jacobians(q, [self.tip_fids[r] for r in roles])

    def T_frame_to_palm(self, q: np.ndarray, name: str) -> np.ndarray:
        """(4, 4) pose of a named frame in the palm frame."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        T = pin.updateFramePlacement(self.model, self.data, self._frame_id(name)).homogeneous
        out = np.eye(4)
        out[:3, :3] = self._R_root_to_palm @ T[:3, :3]
        out[:3, 3] = self._R_root_to_palm @ (T[:3, 3] - self._o_palm)
        return out
