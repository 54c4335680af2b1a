"""Vector retargeting (design §3.8, AnyTeleop's objective) as residuals over the full q (n,).

J(q) = Σ_k L_δ(‖v_k(q) − s·v̂_k‖) + β ‖q − q_prev‖², with L_δ the smooth-L1 (Huber/δ) loss as in
dex-retargeting (n²/(2δ) below δ, n − δ/2 above), with v_k(q) the vector from the robot's
origin frame to fingertip k in the robot palm frame and v̂_k the human wrist→tip vector, rotated into
the robot palm frame. The loss is written as a residual vector ρ_k = g(‖u‖) u (u = v − s v̂),
g(n) = sqrt(L_δ(n))/n, so ‖ρ_k‖² = L_δ(‖u‖) exactly and Gauss-Newton sees a smooth residual.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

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
    """

    def __init__(self, hand: RobotHand, roles: Sequence[str], huber_delta: float = 0.02,
                 beta: float = 4e-3) -> None:
        self.hand = hand
        self.roles = tuple(roles)
        self.delta = float(huber_delta)
        self.beta = float(beta)
        self.n_var = hand.n
        self._fids = [hand.tip_fids[r] for r in self.roles] + [hand.origin_fid]
        self.target = np.zeros((len(self.roles), 3))
        self.q_prev = hand.neutral()
        self._smooth_jac = np.sqrt(self.beta) * np.eye(self.n_var)

    def set_target(self, v_target_in_palm: np.ndarray, q_prev: np.ndarray) -> None:
        """Scaled human vectors (k, 3) in the robot palm frame, and the previous command (n,)."""
        self.target = np.asarray(v_target_in_palm, dtype=float)
        self.q_prev = np.asarray(q_prev, dtype=float)

    def vectors(self, q: np.ndarray) -> np.ndarray:
        """Robot origin→tip vectors (k, 3) in the palm frame."""
        P = self.hand.frame_positions(q, self._fids)
        return P[:-1] - P[-1]

    def _scale(self, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g(n) and g'(n) for the Huber residual (vectorised, n ≥ 0)."""
        d = self.delta
        n_safe = np.maximum(n, 1e-12)
        quad = n <= d
        h = smooth_l1(n_safe, d)
        g = np.where(quad, np.sqrt(0.5 / d), np.sqrt(h) / n_safe)
        # d/dn [sqrt(h)/n] = (h'/(2 sqrt h))/n - sqrt(h)/n², h' = 1 above δ
        gp = np.where(quad, 0.0, (1.0 / (2.0 * np.sqrt(h))) / n_safe - np.sqrt(h) / n_safe**2)
        return g, gp

    def residual(self, q: np.ndarray) -> np.ndarray:
        U = self.vectors(q) - self.target
        g, _ = self._scale(np.linalg.norm(U, axis=1))
        return np.concatenate([(g[:, None] * U).ravel(), np.sqrt(self.beta) * (q - self.q_prev)])

    def residual_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        P, JP = self.hand.frame_jacobians(q, self._fids)
        U = (P[:-1] - P[-1]) - self.target
        JU = JP[:-1] - JP[-1]  # (k, 3, n)
        n = np.sqrt(np.einsum("ij,ij->i", U, U))
        g, gp = self._scale(n)
        u_hat = U / np.maximum(n, 1e-12)[:, None]
        uJ = np.einsum("ki,kin->kn", u_hat, JU)  # (k, n): d‖u‖/dq
        JR = g[:, None, None] * JU + (gp[:, None] * U)[:, :, None] * uJ[:, None, :]
        k3 = 3 * len(self.roles)
        sb = np.sqrt(self.beta)
        r = np.concatenate([(g[:, None] * U).ravel(), sb * (q - self.q_prev)])
        J = np.vstack([JR.reshape(k3, self.n_var), self._smooth_jac])
        return r, J

    def vector_loss(self, q: np.ndarray) -> float:
        """Σ L_δ(‖v(q) − target‖) (m), without the smoothing term (dex-retargeting's vector loss)."""
        return float(smooth_l1(np.linalg.norm(self.vectors(q) - self.target, axis=1), self.delta).sum())
