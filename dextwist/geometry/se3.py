"""Rigid motions: rotations about an axis, rotations about a line, blends of poses.

Poses are (4, 4) homogeneous transforms with last row (0, 0, 0, 1); axes are unit 3-vectors; angles
in rad; points in m. A degenerate axis or angle gives the identity, never an exception. The per-frame
forms run on Python floats (a grip calls them every frame, where
numpy's per-call overhead would dominate); each has a numpy form beside it (``*_np``), and
``tests/test_geometry_twins.py`` checks that the two agree.
"""

from __future__ import annotations

import math

import numpy as np

from dextwist.geometry.so3 import exp3, log3

_EYE4 = np.eye(4)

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


def rotation_about_np(axis: np.ndarray, angle: float) -> np.ndarray:
    """:func:`rotation_about` by the exponential map (Pinocchio's ``exp3``)."""
    axis = np.asarray(axis, dtype=float)
    return exp3(angle * axis / np.linalg.norm(axis))


def then_rotate_about_line(T: np.ndarray, axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """``T @ T_rotation_about_line(axis, point, angle)`` (4, 4) for ``T`` (4, 4) with last row
    (0, 0, 0, 1): the rotation about the line (given in T's moving frame) applied after T."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_rows(axis, angle)
    px, py, pz = point.tolist()
    tx = px - (r00 * px + r01 * py + r02 * pz)  # the rotation's translation p − R p
    ty = py - (r10 * px + r11 * py + r12 * pz)
    tz = pz - (r20 * px + r21 * py + r22 * pz)
    out = []
    for a0, a1, a2, a3 in T.tolist()[:3]:
        out.append(
            (
                a0 * r00 + a1 * r10 + a2 * r20,
                a0 * r01 + a1 * r11 + a2 * r21,
                a0 * r02 + a1 * r12 + a2 * r22,
                a0 * tx + a1 * ty + a2 * tz + a3,
            )
        )
    out.append((0.0, 0.0, 0.0, 1.0))
    return np.array(out)


def T_rotation_about_line(axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """(4, 4) rotation by ``angle`` about the line through ``point`` along unit ``axis``."""
    return then_rotate_about_line(_EYE4, axis, point, angle)


def T_rotation_about_line_np(axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """:func:`T_rotation_about_line` in numpy: [R, p − R p; 0, 1]."""
    R = rotation_about_np(axis, angle)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, point - R @ point
    return T


def rotate_pair_vectors(u: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Vectors (k, 3) turned by ``angle`` about ``axis`` (the grip's pre-rotation of the pinch
    targets); ``u`` itself when the angle is 0."""
    if angle == 0.0:
        return u
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_rows(axis, angle)
    return np.array(
        [
            (r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z, r20 * x + r21 * y + r22 * z)
            for x, y, z in u.tolist()
        ]
    ).reshape(u.shape)


def rotate_pair_vectors_np(u: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """:func:`rotate_pair_vectors` in numpy: ``u @ Rᵀ``."""
    return u @ rotation_about_np(axis, angle).T


def radial_offsets(P: np.ndarray, axis: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (k, 3) of points P (k, 3) from the line through ``point`` along unit ``axis``, taken
    across the axis, and their lengths (k,) (m)."""
    d = P - point
    radial = d - np.outer(d @ axis, axis)
    return radial, np.linalg.norm(radial, axis=1)


def blend_about_point(T_from: np.ndarray, T_to: np.ndarray, point: np.ndarray, s: float) -> np.ndarray:
    """(4, 4) pose a fraction ``s`` ∈ [0, 1] of the way from ``T_from`` to ``T_to`` (rigid, same frame):
    the rotation interpolated on SO(3) and the hand point that sits at ``point`` under ``T_from``
    moved on a straight line, so a rotation about an axis through ``point`` stays one."""
    R0, R1 = T_from[:3, :3], T_to[:3, :3]
    x_hand = R0.T @ (point - T_from[:3, 3])
    R = exp3(s * log3(R1 @ R0.T)) @ R0
    w = point + s * (R1 @ x_hand + T_to[:3, 3] - point)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = w - R @ x_hand
    return T


def limited_step(T_from: np.ndarray, T_to: np.ndarray, max_dist: float, max_angle: float) -> np.ndarray:
    """The pose (4, 4) on the way from ``T_from`` to ``T_to`` whose origin moved at most ``max_dist``
    (m) and whose rotation turned at most ``max_angle`` (rad, about the geodesic's axis); each limit
    applies only when positive. ``T_to`` itself (the same array) when it is within both."""
    d = T_to[:3, 3] - T_from[:3, 3]
    w = log3(T_from[:3, :3].T @ T_to[:3, :3])
    dist, angle = float(np.linalg.norm(d)), float(np.linalg.norm(w))
    far = max_dist > 0.0 and dist > max_dist
    turned = max_angle > 0.0 and angle > max_angle
    if not (far or turned):
        return T_to
    T = T_to.copy()
    if far:
        T[:3, 3] = T_from[:3, 3] + d * (max_dist / dist)
    if turned:
        T[:3, :3] = T_from[:3, :3] @ exp3(w * (max_angle / angle))
    return T


def line_in_frame(T: np.ndarray, axis: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The line (axis, point) given in frame B, seen in frame A, for ``T`` = T_A_B (4, 4, rigid)."""
    R, p = T[:3, :3], T[:3, 3]
    return R @ axis, R @ point + p


# ---- rigidity of poses ----------------------------------------------------------------------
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
