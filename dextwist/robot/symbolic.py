"""Symbolic forward kinematics in CasADi, built from a Pinocchio model (design §4).

PyPI's ``pin`` wheel has no ``pinocchio.casadi`` module, so the chain is rebuilt here from what the
model stores: each joint's placement in its parent (``model.jointPlacements``), its type and axis
(``model.joints[i].shortname()``; RX/RY/RZ, RevoluteUnaligned with ``.axis`` — which is how Pinocchio
represents a URDF axis such as ``0 0 -1`` — PX/PY/PZ and PrismaticUnaligned) and each frame's placement
in its parent joint (``model.frames[f].placement``, ``parentJoint``). The result is the same
``oMi = oMparent · jointPlacement · M_joint(q)`` recursion Pinocchio runs, as CasADi expressions of a
symbolic q (SX or MX, (n, 1)); numeric constants stay numeric, so SX graphs lose the structural zeros.

Positions are returned in the robot palm frame, like :class:`dextwist.robot.model.RobotHand`. Coupled
joints are honoured the same way: a locked joint is a constant, a mimic joint's coordinate is
``multiplier · q[primary] + offset``, so CasADi's Jacobians have zero columns for both and the primary's
column carries the mimic joint's motion.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from dextwist.errors import RobotDescriptionError

try:  # casadi is an optional dependency (extra "casadi")
    import casadi as ca
except ModuleNotFoundError:  # pragma: no cover - exercised only without casadi
    ca = None

_UNIT = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_REVOLUTE = {f"JointModelR{a}": u for a, u in zip("XYZ", _UNIT, strict=True)}
_PRISMATIC = {f"JointModelP{a}": u for a, u in zip("XYZ", _UNIT, strict=True)}


def require_casadi() -> Any:
    """The casadi module, or a clear error naming the extra to install."""
    if ca is None:
        from dextwist.errors import SolverError

        raise SolverError("CasADi is not installed: pip install 'dextwist[casadi]' (or casadi>=3.6)")
    return ca


def _clean(a: np.ndarray) -> np.ndarray:
    """Exact zeros for entries that are zero to rounding (|x| < 1e-300 only: nothing is changed)."""
    a = np.array(a, dtype=float)
    a[np.abs(a) < 1e-300] = 0.0
    return a


def _axis_rotation(axis: np.ndarray, c: Any, s: Any) -> Any:
    """Rotation matrix about a unit ``axis`` (numeric) by the angle whose cos/sin are ``c``/``s``.

    Axes that are ± a coordinate axis give the three-entry form directly (Rodrigues would give the
    same values with more operations).
    """
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    nz = np.flatnonzero(np.abs(k) > 0.0)
    if len(nz) == 1 and abs(abs(k[nz[0]]) - 1.0) == 0.0:
        i = int(nz[0])
        sg = float(np.sign(k[i]))
        j, m = (i + 1) % 3, (i + 2) % 3
        rows: list[list[Any]] = [[0.0, 0.0, 0.0] for _ in range(3)]
        rows[i][i] = 1.0
        rows[j][j] = c
        rows[m][m] = c
        rows[m][j] = sg * s
        rows[j][m] = -sg * s
        return ca.blockcat(rows)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    K2 = K @ K
    return ca.DM(np.eye(3)) + s * ca.DM(K) + (1.0 - c) * ca.DM(K2)


class SymbolicKinematics:
    """Forward kinematics of a Pinocchio model as CasADi expressions.

    Args:
        model: a ``pinocchio.Model`` made of 1-DoF joints (revolute or prismatic).
        T_palm_to_root: (4, 4) pose of the palm frame in the model root (``RobotHand.T_palm_to_root``);
            positions are returned in the palm frame. None: the root frame.
    """

    def __init__(
        self,
        model: Any,
        T_palm_to_root: np.ndarray | None = None,
        mimic: Sequence[Any] = (),
        locked: dict[int, float] | None = None,
    ) -> None:
        require_casadi()
        # coordinate i of the chain as (source index or -1, multiplier, offset): q[src]·a + b
        self._coord = {i: (i, 1.0, 0.0) for i in range(int(model.nq))}
        for i, v in (locked or {}).items():
            self._coord[int(i)] = (-1, 0.0, float(v))
        for m in mimic:
            src, a0, b0 = self._coord[int(m.primary)]
            self._coord[int(m.index)] = (src, a0 * m.multiplier, b0 * m.multiplier + m.offset)
        self.model = model
        self.n = int(model.nq)
        T = np.eye(4) if T_palm_to_root is None else np.asarray(T_palm_to_root, dtype=float)
        self._R_root_to_palm = T[:3, :3].T.copy()
        self._o_palm = T[:3, 3].copy()
        self._joints: list[tuple[str, np.ndarray | None, int]] = [("root", None, -1)]
        for i in range(1, model.njoints):
            jm = model.joints[i]
            name = jm.shortname()
            if name in _REVOLUTE:
                self._joints.append(("R", np.array(_REVOLUTE[name]), int(jm.idx_q)))
            elif name in _PRISMATIC:
                self._joints.append(("P", np.array(_PRISMATIC[name]), int(jm.idx_q)))
            elif name == "JointModelRevoluteUnaligned":
                self._joints.append(("R", np.asarray(jm.extract().axis, dtype=float).copy(), int(jm.idx_q)))
            elif name == "JointModelPrismaticUnaligned":
                self._joints.append(("P", np.asarray(jm.extract().axis, dtype=float).copy(), int(jm.idx_q)))
            else:
                raise RobotDescriptionError(
                    f"joint {model.names[i]!r} is a {name}; symbolic kinematics supports revolute "
                    "(RX/RY/RZ/RevoluteUnaligned) and prismatic (PX/PY/PZ/PrismaticUnaligned) joints"
                )
            if jm.nq != 1 or jm.nv != 1:  # pragma: no cover - the types above are all 1-DoF
                raise RobotDescriptionError(f"joint {model.names[i]!r} is not 1-DoF")

    # ---- the recursion -----------------------------------------------------------------------
    def _joint_motion(self, i: int, q: Any) -> tuple[Any, Any]:
        """(R, p) of joint i's motion at its coordinate, as expressions (p None for a revolute)."""
        kind, axis, iq = self._joints[i]
        src, a, b = self._coord[iq]
        if src < 0:
            qi = ca.DM(b)
        elif a == 1.0 and b == 0.0:
            qi = q[src]
        else:
            qi = a * q[src] + b
        if kind == "R":
            return _axis_rotation(axis, ca.cos(qi), ca.sin(qi)), None
        return None, qi * ca.DM(axis)

    def joint_placements(self, q: Any, joints: Sequence[int]) -> dict[int, tuple[Any, Any]]:
        """oMi (R (3, 3), p (3, 1)) in the root frame of the given joints and their ancestors."""
        model = self.model
        need: set[int] = set()
        for j in joints:
            while j > 0 and j not in need:
                need.add(j)
                j = int(model.parents[j])
        out: dict[int, tuple[Any, Any]] = {0: (None, None)}  # None: identity, kept numeric
        for i in sorted(need):  # Pinocchio orders joints so that parents come first
            par = int(model.parents[i])
            M = model.jointPlacements[i]
            Rp, pp = out[par]
            Rj, tj = _clean(M.rotation), _clean(M.translation)
            # oMparent · jointPlacement, with numeric factors multiplied numerically
            if Rp is None:
                R0, p0 = ca.DM(Rj), ca.DM(tj)
            else:
                R0 = ca.mtimes(Rp, ca.DM(Rj))
                p0 = pp + ca.mtimes(Rp, ca.DM(tj))
            Rm, pm = self._joint_motion(i, q)
            if Rm is not None:
                out[i] = (ca.mtimes(R0, Rm), p0)
            else:
                out[i] = (R0, p0 + ca.mtimes(R0, pm))
        return out

    def frame_poses(self, q: Any, fids: Sequence[int]) -> list[tuple[Any, Any]]:
        """Poses (R (3, 3), p (3, 1)) of frames ``fids`` in the palm frame, as expressions of q."""
        model = self.model
        parents = [int(model.frames[f].parentJoint) for f in fids]
        oMi = self.joint_placements(q, parents)
        Rpalm = ca.DM(_clean(self._R_root_to_palm))
        opalm = ca.DM(_clean(self._o_palm))
        out = []
        for f, j in zip(fids, parents, strict=True):
            M = model.frames[f].placement
            Rf, tf = ca.DM(_clean(M.rotation)), ca.DM(_clean(M.translation))
            Ri, pi = oMi[j]
            if Ri is None:
                R, p = Rf, tf
            else:
                R, p = ca.mtimes(Ri, Rf), pi + ca.mtimes(Ri, tf)
            out.append((ca.mtimes(Rpalm, R), ca.mtimes(Rpalm, p - opalm)))
        return out

    def frame_positions(self, q: Any, fids: Sequence[int]) -> list[Any]:
        """Positions (3, 1) of frames ``fids`` in the palm frame, as expressions of q."""
        return [p for _, p in self.frame_poses(q, fids)]

    def function(self, fids: Sequence[int], sym: str = "SX") -> Any:
        """A casadi.Function q (n,) → P (3, k): the frames' positions (columns) in the palm frame."""
        q = getattr(ca, sym).sym("q", self.n)
        P = ca.horzcat(*self.frame_positions(q, fids))
        return ca.Function("frame_positions", [q], [P], ["q"], ["P"])


def hand_kinematics(hand: Any) -> SymbolicKinematics:
    """Symbolic kinematics of a :class:`dextwist.robot.model.RobotHand` (positions in its palm frame)."""
    return SymbolicKinematics(
        hand.model, hand.T_palm_to_root, getattr(hand, "mimic", ()), getattr(hand, "locked", None)
    )
