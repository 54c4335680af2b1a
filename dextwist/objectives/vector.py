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

import math
from collections.abc import Sequence

import numpy as np

from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.base import Objective
from dextwist.robot.model import RobotHand


def smooth_l1(n: np.ndarray, delta: float) -> np.ndarray:
    """Smooth-L1 (Huber/δ) loss of norms ``n`` (≥ 0, m): n²/(2δ) below δ, n − δ/2 above."""
    return np.where(n <= delta, 0.5 * n * n / delta, n - 0.5 * delta)


class VectorObjective(Objective):
    """Origin→fingertip vectors of the robot against scaled human vectors.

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
        self.pinch_target = np.zeros((len(self.pinch_pairs), 3))
        self.pinch_weight = 0.0
        self.delta = float(huber_delta)
        self.beta = float(beta)
        self.n_var = hand.n
        self._fids = [hand.tip_fids[r] for r in self.roles] + [hand.origin_fid]
        self.target = np.zeros((len(self.roles), 3))
        self.q_prev = hand.neutral()
        self._smooth_jac = np.sqrt(self.beta) * np.eye(self.n_var)
        self._w = 1.0 / math.sqrt(len(self.roles))  # mean over the vectors
        self._sb = math.sqrt(self.beta)
        self._k3 = 3 * len(self.roles)
        self._p3 = self._k3 + 3 * len(self.pinch_pairs)  # end of the pinch rows
        tri_ok = bool(self.pinch_pairs) and all(r in self.roles for r in TRIPOD_ROLES)
        self._tri = np.array([self.roles.index(r) for r in TRIPOD_ROLES] if tri_ok else [], dtype=int)
        self._g3 = self._p3 + (6 if tri_ok else 0)  # end of the re-grasp rows (3 place, 3 clear)
        self.place_axis = np.array([0.0, 0.0, 1.0])
        self.place_target = np.zeros(3)
        self.place_weight = 0.0
        self.clear_axis = np.array([0.0, 0.0, 1.0])
        self.clear_point = np.zeros(3)
        self.clear_radius = 0.0
        self.clear_weight = 0.0
        self._m = self._g3 + self.n_var
        self._J = np.zeros((self._m, self.n_var))
        self._J[self._g3 :] = self._smooth_jac

    @property
    def has_grip_rows(self) -> bool:
        """The re-grasp rows (place, clear) are part of the residual."""
        return self._g3 > self._p3

    def set_grip_terms(
        self,
        place: tuple[np.ndarray, np.ndarray, float] | None = None,
        clear: tuple[np.ndarray, np.ndarray, float, float] | None = None,
    ) -> None:
        """Re-grasp terms (robot palm frame): ``place`` = (unit axis, centroid target (m), weight per m²),
        ``clear`` = (unit axis, point on it (m), radius (m), weight per m²); None switches a term off."""
        if place is None:
            self.place_weight = 0.0
        else:
            self.place_axis, self.place_target = np.asarray(place[0], float), np.asarray(place[1], float)
            self.place_weight = float(place[2])
        if clear is None:
            self.clear_weight = 0.0
        else:
            self.clear_axis, self.clear_point = np.asarray(clear[0], float), np.asarray(clear[1], float)
            self.clear_radius, self.clear_weight = float(clear[2]), float(clear[3])

    def _grip_rows(self, P: np.ndarray, JP: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
        """The 6 re-grasp residuals (and their Jacobian rows (6, n) when JP (k+1, 3, n) is given)."""
        r = np.zeros(6)
        J = None if JP is None else np.zeros((6, self.n_var))
        Pt = P[self._tri]
        if self.place_weight > 0.0:
            a = self.place_axis
            Pr = np.eye(3) - np.outer(a, a)
            sw = math.sqrt(self.place_weight)
            r[:3] = sw * Pr @ (Pt.mean(axis=0) - self.place_target)
            if J is not None:
                J[:3] = sw * Pr @ JP[self._tri].mean(axis=0)
        if self.clear_weight > 0.0:
            a = self.clear_axis
            Pr = np.eye(3) - np.outer(a, a)
            sw = math.sqrt(self.clear_weight)
            for i in range(3):
                v = Pr @ (Pt[i] - self.clear_point)
                d = math.sqrt(float(v @ v))
                if d < self.clear_radius:
                    r[3 + i] = sw * (self.clear_radius - d)
                    if J is not None and d > 1e-9:
                        J[3 + i] = -sw * (v / d) @ Pr @ JP[self._tri[i]]
        return r, J

    def set_target(
        self,
        v_target_in_palm: np.ndarray,
        q_prev: np.ndarray,
        pinch_target: np.ndarray | None = None,
        pinch_weight: float = 0.0,
    ) -> None:
        """Scaled human vectors (k, 3) in the robot palm frame, the previous command (n,), and the
        pinch targets (len(pinch_pairs), 3) with their weight (per m²)."""
        self.target = np.asarray(v_target_in_palm, dtype=float)
        self.q_prev = np.asarray(q_prev, dtype=float)
        if pinch_target is not None:
            self.pinch_target = np.asarray(pinch_target, dtype=float)
        self.pinch_weight = float(pinch_weight)

    def vectors(self, q: np.ndarray) -> np.ndarray:
        """Robot origin→tip vectors (k, 3) in the palm frame."""
        P = self.hand.frame_positions(q, self._fids)
        return P[:-1] - P[-1]

    def _scale(self, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g(n) and g'(n) for the loss residual (n ≥ 0), times the 1/√K of the mean.

        Written with scalar math: K is small and numpy's per-call overhead dominates here.
        """
        d = self.delta
        w = self._w
        g, gp = [], []
        for ni in n.tolist():
            if ni <= d:
                g.append(w * math.sqrt(0.5 / d))
                gp.append(0.0)
            else:
                sh = math.sqrt(ni - 0.5 * d)
                g.append(w * sh / ni)
                # d/dn [sqrt(h)/n] = h'/(2 sqrt(h) n) - sqrt(h)/n², h' = 1 above δ
                gp.append(w * (0.5 / (sh * ni) - sh / (ni * ni)))
        return np.array(g), np.array(gp)

    def residual(self, q: np.ndarray) -> np.ndarray:
        P = self.hand.frame_positions(q, self._fids)
        U = (P[:-1] - P[-1]) - self.target
        g, _ = self._scale(np.sqrt((U * U).sum(axis=1)))
        r = np.empty(self._m)
        r[: self._k3] = (U * g[:, None]).ravel()
        if self.pinch_pairs:
            sp = math.sqrt(self.pinch_weight)
            r[self._k3 : self._p3] = (sp * (P[self._pj] - P[self._pi] - self.pinch_target)).ravel()
        if self.has_grip_rows:
            r[self._p3 : self._g3] = self._grip_rows(P, None)[0]
        r[self._g3 :] = self._sb * (q - self.q_prev)
        return r

    def residual_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        P, JP = self.hand.frame_jacobians(q, self._fids)
        U = (P[:-1] - P[-1]) - self.target
        JU = JP[:-1] - JP[-1]  # (k, 3, n)
        n = np.sqrt((U * U).sum(axis=1))
        g, gp = self._scale(n)
        u_hat = U / np.maximum(n, 1e-12)[:, None]
        uJ = (u_hat[:, :, None] * JU).sum(axis=1)  # (k, n): d‖u‖/dq
        JR = g[:, None, None] * JU + (gp[:, None] * U)[:, :, None] * uJ[:, None, :]
        r = np.empty(self._m)
        r[: self._k3] = (U * g[:, None]).ravel()
        J = self._J
        J[: self._k3] = JR.reshape(self._k3, self.n_var)
        if self.pinch_pairs:
            sp = math.sqrt(self.pinch_weight)
            r[self._k3 : self._p3] = (sp * (P[self._pj] - P[self._pi] - self.pinch_target)).ravel()
            J[self._k3 : self._p3] = (sp * (JP[self._pj] - JP[self._pi])).reshape(-1, self.n_var)
        if self.has_grip_rows:
            r[self._p3 : self._g3], J[self._p3 : self._g3] = self._grip_rows(P, JP)
        r[self._g3 :] = self._sb * (q - self.q_prev)
        return r, J.copy()

    def vector_loss(self, q: np.ndarray) -> float:
        """Mean L_δ(‖v(q) − target‖) (m) over the vectors, without the smoothing term: the loss value
        dex-retargeting reports."""
        return float(smooth_l1(np.linalg.norm(self.vectors(q) - self.target, axis=1), self.delta).mean())
