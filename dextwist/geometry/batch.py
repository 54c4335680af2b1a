"""Batched forms of the tripod geometry and SO(3) log, for derivative-free solvers that evaluate many
configurations at once (the finite-difference backend's 2n perturbed points). Same definitions as
:mod:`dextwist.geometry.tripod`; shapes carry a leading batch dimension B.
"""

from __future__ import annotations

import numpy as np

from dextwist.geometry.tripod import MIN_AREA, MIN_TIP_DISTANCE


def tripod_batch(P: np.ndarray) -> tuple[np.ndarray, ...]:
    """Tripods of tips P (B, 3, 3) (rows thumb, index, middle): centroid (B, 3), normal (B, 3),
    closure (B, 3), tool frame (B, 3, 3), degenerate (B,) bool. Degenerate rows get finite values."""
    c = P.mean(axis=1)
    D = P[:, [0, 0, 1]] - P[:, [1, 2, 2]]
    e = np.sqrt((D * D).sum(axis=2))
    n = np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0])
    nn = np.sqrt((n * n).sum(axis=1))
    degenerate = ~np.isfinite(nn) | (e.min(axis=1) < MIN_TIP_DISTANCE) | (0.5 * nn < MIN_AREA)
    nn_safe = np.where(degenerate, 1.0, nn)
    a = np.where(degenerate[:, None], np.array([0.0, 0.0, 1.0]), n / nn_safe[:, None])
    w = P[:, 0] - c
    w_perp = w - a * (a * w).sum(axis=1, keepdims=True)
    wn = np.sqrt((w_perp * w_perp).sum(axis=1))
    wn = np.where(wn < 1e-12, 1.0, wn)
    x = w_perp / wn[:, None]
    y = np.cross(a, x)
    R = np.stack([x, y, a], axis=2)
    return c, a, e, R, degenerate


def log3_batch(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (B, 3) of rotations R (B, 3, 3) whose angles are below π."""
    cos = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) * 0.5, -1.0, 1.0)
    th = np.arccos(cos)
    v = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    s = np.sin(th)
    small = th < 1e-6
    k = np.where(small, 0.5 + th * th / 12.0, th / (2.0 * np.where(small, 1.0, s)))
    return v * k[:, None]
