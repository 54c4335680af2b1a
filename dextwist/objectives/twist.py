"""The twist objective (design §3.7) over the tripod joints' residual δ = q − q_nominal.

r(δ) = [√w_rot (θ_r − θ_target); √w_conn (e − squeeze·e_ref); √w_axis (a × a_ref);
        √w_pos (c − c_ref); √w_reg δ]
with θ_r(q) = a_refᵀ log(R_T(q) R_refᵀ) (palm coordinates, §3.6): a stack of terms
(:mod:`dextwist.objectives.terms`: rotation, closure, axis, centroid, smoothing toward δ = 0). The last
block (w_reg, small) keeps the problem well posed on the joints the task leaves free and pulls toward
the nominal pose. At a degenerate robot tripod every row is 1 and the Jacobian 0 (far from any
sensible grip, a constant residual pushes the solver back).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dextwist.errors import ConfigError, DegenerateTripodError
from dextwist.geometry.batch import tripod_batch
from dextwist.geometry.so3 import log3
from dextwist.geometry.tripod import TRIPOD_ROLES, Tripod, tripod_from_stack
from dextwist.objectives.base import Objective
from dextwist.objectives.terms import (
    AxisAlignment,
    BatchKinematics,
    CentroidHold,
    Kinematics,
    Smoothing,
    SymbolicKinematics,
    TermStack,
    TripodClosure,
    TripodKinematics,
    TwistRotation,
)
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
    """Residual refinement of the tripod joints toward a target twist: a stack of terms over δ.

    Args:
        hand: the robot; joints: indices into q of the refined joints (the tripod's).
        weights: the objective's weights.

    Attributes:
        rotation, closure, axis, centroid, regularisation: the terms (in row order), ``stack`` their
            :class:`~dextwist.objectives.terms.TermStack`.
    """

    def __init__(self, hand: RobotHand, joints: np.ndarray, weights: TwistWeights | None = None) -> None:
        self.hand = hand
        self.idx = np.asarray(joints, dtype=int)
        self.n_var = len(self.idx)
        self.weights = w = weights or TwistWeights()
        self._fids = [hand.tip_fids[r] for r in TRIPOD_ROLES]
        self.rotation = TwistRotation(w.w_rot)
        self.closure = TripodClosure(w.w_conn, w.squeeze)
        self.axis = AxisAlignment(w.w_axis)
        self.centroid = CentroidHold(w.w_pos)
        self.regularisation = Smoothing(self.n_var, w.w_reg, np.zeros(self.n_var))
        self._tripod_terms = (self.rotation, self.closure, self.axis, self.centroid)
        self.stack = TermStack([*self._tripod_terms, self.regularisation], self.n_var)
        self._ref: TwistReference | None = None
        self.q_nominal = hand.neutral()

    @property
    def ref(self) -> TwistReference | None:
        """The latched reference (None before :meth:`latch`); the terms read it."""
        return self._ref

    @ref.setter
    def ref(self, ref: TwistReference | None) -> None:
        self._ref = ref
        for t in self._tripod_terms:
            t.ref = ref

    @property
    def theta_target(self) -> float:
        """The twist (rad) to realise relative to the reference."""
        return self.rotation.theta_target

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
        self.rotation.theta_target = float(theta_target)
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
    def kinematics(self, delta: np.ndarray, jacobian: bool = False) -> Kinematics | None:
        """The terms' kinematics at δ (k,): the tripod tips' positions, the oriented tripod and, with
        ``jacobian``, their Jacobians in δ; None at a degenerate tripod."""
        if self.ref is None:
            raise RuntimeError("TwistObjective.latch() must be called before solving")
        q = self.q_of(delta)
        if jacobian:
            P, JP = self.hand.frame_jacobians(q, self._fids)
            tri = tripod_from_stack(P, jacobian=True)
            J = JP.reshape(9, -1)[:, self.idx]  # (9, k): the stacked tips' Jacobian in δ
        else:
            P, J = self.hand.frame_positions(q, self._fids), None
            tri = tripod_from_stack(P)
        if tri.degenerate:
            return None
        a, R_T = oriented(tri, self.ref.sign)
        JP_x = J.reshape(3, 3, -1) if jacobian else None
        return Kinematics(P, JP_x, TripodKinematics(tri, a, R_T, J))

    def residual(self, delta: np.ndarray) -> np.ndarray:
        kin = self.kinematics(delta, False)
        if kin is None:
            return np.full(self.stack.n_rows, 1.0)
        return self.stack.residual(kin, delta)

    def residual_jacobian(self, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        kin = self.kinematics(delta, True)
        if kin is None:
            return np.full(self.stack.n_rows, 1.0), np.zeros((self.stack.n_rows, self.n_var))
        return self.stack.residual_jacobian(kin, delta)

    def residual_batch(self, deltas: np.ndarray) -> np.ndarray:
        """Residuals (B, m) of many residuals δ (B, k) at once (for derivative-free backends)."""
        if self.ref is None:
            raise RuntimeError("TwistObjective.latch() must be called before solving")
        B = len(deltas)
        Q = np.repeat(self.q_nominal[None], B, axis=0)
        Q[:, self.idx] += deltas
        P = np.array([self.hand.frame_positions(q, self._fids) for q in Q])
        c, a, e, R_T, deg = tripod_batch(P)
        if self.ref.sign < 0:
            a, R_T = -a, R_T @ _FLIP
        r = self.stack.residual_batch(BatchKinematics(P, (c, a, e, R_T, deg)), deltas)
        r[deg] = 1.0
        return r

    # ---- the symbolic form (dextwist.objectives.symbolic) -------------------------------------
    def context_params(self) -> np.ndarray:
        """The parameters of the map δ → kinematics: q_nominal (n), the normal's sign."""
        if self.ref is None:
            raise RuntimeError("TwistObjective.latch() must be called before solving")
        return np.append(self.q_nominal, float(self.ref.sign))

    def symbolic_kinematics(self, x: Any, p: Any, frames: Any) -> SymbolicKinematics:
        """The CasADi twin of the terms' kinematics at δ = x (k, 1) for context parameters p
        (:meth:`context_params`); ``frames``: q → the frame positions (robot.symbolic)."""
        import casadi as ca

        from dextwist.geometry.symbolic import tripod_sym

        n = self.hand.n
        where = {int(j): i for i, j in enumerate(self.idx)}
        q = ca.vertcat(*[p[j] + x[where[j]] if j in where else p[j] for j in range(n)])
        P = frames(q)
        return SymbolicKinematics(P, tripod_sym(P[0], P[1], P[2], p[n]))
