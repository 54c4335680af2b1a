"""`RobotHand`: a robot hand over Pinocchio — fingertips in the palm frame, their Jacobians, limits.

All positions are in the robot palm frame (metres); joint vectors ``q`` (n,) follow the Pinocchio
model's order, named by :attr:`RobotHand.joint_names`, and always hold every joint. Only
revolute/prismatic (1-DoF) joints are supported; the palm frame must be fixed to the model root (a hand,
not a whole arm).

Coupled joints (docs/robot_description.md): a URDF ``<mimic>`` joint follows its primary,
q_m = multiplier · q_p + offset, as Pinocchio reads it (``buildModelFromUrdf(..., mimic=True)``); a joint
the role file locks, or that belongs to no finger, is held at a fixed value. Only the *driven* joints
(:attr:`RobotHand.driven_index`) are free: every kinematic function evaluates at :meth:`complete` (q)
and returns Jacobians whose columns of coupled joints are zero (a mimic joint's motion is folded into
its primary's column), :meth:`clip` returns a complete q, and the primaries' limits are narrowed so that
their mimic joints stay inside their own limits.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from dextwist.errors import RobotDescriptionError
from dextwist.robot.description import RobotDescription, load_description

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
DEFAULT_VELOCITY_LIMIT = 2.0 * np.pi  # rad/s, where neither the role file nor the URDF gives one


class MimicJoint(NamedTuple):
    """q[index] = multiplier · q[primary] + offset (indices into q; rad or m)."""

    name: str
    index: int
    primary: int
    multiplier: float
    offset: float


def read_mimic_joints(urdf: str, joint_names: Sequence[str]) -> tuple[MimicJoint, ...]:
    """The URDF's mimic relations as Pinocchio reads them (``mimic=True``: a ``JointModelMimic`` shares
    its primary's configuration index), as indices into the full q of ``joint_names``. Pinocchio
    refuses a mimic joint that comes before its primary in the tree (the Schunk SVH's finger spread);
    then the URDF's ``<mimic>`` elements are read directly, with the same meaning."""
    try:
        mm = pin.buildModelFromUrdf(urdf, mimic=True)
    except ValueError:
        return _mimic_from_xml(urdf, joint_names)
    by_q = {}
    for i in range(1, mm.njoints):
        j = mm.joints[i]
        if j.shortname() != "JointModelMimic":
            by_q[int(j.idx_q)] = mm.names[i]
    out = []
    for i in range(1, mm.njoints):
        j = mm.joints[i]
        if j.shortname() == "JointModelMimic":
            e = j.extract()
            prim = by_q[int(j.idx_q)]
            out.append(
                MimicJoint(
                    mm.names[i],
                    joint_names.index(mm.names[i]),
                    joint_names.index(prim),
                    float(e.scaling),
                    float(e.offset),
                )
            )
    return tuple(out)


def _mimic_from_xml(urdf: str, joint_names: Sequence[str]) -> tuple[MimicJoint, ...]:
    """``<mimic joint= multiplier= offset=>`` of the URDF (defaults 1, 0), chains folded onto the
    first joint that is not itself a mimic."""
    import xml.etree.ElementTree as ET

    raw: dict[str, tuple[str, float, float]] = {}
    for j in ET.parse(urdf).getroot().iter("joint"):
        m = j.find("mimic")
        if m is not None and j.get("name") in joint_names:
            raw[j.get("name")] = (
                m.get("joint"),
                float(m.get("multiplier", 1.0)),
                float(m.get("offset", 0.0)),
            )
    out = []
    for name, (prim, a, b) in raw.items():
        seen = {name}
        while prim in raw:  # q = a (a2 q2 + b2) + b
            if prim in seen:
                raise RobotDescriptionError(f"{Path(urdf).name}: mimic joints {sorted(seen)} form a loop")
            seen.add(prim)
            p2, a2, b2 = raw[prim]
            prim, a, b = p2, a * a2, a * b2 + b
        if prim not in joint_names:
            raise RobotDescriptionError(
                f"{Path(urdf).name}: mimic joint {name} follows unknown joint {prim!r}"
            )
        out.append(MimicJoint(name, joint_names.index(name), joint_names.index(prim), a, b))
    return tuple(out)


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
        self._setup_coupling()
        self._fid = {f.name: i for i, f in enumerate(self.model.frames)}
        self.palm_fid = self._frame_id(desc.palm_frame)
        moving = self._moving_ancestors(self.model.frames[self.palm_fid].parentJoint)
        if moving:
            raise RobotDescriptionError(
                f"palm frame {desc.palm_frame!r} must be fixed to the root, but joints {moving} move it; "
                f"lock them in the role file ([joints] locked = {{ {moving[0]} = 0.0 }}) or pick a palm "
                "frame nearer the root"
            )
        q0 = self.neutral()
        pin.framesForwardKinematics(self.model, self.data, q0)
        self.T_palm_to_root = self.data.oMf[self.palm_fid].homogeneous.copy()
        self._R_root_to_palm = self.T_palm_to_root[:3, :3].T.copy()
        self._o_palm = self.T_palm_to_root[:3, 3].copy()
        self.tip_fids = {r: self._frame_id(f.tip) for r, f in desc.fingers.items()}
        self.origin_fid = self._frame_id(desc.vector_origin)
        self.mount_fid = self._frame_id(desc.mount_frame)
        self._palm_is_root_aligned = bool(np.allclose(self._R_root_to_palm, np.eye(3), atol=1e-12))

    def _setup_coupling(self) -> None:
        """Mimic relations, locked joints, narrowed limits and the Jacobian map ``_M`` (n, n)."""
        d, names, n = self.desc, self.joint_names, self.n
        self.mimic = read_mimic_joints(str(d.urdf), names)
        mimic_idx = {m.index for m in self.mimic}
        in_fingers = {j for f in d.fingers.values() for j in f.joints} | set(d.driven_joints)
        locked: dict[int, float] = {}
        for i, nm in enumerate(names):
            if nm in d.locked_joints:
                locked[i] = float(d.locked_joints[nm])
            elif nm not in in_fingers and i not in mimic_idx:
                locked[i] = float(np.clip(0.0, self.q_lower[i], self.q_upper[i]))  # not driven: stays put
        for i, v in locked.items():
            if not self.q_lower[i] - 1e-9 <= v <= self.q_upper[i] + 1e-9:
                raise RobotDescriptionError(
                    f"{d.source}: joints.locked {names[i]} = {v} is outside its limits "
                    f"[{self.q_lower[i]:.4g}, {self.q_upper[i]:.4g}]"
                )
        self.locked = locked
        for m in self.mimic:  # narrow the primary's range so that the mimic stays inside its own
            if m.multiplier == 0.0:
                continue
            a, b = sorted(
                (
                    (self.q_lower[m.index] - m.offset) / m.multiplier,
                    (self.q_upper[m.index] - m.offset) / m.multiplier,
                )
            )
            lo, hi = max(self.q_lower[m.primary], a), min(self.q_upper[m.primary], b)
            if lo > hi:
                raise RobotDescriptionError(
                    f"{d.urdf.name}: mimic joint {m.name} cannot stay in its limits for any value of "
                    f"{names[m.primary]}"
                )
            self.q_lower[m.primary], self.q_upper[m.primary] = lo, hi
        for m in self.mimic:
            ends = m.multiplier * np.array([self.q_lower[m.primary], self.q_upper[m.primary]]) + m.offset
            self.q_lower[m.index], self.q_upper[m.index] = ends.min(), ends.max()
        driven = np.ones(n, dtype=bool)
        driven[list(mimic_idx)] = False
        driven[list(locked)] = False
        for m in self.mimic:
            if m.primary in locked:
                driven[m.primary] = False
        self.driven = driven
        self.driven_index = np.flatnonzero(driven)
        self.driven_names = tuple(names[i] for i in self.driven_index)
        self.coupled = bool(self.mimic or locked)
        # dq_complete = M dq: J_eff = J @ M, i.e. J_eff[:, p] = J[:, p] + a J[:, m], coupled columns zero
        M = np.diag(driven.astype(float))
        for m in self.mimic:
            if driven[m.primary]:
                M[m.index, m.primary] = m.multiplier
        self._M = M

    def _moving_ancestors(self, joint: int) -> list[str]:
        """Names of the joints from ``joint`` up to the root that the solvers may move (not locked)."""
        out = []
        while joint > 0:
            if self.model.idx_qs[joint] not in self.locked:
                out.append(self.model.names[joint])
            joint = int(self.model.parents[joint])
        return out

    @property
    def coupling_key(self) -> tuple:
        """A hashable summary of the coupling (mimic relations and locked values), for caches."""
        return (self.mimic, tuple(sorted(self.locked.items())))

    def complete(self, q: np.ndarray) -> np.ndarray:
        """q (n,) with the locked joints at their values and each mimic joint at its primary's formula."""
        if not self.coupled:
            return np.asarray(q, dtype=float)
        q = np.array(q, dtype=float)
        for i, v in self.locked.items():
            q[i] = v
        for m in self.mimic:
            q[m.index] = m.multiplier * q[m.primary] + m.offset
        return q

    def expand(self, q_driven: np.ndarray) -> np.ndarray:
        """The full, consistent q (n,) from the driven joints' values (len(driven_index),)."""
        q = self.neutral()
        q[self.driven_index] = q_driven
        return self.complete(q)

    def couple_jacobian(self, J: np.ndarray) -> np.ndarray:
        """A Jacobian (..., n) over the free coordinates q with respect to the coupled q: coupled joints'
        columns are zero, a mimic joint's column is added to its primary's (times the multiplier)."""
        return J @ self._M if self.coupled else J

    @classmethod
    def load(cls, name_or_path: str | os.PathLike, *, check: bool = True) -> RobotHand:
        """Load a bundled robot by name (``allegro_right``) or a role file by path.

        With ``check`` (the default) a role file whose conventions contradict its kinematics (``hand``,
        ``palm_normal`` or ``R_operator_to_palm``: :func:`dextwist.robot.conventions.check_conventions`)
        is refused with a :class:`RobotDescriptionError` that names the fix; ``dextwist hand`` loads
        with ``check=False`` to print the whole report.
        """
        hand = cls(load_description(name_or_path))
        if check:
            from dextwist.robot.conventions import check_conventions  # (it imports this module)

            errors = check_conventions(hand).errors
            if errors:
                raise RobotDescriptionError(
                    f"role file {hand.desc.source}: {'; '.join(errors)} (`dextwist hand "
                    f"{hand.desc.source}` prints the whole convention report)"
                )
        return hand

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
        """Indices into q of the driven joints of the given finger roles, in role order (mimic and
        locked joints, which the solvers do not move, are left out)."""
        idx = self.joint_index([j for r in roles for j in self.desc.fingers[r].joints])
        return idx[self.driven[idx]]

    def neutral(self) -> np.ndarray:
        """Zero clipped to the limits, coupled joints completed (n,)."""
        return self.complete(np.clip(np.zeros(self.n), self.q_lower, self.q_upper))

    def clip(self, q: np.ndarray) -> np.ndarray:
        """q clipped to the joint limits and completed (locked values, mimic formulas)."""
        return self.complete(np.minimum(np.maximum(q, self.q_lower), self.q_upper))

    # ---- kinematics --------------------------------------------------------------------------
    def frame_positions(self, q: np.ndarray, fids: Sequence[int]) -> np.ndarray:
        """(k, 3) positions of frames ``fids`` in the palm frame."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.complete(q))
        P = np.array([pin.updateFramePlacement(m, d, f).translation for f in fids])
        if self._palm_is_root_aligned:
            return P - self._o_palm
        return (P - self._o_palm) @ self._R_root_to_palm.T

    def frame_jacobians(self, q: np.ndarray, fids: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Positions (k, 3) in the palm frame and their Jacobians (k, 3, n) with respect to q."""
        m, d = self.model, self.data
        pin.computeJointJacobians(m, d, self.complete(q))
        P = np.array([pin.updateFramePlacement(m, d, f).translation for f in fids])
        J = self.couple_jacobian(np.array([pin.getFrameJacobian(m, d, f, _LWA)[:3] for f in fids]))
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
        pin.forwardKinematics(self.model, self.data, self.complete(q))
        T = pin.updateFramePlacement(self.model, self.data, self._frame_id(name)).homogeneous
        out = np.eye(4)
        out[:3, :3] = self._R_root_to_palm @ T[:3, :3]
        out[:3, 3] = self._R_root_to_palm @ (T[:3, 3] - self._o_palm)
        return out
