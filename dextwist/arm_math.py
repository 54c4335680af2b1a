"""Small rotation helpers shared by the arm command and the tests (safe on any input: a degenerate
axis or angle gives the identity, never an exception)."""

from __future__ import annotations

import math

import numpy as np

Rows = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]

_IDENTITY: Rows = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
RIGID_TOL = 1e-9  # |RᵀR − I|, |det R − 1| within this: rigid as it is
ORTHONORMALISE_TOL = 1e-3  # within this: re-orthonormalised; beyond: not a pose (held by callers)
MAX_TRANSLATION = 1e6  # m: a larger translation is not a pose either


def rotation_rows(axis: np.ndarray | tuple[float, float, float], angle: float) -> Rows:
    """The rotation by ``angle`` rad about ``axis`` (normalised here) as three rows of floats; the
    identity when the axis is null or not finite or the angle not finite (the rotation is undefined:
    treated as none)."""
    x, y, z = axis.tolist() if hasattr(axis, "tolist") else axis
    n = math.sqrt(x * x + y * y + z * z)
    if not (0.0 < n < math.inf) or not math.isfinite(angle):
        m = max(abs(x), abs(y), abs(z))  # a huge or tiny axis: its direction, rescaled first
        if not (0.0 < m < math.inf) or not math.isfinite(angle):
            return _IDENTITY
        x, y, z = x / m, y / m, z / m
        n = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / n, y / n, z / n
    s, c = math.sin(angle), math.cos(angle)
    t = 1.0 - c  # Rodrigues: I + s K + (1 − c) K²
    return (
        (c + t * x * x, t * x * y - s * z, t * x * z + s * y),
        (t * x * y + s * z, c + t * y * y, t * y * z - s * x),
        (t * x * z - s * y, t * y * z + s * x, c + t * z * z),
    )


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` rad about unit ``axis``."""
    return np.array(rotation_rows(axis, angle))


def rigidity_error(T: np.ndarray) -> float:
    """How far a (4, 4) pose is from rigid: max of |RᵀR − I|, |det R − 1| and the last row's
    deviation from (0, 0, 0, 1); inf when not finite or its translation exceeds
    :data:`MAX_TRANSLATION`. (On Python floats: it runs on every arm command.)"""
    (a, b, c, px), (d, e, f, py), (g, h, i, pz), last = T.tolist()
    if not (abs(px) <= MAX_TRANSLATION and abs(py) <= MAX_TRANSLATION and abs(pz) <= MAX_TRANSLATION):
        return math.inf
    if not all(abs(v) <= 2.0 for v in (a, b, c, d, e, f, g, h, i)):  # NaN fails too
        return math.inf
    err = max(
        abs(a * a + d * d + g * g - 1.0),
        abs(b * b + e * e + h * h - 1.0),
        abs(c * c + f * f + i * i - 1.0),
        abs(a * b + d * e + g * h),
        abs(a * c + d * f + g * i),
        abs(b * c + e * f + h * i),
        abs(a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) - 1.0),
        abs(last[0]) + abs(last[1]) + abs(last[2]) + abs(last[3] - 1.0),
    )
    return err if math.isfinite(err) else math.inf


def is_rigid(T: np.ndarray, tol: float = RIGID_TOL) -> bool:
    """The (4, 4) pose ``T`` is finite and rigid (a proper rotation, last row (0, 0, 0, 1)) to ``tol``."""
    return rigidity_error(T) <= tol


def rigid_or_none(T: np.ndarray) -> np.ndarray | None:
    """``T`` itself when rigid; re-orthonormalised (the nearest rotation, by SVD) when within
    :data:`ORTHONORMALISE_TOL`; ``None`` when it is no pose at all (the caller holds its last one)."""
    err = rigidity_error(T)
    if err <= RIGID_TOL:
        return T
    if err > ORTHONORMALISE_TOL:
        return None
    U, _, Vt = np.linalg.svd(T[:3, :3])
    out = np.eye(4)
    out[:3, :3] = U @ Vt
    out[:3, 3] = T[:3, 3]
    return out
