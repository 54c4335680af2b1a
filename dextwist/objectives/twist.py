"""The twist objective (design §3.7) over the tripod joints' residual δ = q − q_nominal.

r(δ) = [√w_rot (θ_r − θ_target); √w_conn (e − squeeze·e_ref); √w_axis (a × a_ref);
        √w_pos (c − c_ref); √w_reg δ]
with θ_r(q) = a_refᵀ log(R_T(q) R_refᵀ) (palm coordinates, §3.6). The last block (w_reg, small) keeps
the problem well posed on the joints the task leaves free and pulls toward the nominal pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dextwist.errors import ConfigError, DegenerateTripodError
from dextwist.geometry.batch import log3_batch, tripod_batch
from dextwist.geometry.so3 import Jlog3, log3
from dextwist.geometry.tripod import TRIPOD_ROLES, Tripod, cross, tripod_from_stack
from dextwist.objectives.base import Objective
from dextwist.robot.model import RobotHand

_FLIP = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class TwistWeights:
    """Weights of the twist objective (units: per rad², per m², per (unit)², per m², per rad²)."""

    w_rot: float = 1.0
    w_conn: float = 2000.0
    w_axis: float = 10.0
    w_pos: float = 2000.0
    w_reg: float = 1e-3
    squeeze: float = 1.0

    def __post_init__(self) -> None:
        for k in ("w_rot", "w_conn", "w_axis", "w_pos", "w_reg"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < math.inf:
                raise ConfigError(f"twist.weights.{k} must be a finite number ≥ 0, got {v!r}")
        s = self.squeeze
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 < s < math.inf:
            raise ConfigError(f"twist.weights.squeeze must be a finite number > 0, got {s!r}")


@dataclass
class TwistReference:
    """What is latched at activation: tool frame, axis, closure and centroid in the robot palm frame."""

    R_ref: np.ndarray
    a_ref: np.ndarray
    e_ref: np.ndarray
    c_ref: np.ndarray
    sign: float  # +1 or −1: orientation of the tripod normal chosen by the palm normal


def oriented(tri: Tripod, sign: float) -> tuple[np.ndarray, np.ndarray]:
    """Axis (3,) and tool frame (3, 3) of a tripod with its normal multiplied by ``sign``."""
    if sign > 0:
        return tri.normal, tri.R_tool
    return -tri.normal, tri.R_tool @ _FLIP


class TwistObjective(Objective):
    """Residual refinement of the tripod joints toward a target twist.

    Args:
        hand: the robot; joints: indices into q of the refined joints (the tripod's).
        weights: the objective's weights.
    """

    def __init__(self, hand: RobotHand, joints: np.ndarray, weights: TwistWeights | None = None) -> None:
        self.hand = hand
        self.idx = np.asarray(joints, dtype=int)
        self.n_var = len(self.idx)
        self.weights = weights or TwistWeights()
        self._fids = [hand.tip_fids[r] for r in TRIPOD_ROLES]
        self.ref: TwistReference | None = None
        self.theta_target = 0.0
        self.q_nominal = hand.neutral()

    # ---- robot tripod ------------------------------------------------------------------------
    def tripod(self, q: np.ndarray, jacobian: bool = False) -> tuple[Tripod, np.ndarray | None]:
        """Robot tripod at q and, with ``jacobian``, the stacked tip Jacobian (9, n)."""
        if jacobian:
            P, J = self.hand.frame_jacobians(q, self._fids)
            return tripod_from_stack(P, jacobian=True), J.reshape(9, -1)
        return tripod_from_stack(self.hand.frame_positions(q, self._fids)), None

    def latch(self, q: np.ndarray) -> TwistReference:
        """Latch the references from configuration q; raises DegenerateTripodError if degenerate."""
        tri, _ = self.tripod(q)
        if tri.degenerate:
            raise DegenerateTripodError("the robot tripod is degenerate at activation")
        sign = 1.0 if tri.normal @ self.hand.desc.palm_normal >= 0 else -1.0
        a, R = oriented(tri, sign)
        self.ref = TwistReference(R.copy(), a.copy(), tri.closure.copy(), tri.centroid.copy(), sign)
        return self.ref

    def set_target(self, theta_target: float, q_nominal: np.ndarray) -> None:
        """Twist (rad) to realise relative to the reference, and the nominal configuration (n,)."""
        self.theta_target = float(theta_target)
        self.q_nominal = np.asarray(q_nominal, dtype=float)

    def q_of(self, delta: np.ndarray) -> np.ndarray:
        """Full configuration for a residual δ on the refined joints."""
        q = self.q_nominal.copy()
        q[self.idx] += delta
        return q

    def theta(self, q: np.ndarray) -> float:
        """θ_r(q) (rad): turning of the robot tripod since the reference, about a_ref."""
        return self.measure(q)[0]

    def measure(self, q: np.ndarray) -> tuple[float, Tripod]:
        """θ_r(q) (rad, 0 when degenerate) and the robot tripod at q."""
        tri, _ = self.tripod(q)
        if tri.degenerate or self.ref is None:
            return 0.0, tri
        _, R = oriented(tri, self.ref.sign)
        return float(self.ref.a_ref @ log3(R @ self.ref.R_ref.T)), tri

    def axis_deviation(self, q: np.ndarray) -> float:
        """arccos|a(q)ᵀ a_ref| (rad)."""
        tri, _ = self.tripod(q)
        if tri.degenerate or self.ref is None:
            return float("nan")
        return math.acos(min(abs(float(tri.normal @ self.ref.a_ref)), 1.0))

    # ---- residuals ---------------------------------------------------------------------------
    def _parts(self, delta: np.ndarray, jacobian: bool):
        if self.ref is None:
            raise RuntimeError("TwistObjective.latch() must be called before solving")
        w = self.weights
        q = self.q_of(delta)
        tri, JP = self.tripod(q, jacobian)
        ref = self.ref
        if tri.degenerate:
            # far from any sensible grip; a large constant residual pushes the solver back
            r = np.full(10 + self.n_var, 1.0)
            return r, (np.zeros((len(r), self.n_var)) if jacobian else None)
        a, R_T = oriented(tri, ref.sign)
        R = R_T @ ref.R_ref.T
        th = float(ref.a_ref @ log3(R))
        s = np.sqrt([w.w_rot, w.w_conn, w.w_axis, w.w_pos, w.w_reg])
        r = np.concatenate(
            [
                [s[0] * (th - self.theta_target)],
                s[1] * (tri.closure - w.squeeze * ref.e_ref),
                s[2] * cross(a, ref.a_ref),
                s[3] * (tri.centroid - ref.c_ref),
                s[4] * delta,
            ]
        )
        if not jacobian:
            return r, None
        jac = tri.jac
        Jq = JP[:, self.idx]  # (9, k)
        da = ref.sign * jac.da
        a_x = np.array(
            [
                [0.0, -ref.a_ref[2], ref.a_ref[1]],
                [ref.a_ref[2], 0.0, -ref.a_ref[0]],
                [-ref.a_ref[1], ref.a_ref[0], 0.0],
            ]
        )
        dth = ref.a_ref @ Jlog3(R) @ R.T @ jac.dw  # (9,)
        J = np.vstack(
            [
                s[0] * (dth @ Jq)[None, :],
                s[1] * (jac.de @ Jq),
                s[2] * (-a_x @ da @ Jq),
                s[3] * (jac.dc @ Jq),
                s[4] * np.eye(self.n_var),
            ]
        )
        return r, J

    def residual(self, delta: np.ndarray) -> np.ndarray:
        return self._parts(delta, False)[0]

    def residual_batch(self, deltas: np.ndarray) -> np.ndarray:
        """Residuals (B, m) of many residuals δ (B, k) at once (for derivative-free backends)."""
        ref, w = self.ref, self.weights
        B = len(deltas)
        Q = np.repeat(self.q_nominal[None], B, axis=0)
        Q[:, self.idx] += deltas
        P = np.array([self.hand.frame_positions(q, self._fids) for q in Q])
        c, a, e, R_T, deg = tripod_batch(P)
        if ref.sign < 0:
            a, R_T = -a, R_T @ _FLIP
        R = R_T @ ref.R_ref.T
        th = log3_batch(R) @ ref.a_ref
        s = np.sqrt([w.w_rot, w.w_conn, w.w_axis, w.w_pos, w.w_reg])
        r = np.concatenate(
            [
                s[0] * (th - self.theta_target)[:, None],
                s[1] * (e - w.squeeze * ref.e_ref),
                s[2] * np.cross(a, ref.a_ref),
                s[3] * (c - ref.c_ref),
                s[4] * deltas,
            ],
            axis=1,
        )
        r[deg] = 1.0
        return r

    def residual_jacobian(self, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r, J = self._parts(delta, True)
        return r, J
