"""Element-wise 3-vector algebra over leading batch axes (..., 3), for stages that run on one frame or on
a whole recording with bit-for-bit the same result: only element-wise ufuncs in a fixed order (no BLAS
matrix products, no reductions whose summation order could depend on the batch size).

Each batched form has a float twin (``*_one``) beside it, on 3-tuples and nested lists of Python
floats: the same operations in the same order, so a single frame converted on floats (where numpy's
per-call overhead would dominate) is bit for bit the frame converted in its recording
(``tests/test_geometry_twins.py``).
"""

from __future__ import annotations

import functools
import math
import operator

import numpy as np

MIN_LENGTH = 1e-9  # m: shorter knuckle vectors cannot orient a frame


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Σ_k a[..., k] b[..., k] over the last axis of length 3, in a fixed order."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def dot_one(a, b) -> float:
    """:func:`dot` of two 3-sequences of floats."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def sub_one(a, b) -> tuple[float, float, float]:
    """a − b of two 3-sequences of floats."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale_one(s: float, v) -> tuple[float, float, float]:
    """s v of a 3-sequence of floats."""
    return (s * v[0], s * v[1], s * v[2])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis (..., 3)."""
    return np.stack(
        (
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ),
        axis=-1,
    )


def cross_one(a, b) -> tuple[float, float, float]:
    """:func:`cross` of two 3-sequences of floats."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def unit(v: np.ndarray) -> np.ndarray:
    """v / ‖v‖ over the last axis; NaN where ‖v‖ is below :data:`MIN_LENGTH` or not finite."""
    n = np.sqrt(dot(v, v))
    bad = ~(n >= MIN_LENGTH)  # NaN compares False
    n = np.where(bad, np.nan, n)
    return v / n[..., None]


def unit_one(v) -> tuple[float, float, float]:
    """:func:`unit` of a 3-sequence of floats (NaNs where it is too short)."""
    n = math.sqrt(dot_one(v, v))
    if not n >= MIN_LENGTH:  # NaN compares False
        n = math.nan
    return (v[0] / n, v[1] / n, v[2] / n)


def matmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A @ B for small matrices A (..., n, m) and B (..., m, k), broadcast over the leading axes, summed
    over m in index order (so the result does not depend on the batch size)."""
    m = A.shape[-1]
    C = A[..., :, 0, None] * B[..., None, 0, :]
    for j in range(1, m):
        C = C + A[..., :, j, None] * B[..., None, j, :]
    return C


def vecmat_one(u, R) -> tuple[float, float, float]:
    """:func:`matmul` of a row 3-vector and a 3×3 matrix (rows of floats): u @ R, summed in index
    order."""
    return tuple(u[0] * R[0][j] + u[1] * R[1][j] + u[2] * R[2][j] for j in range(3))


def matmul_one(A, B) -> list[list[float]]:
    """:func:`matmul` of nested lists of floats, summed in index order."""
    n = len(B)
    return [[sum_in_order(row[k] * B[k][j] for k in range(n)) for j in range(len(B[0]))] for row in A]


def columns_one(x, y, z) -> list[list[float]]:
    """Rows of the 3×3 matrix with columns x, y, z (3-sequences of floats)."""
    return [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]


def sum_in_order(terms) -> float:
    """Σ terms, left to right from the first term, as :func:`matmul` sums (the built-in ``sum``
    starts from 0, which turns a −0.0 into 0.0, and compensates its rounding from Python 3.12 on)."""
    return functools.reduce(operator.add, terms)


def pose(x: np.ndarray, y: np.ndarray, z: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(..., 4, 4) homogeneous poses with rotation columns x, y, z and origin p (each (..., 3))."""
    T = np.zeros((*x.shape[:-1], 4, 4))
    T[..., :3, 0], T[..., :3, 1], T[..., :3, 2], T[..., :3, 3] = x, y, z, p
    T[..., 3, 3] = 1.0
    return T


def pair_distances(P: np.ndarray) -> np.ndarray:
    """Pairwise distances (..., 3) (m) of tips P (..., 3, 3), in the tripod's order th–ind, th–mid,
    ind–mid."""
    d01 = P[..., 0, :] - P[..., 1, :]
    d02 = P[..., 0, :] - P[..., 2, :]
    d12 = P[..., 1, :] - P[..., 2, :]
    return np.stack((np.sqrt(dot(d01, d01)), np.sqrt(dot(d02, d02)), np.sqrt(dot(d12, d12))), axis=-1)


def circumcentre_offset(P: np.ndarray) -> np.ndarray:
    """The circumcentre of the triangles of points P (..., 3, 3) minus their first point, (..., 3) (m):
    (w × u |v|² + v × w |u|²) / (2 |w|²) with u, v the edges from the first point and w = u × v. NaN
    for collinear points (|w|² < 1e-14 m⁴) and overflowing ones (|w|² > 1e100)."""
    u = P[..., 1, :] - P[..., 0, :]
    v = P[..., 2, :] - P[..., 0, :]
    w = cross(u, v)
    ww = dot(w, w)
    ww = np.where((ww < 1e-14) | (ww > 1e100), np.nan, ww)
    num = cross(w, u) * dot(v, v)[..., None] + cross(v, w) * dot(u, u)[..., None]
    return num / (2.0 * ww)[..., None]


def circumcentre_offset_one(
    u: tuple[float, float, float], v: tuple[float, float, float]
) -> tuple[float, float, float] | None:
    """:func:`circumcentre_offset` of one triangle given by its edges u, v from the first point (3-tuples
    of floats), the same operations in the same order (bit for bit); None for collinear points. (For
    the per-frame paths, where numpy's per-call overhead would dominate.) None too when the edges are
    so long that the result would overflow."""
    ux, uy, uz = u
    vx, vy, vz = v
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    ww = wx * wx + wy * wy + wz * wz
    if not 1e-14 <= ww <= 1e100:  # collinear, overflowing (no tripod is 1e25 m across) or NaN
        return None
    uu, vv, k = ux * ux + uy * uy + uz * uz, vx * vx + vy * vy + vz * vz, 2.0 * ww
    return (
        ((wy * uz - wz * uy) * vv + (vy * wz - vz * wy) * uu) / k,
        ((wz * ux - wx * uz) * vv + (vz * wx - vx * wz) * uu) / k,
        ((wx * uy - wy * ux) * vv + (vx * wy - vy * wx) * uu) / k,
    )


def circumradius(P: np.ndarray) -> np.ndarray:
    """Circumradius (...,) (m) of the triangles of points P (..., 3, 3); NaN for collinear points."""
    o = circumcentre_offset(P)
    return np.sqrt(dot(o, o))


def all_finite(a: np.ndarray) -> bool:
    """Every entry of a small array finite (a sum on Python floats: cheaper than
    ``np.isfinite(a).all()`` for a few dozen numbers; a NaN or an infinity makes the sum non-finite, as
    do finite values so large that they overflow it, which no joint or pose carries)."""
    return math.isfinite(sum(a.ravel().tolist()))
