"""Vector retargeting (design §3.8, AnyTeleop's objective) as residuals over the full q (n,).

J(q) = (1/K) Σ_k L_δ(‖v_k(q) − s·v̂_k‖) + β ‖q − q_prev‖², with L_δ the smooth-L1 (Huber/δ) loss
averaged over the K vectors exactly as dex-retargeting does (n²/(2δ) below δ, n − δ/2 above), with
v_k(q) the vector from the robot's origin frame to fingertip k in the robot palm frame and v̂_k the
human wrist→tip vector, rotated into the robot palm frame. The loss is written as a residual
vector ρ_k = g(‖u‖) u / √K (u = v − s v̂), g(n) = sqrt(L_δ(n))/n, so ‖ρ_k‖² = L_δ(‖u‖)/K exactly
and Gauss-Newton sees a smooth residual.

Pinch terms (DexPilot's idea, design §3.11 lever 1): when the operator pinches, the tip-to-tip
vectors of the tripod (thumb→index, thumb→middle, index→middle) are matched too, at the human's own
size (the object is the same object), weighted by ``pinch_weight`` (0 when not pinching):
√w_p (p_j(q) − p_i(q) − û_ij) for each pair. The rows are always present (weight 0 when off), so the
residual's shape does not change.

Re-grasp terms (with the pinch terms, when the tripod's three fingers are all vector fingers; weight 0
when off, see :class:`dextwist.pipeline.grip.GripConfig`), all in the robot palm frame:
- place: √w_c (I − a aᵀ)(c(q) − ĉ), the tripod centroid c(q) against a target ĉ, across the axis a only
  (the re-grasp closes about the axis where the last grip left the object);
- clear: √w_r max(0, ρ_c − ‖(I − a aᵀ)(p_i(q) − o)‖) per tripod tip i, a one-sided pull of each tip out
  of the cylinder of radius ρ_c about the line through o along a (the released tips keep off the
  object).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.base import Objective
from dextwist.objectives.terms import (
    Kinematics,
    PinchPairs,
    RegraspClearance,
    RegraspPlace,
    Smoothing,
    SymbolicKinematics,
    TermStack,
    TipVectors,
)
from dextwist.robot.model import RobotHand


def smooth_l1(n: np.ndarray, delta: float) -> np.ndarray:
    """Smooth-L1 (Huber/δ) loss of norms ``n`` (≥ 0, m): n²/(2δ) below δ, n − δ/2 above."""
    return np.where(n <= delta, 0.5 * n * n / delta, n - 0.5 * delta)


def _delegate(term: str, attr: str, doc: str) -> property:
    """A property reading and writing ``self.<term>.<attr>`` (a disabled term reads as defaults)."""

    def get(self):
        t = getattr(self, term)
        return getattr(t, attr) if t is not None else _OFF[attr]

    def set(self, value):
        t = getattr(self, term)
        if t is not None:
            setattr(t, attr, value)

    return property(get, set, doc=doc)


_NO_PARAMS = np.zeros(0)
_OFF = {
    "axis": np.array([0.0, 0.0, 1.0]),
    "target": np.zeros(3),
    "point": np.zeros(3),
    "radius": 0.0,
    "weight": 0.0,
}


class VectorObjective(Objective):
    """Origin→fingertip vectors of the robot against scaled human vectors: a stack of terms
    (:mod:`dextwist.objectives.terms`): tip vectors, pinch pairs, re-grasp place and clearance (with
    the pinch terms, when the tripod's fingers are vector fingers), smoothing.

    Args:
        hand: the robot.
        roles: fingers whose vectors are matched (the role file's ``vector.fingers``).
        huber_delta: δ of the smooth-L1 loss (m).
        beta: weight of the smoothing term β‖q − q_prev‖² (per rad²).
        pinch_pairs: pairs of roles whose tip-to-tip vectors the pinch terms match (empty: none).
    """

    def __init__(
        self,
        hand: RobotHand,
        roles: Sequence[str],
        huber_delta: float = 0.02,
        beta: float = 4e-3,
        pinch_pairs: Sequence[tuple[str, str]] = (),
    ) -> None:
        self.hand = hand
        self.roles = tuple(roles)
        for a, b in pinch_pairs:
            if a not in self.roles or b not in self.roles:
                raise ValueError(f"pinch pair ({a}, {b}) needs both fingers among the vector fingers")
        self.pinch_pairs = tuple(pinch_pairs)
        self._pi = np.array([self.roles.index(a) for a, _ in self.pinch_pairs], dtype=int)
        self._pj = np.array([self.roles.index(b) for _, b in self.pinch_pairs], dtype=int)
        self.beta = float(beta)
        self.n_var = hand.n
        self._fids = [hand.tip_fids[r] for r in self.roles] + [hand.origin_fid]
        tri_ok = bool(self.pinch_pairs) and all(r in self.roles for r in TRIPOD_ROLES)
        self._tri = np.array([self.roles.index(r) for r in TRIPOD_ROLES] if tri_ok else [], dtype=int)
        self.tips = TipVectors(len(self.roles), huber_delta)
        self.pinch = PinchPairs(self._pi, self._pj)
        self.place = RegraspPlace(self._tri) if tri_ok else None
        self.clearance = RegraspClearance(self._tri) if tri_ok else None
        self.smoothing = Smoothing(hand.n, self.beta, hand.neutral())
        grip = [self.place, self.clearance] if tri_ok else []
        self.stack = TermStack([self.tips, self.pinch, *grip, self.smoothing], hand.n)

    # the terms' state, under the names the pipeline and the symbolic forms use
    target = _delegate("tips", "target", "targets (K, 3) of the tip vectors (m, robot palm frame)")
    delta = _delegate("tips", "delta", "δ of the smooth-L1 loss (m)")
    _w = _delegate("tips", "w", "factor of the vector rows (1/√K: the mean over the vectors)")
    q_prev = _delegate("smoothing", "q_prev", "the previous command (n,) the smoothing pulls toward")
    pinch_target = _delegate("pinch", "target", "pinch targets (M, 3) (m)")
    pinch_weight = _delegate("pinch", "weight", "weight of the pinch rows (per m²)")
    place_axis = _delegate("place", "axis", "re-grasp place: the axis (3,)")
    place_target = _delegate("place", "target", "re-grasp place: the centroid target (3,) (m)")
    place_weight = _delegate("place", "weight", "re-grasp place: its weight (per m²)")
    clear_axis = _delegate("clearance", "axis", "clearance: the axis (3,)")
    clear_point = _delegate("clearance", "point", "clearance: a point of the axis (3,) (m)")
    clear_radius = _delegate("clearance", "radius", "clearance: the radius (m)")
    clear_weight = _delegate("clearance", "weight", "clearance: its weight (per m²)")

    @property
    def pinch_index_pairs(self) -> tuple[tuple[int, int], ...]:
        """The pinch pairs as (i, j) indices into the vector fingers."""
        return tuple(zip(self._pi.tolist(), self._pj.tolist()))

    def pair_vectors(self, V: np.ndarray) -> np.ndarray:
        """Tip-to-tip vectors (M, 3) of the pinch pairs from origin→tip vectors V (K, 3): V_j − V_i."""
        return V[self._pj] - V[self._pi]

    @property
    def has_grip_rows(self) -> bool:
        """The re-grasp rows (place, clear) are part of the residual."""
        return self.place is not None

    def set_grip_terms(
        self,
        place: tuple[np.ndarray, np.ndarray, float] | None = None,
        clear: tuple[np.ndarray, np.ndarray, float, float] | None = None,
    ) -> None:
        """Re-grasp terms (robot palm frame): ``place`` = (unit axis, centroid target (m), weight per m²),
        ``clear`` = (unit axis, point on it (m), radius (m), weight per m²); None switches a term off."""
        if not self.has_grip_rows:
            return
        if place is None:
            self.place.weight = 0.0
        else:
            self.place.axis, self.place.target = np.asarray(place[0], float), np.asarray(place[1], float)
            self.place.weight = float(place[2])
        if clear is None:
            self.clearance.weight = 0.0
        else:
            c = self.clearance
            c.axis, c.point = np.asarray(clear[0], float), np.asarray(clear[1], float)
            c.radius, c.weight = float(clear[2]), float(clear[3])

    def set_target(
        self,
        v_target_in_palm: np.ndarray,
        q_prev: np.ndarray,
        pinch_target: np.ndarray | None = None,
        pinch_weight: float = 0.0,
    ) -> None:
        """Scaled human vectors (k, 3) in the robot palm frame, the previous command (n,), and the
        pinch targets (len(pinch_pairs), 3) with their weight (per m²)."""
        self.tips.target = np.asarray(v_target_in_palm, dtype=float)
        self.smoothing.q_prev = np.asarray(q_prev, dtype=float)
        if pinch_target is not None:
            self.pinch.target = np.asarray(pinch_target, dtype=float)
        self.pinch.weight = float(pinch_weight)

    def vectors(self, q: np.ndarray) -> np.ndarray:
        """Robot origin→tip vectors (k, 3) in the palm frame."""
        P = self.hand.frame_positions(q, self._fids)
        return P[:-1] - P[-1]

    def kinematics(self, q: np.ndarray, jacobian: bool = False) -> Kinematics:
        """The terms' kinematics at q (n,): the tip and origin frames' positions (and Jacobians)."""
        if jacobian:
            return Kinematics(*self.hand.frame_jacobians(q, self._fids))
        return Kinematics(self.hand.frame_positions(q, self._fids))

    def residual(self, q: np.ndarray) -> np.ndarray:
        return self.stack.residual(self.kinematics(q), q)

    def residual_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.stack.residual_jacobian(self.kinematics(q, True), q)

    def context_params(self) -> np.ndarray:
        """No parameters besides the terms' (x = q)."""
        return _NO_PARAMS

    def symbolic_kinematics(self, x: Any, p: Any, frames: Any) -> SymbolicKinematics:
        """The CasADi twin of the terms' kinematics at q = x (n, 1); ``frames``: q → the frame
        positions (robot.symbolic)."""
        return SymbolicKinematics(frames(x))

    def vector_loss(self, q: np.ndarray) -> float:
        """Mean L_δ(‖v(q) − target‖) (m) over the vectors, without the smoothing term: the loss value
        dex-retargeting reports."""
        return float(smooth_l1(np.linalg.norm(self.vectors(q) - self.target, axis=1), self.delta).mean())
