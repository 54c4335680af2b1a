"""The vector term (AnyTeleop's objective, design §3.8): origin→tip vectors against targets under the
smooth-L1 loss, as residual rows ρ_k = w g(‖u_k‖) u_k with u_k = (p_k − p_o) − v̂_k, g(n) =
sqrt(L_δ(n))/n, so ‖ρ_k‖² = w² L_δ(‖u_k‖) (w = 1/√K: the mean over the K vectors).

Frames: P[0..K−1] the fingertips, P[K] the origin frame (palm frame, m). Parameters: the targets
(K·3, row by row), δ, w.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from dextwist.objectives.terms.base import Kinematics, SymbolicKinematics, Term, sym_dot


class TipVectors(Term):
    """K tip vectors. Attributes: ``target`` (K, 3) m, ``delta`` (m), ``w`` (factor of every row)."""

    name = "tip_vectors"

    def __init__(self, k: int, delta: float) -> None:
        self.k, self.delta, self.w = k, float(delta), 1.0 / math.sqrt(k)
        self.n_rows, self.n_params = 3 * k, 3 * k + 2
        self.target = np.zeros((k, 3))

    def _scale(self, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g(n) and g'(n) times w (n ≥ 0), on Python floats (K is small: numpy's per-call overhead
        would dominate)."""
        d, w = self.delta, self.w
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

    def residual(self, kin: Kinematics, q: np.ndarray, r: np.ndarray) -> None:
        P = kin.P
        U = (P[: self.k] - P[self.k]) - self.target
        g, _ = self._scale(np.sqrt((U * U).sum(axis=1)))
        r[:] = (U * g[:, None]).ravel()

    def jacobian(self, kin: Kinematics, q: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        P, JP, k = kin.P, kin.JP, self.k
        U = (P[:k] - P[k]) - self.target
        JU = JP[:k] - JP[k]  # (k, 3, n)
        n = np.sqrt((U * U).sum(axis=1))
        g, gp = self._scale(n)
        u_hat = U / np.maximum(n, 1e-12)[:, None]
        uJ = (u_hat[:, :, None] * JU).sum(axis=1)  # (k, n): d‖u‖/dq
        JR = g[:, None, None] * JU + (gp[:, None] * U)[:, :, None] * uJ[:, None, :]
        r[:] = (U * g[:, None]).ravel()
        J[:] = JR.reshape(3 * k, -1)

    def params(self, p: np.ndarray) -> None:
        p[: 3 * self.k] = self.target.ravel()
        p[3 * self.k], p[3 * self.k + 1] = self.delta, self.w

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        import casadi as ca

        P = kin.P

        k = self.k
        delta, w = p[3 * k], p[3 * k + 1]
        g_quad = ca.sqrt(0.5 / delta)
        rows = []
        for i in range(k):
            u = (P[i] - P[k]) - p[3 * i : 3 * i + 3]
            nrm = ca.sqrt(ca.fmax(sym_dot(u, u), 1e-24))
            # above δ: g = sqrt(n − δ/2)/n; the fmax keeps the masked branch finite (exact above δ)
            g_lin = ca.sqrt(ca.fmax(nrm - 0.5 * delta, 0.5 * delta)) / nrm
            rows.append((w * ca.if_else(nrm <= delta, g_quad, g_lin)) * u)
        return ca.vertcat(*rows)

    def structure(self) -> tuple:
        return (self.name, self.k)
