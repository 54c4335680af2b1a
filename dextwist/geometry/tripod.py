"""Tripod geometry of three fingertips (design §3.3): one implementation for the human and the robot.

Given thumb, index and middle tips in a palm frame, the tripod has a centroid ``c`` (3,), a normal ``a``
(3,) (the screw-axis estimate), a closure ``e`` (3,) (pairwise distances th–ind, th–mid, ind–mid) and a
tool frame ``R_tool`` (3, 3) whose z is ``a`` and whose x points from the centroid to the thumb,
projected on the tripod plane. With ``jacobian=True`` the derivatives with respect to the stacked tips
(9,) = [p_th, p_ind, p_mid] are returned too, including ``dw``: the tool frame's angular velocity in
the palm frame per unit tip motion (3, 9), so that dR_tool = [dw · dp]× R_tool.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from dextwist.errors import DegenerateTripodError

MIN_TIP_DISTANCE = 0.005  # m: smaller pairwise distance → degenerate
MIN_AREA = 1e-5  # m²: smaller triangle area → degenerate

# pairs of tips whose distances make the closure vector, in the order th–ind, th–mid, ind–mid
TRIPOD_ROLES: tuple[str, ...] = ("thumb", "index", "middle")

PAIRS: tuple[tuple[int, int], ...] = ((0, 1), (0, 2), (1, 2))
_O, _X, _Z = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)  # zero, x and z as float 3-tuples


class TripodJacobians(NamedTuple):
    """Derivatives of the tripod quantities with respect to the stacked tips, each (3, 9)."""

    dc: np.ndarray
    da: np.ndarray
    de: np.ndarray
    dw: np.ndarray


class Tripod(NamedTuple):
    """The tripod of three fingertips, all in the frame of the input tips (metres)."""

    centroid: np.ndarray
    normal: np.ndarray
    closure: np.ndarray
    R_tool: np.ndarray
    area: float
    min_distance: float
    degenerate: bool
    jac: TripodJacobians | None = None

    @property
    def max_distance(self) -> float:
        """Largest pairwise distance (m): the gate's opening measure."""
        return max(self.closure.tolist())


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (faster than numpy.cross for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def tripod_geometry(
    p_th: np.ndarray,
    p_ind: np.ndarray,
    p_mid: np.ndarray,
    *,
    jacobian: bool = False,
    strict: bool = False,
) -> Tripod:
    """Tripod of the tips ``p_th``, ``p_ind``, ``p_mid`` (each (3,), m, in one palm frame).

    For a degenerate tripod (smallest distance < 5 mm or area < 1e-5 m², or non-finite tips) the
    result has ``degenerate=True`` and a normal/tool frame that are finite but meaningless (the
    previous-axis logic of the callers must not use them); with ``strict=True`` it raises
    :class:`DegenerateTripodError` instead.
    """
    return tripod_from_stack(np.array([p_th, p_ind, p_mid], dtype=float), jacobian=jacobian, strict=strict)


class TripodShape(NamedTuple):
    """The tripod's quantities as Python floats (what :func:`tripod_shape` computes; the per-frame
    callers that need no arrays use it directly). Vectors are 3-tuples in the frame of the tips."""

    centroid: tuple[float, float, float]
    normal: tuple[float, float, float]  # unit; (0, 0, 1) when degenerate
    closure: tuple[float, float, float]  # th–ind, th–mid, ind–mid (m)
    x_axis: tuple[float, float, float]  # the tool frame's x (centroid → thumb, in the plane)
    area: float  # m²
    min_distance: float  # m
    degenerate: bool

    @property
    def max_distance(self) -> float:
        """Largest pairwise distance (m): the gate's opening measure."""
        return max(self.closure)


def tripod_shape(rows: list[list[float]], *, strict: bool = False) -> TripodShape:
    """The tripod of three tips given as rows of floats [[x, y, z]] × (thumb, index, middle) (m).

    Degenerate tripods (see :func:`tripod_geometry`) get ``degenerate=True`` and the normal (0, 0, 1)
    (with non-finite tips everything else is zero); with ``strict=True`` they raise
    :class:`DegenerateTripodError`.
    """
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = rows
    cx, cy, cz = (x0 + x1 + x2) / 3.0, (y0 + y1 + y2) / 3.0, (z0 + z1 + z2) / 3.0
    ux, uy, uz = x1 - x0, y1 - y0, z1 - z0
    vx, vy, vz = x2 - x0, y2 - y0, z2 - z0
    wx, wy, wz = x2 - x1, y2 - y1, z2 - z1
    d = (
        math.sqrt(ux * ux + uy * uy + uz * uz),
        math.sqrt(vx * vx + vy * vy + vz * vz),
        math.sqrt(wx * wx + wy * wy + wz * wz),
    )
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    n_norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    area = 0.5 * n_norm
    d_min = min(d)
    finite = math.isfinite(n_norm) and math.isfinite(d[0] + d[1] + d[2]) and math.isfinite(cx + cy + cz)
    if not finite or d_min < MIN_TIP_DISTANCE or area < MIN_AREA:
        if strict:
            raise DegenerateTripodError(
                f"degenerate tripod: smallest tip distance {d_min * 1e3:.1f} mm, "
                f"area {area * 1e6:.1f} mm² (need ≥ {MIN_TIP_DISTANCE * 1e3:.0f} mm and "
                f"≥ {MIN_AREA * 1e6:.0f} mm²)"
            )
        if not finite:  # all zeros: nothing of it is meaningful
            return TripodShape(_O, _Z, _O, _X, 0.0, 0.0, True)
        return TripodShape((cx, cy, cz), _Z, d, _X, area, d_min, True)
    ax, ay, az = nx / n_norm, ny / n_norm, nz / n_norm
    px, py, pz = x0 - cx, y0 - cy, z0 - cz  # centroid → thumb
    k = ax * px + ay * py + az * pz
    qx, qy, qz = px - k * ax, py - k * ay, pz - k * az
    q_norm = math.sqrt(qx * qx + qy * qy + qz * qz)
    if not 0.0 < q_norm < math.inf:  # thumb on the centroid (only a degenerate triangle has it), overflow
        return TripodShape((cx, cy, cz), _Z, d, _X, area, d_min, True)
    return TripodShape(
        (cx, cy, cz), (ax, ay, az), d, (qx / q_norm, qy / q_norm, qz / q_norm), area, d_min, False
    )


def tripod_from_stack(P: np.ndarray, *, jacobian: bool = False, strict: bool = False) -> Tripod:
    """:func:`tripod_geometry` of a (3, 3) array whose rows are the thumb, index and middle tips.

    (The pipeline's hot path: the 3-vector arithmetic is done on Python floats by
    :func:`tripod_shape`, which is several times faster than numpy's per-call overhead for arrays
    this small.)
    """
    s = tripod_shape(P.tolist(), strict=strict)
    if s.degenerate:
        return Tripod(
            np.array(s.centroid), np.array(_Z), np.array(s.closure), np.eye(3), s.area, s.min_distance, True
        )
    (ax, ay, az), (ex, ey, ez) = s.normal, s.x_axis
    fx, fy, fz = ay * ez - az * ey, az * ex - ax * ez, ax * ey - ay * ex  # y = z × x
    c = np.array(s.centroid)
    a = np.array(s.normal)
    dd = np.array(s.closure)
    R = np.array([[ex, fx, ax], [ey, fy, ay], [ez, fz, az]])
    jac = _jacobians(P, s, c, a, R[:, 0], R[:, 1], dd) if jacobian else None
    return Tripod(c, a, dd, R, s.area, s.min_distance, False, jac)


def _jacobians(P, s: TripodShape, c, a, x, y, d) -> TripodJacobians:
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = P.tolist()
    u, v = np.array([x1 - x0, y1 - y0, z1 - z0]), np.array([x2 - x0, y2 - y0, z2 - z0])
    n_norm = 2.0 * s.area
    (cx, cy, cz), (ax, ay, az) = s.centroid, s.normal
    px, py, pz = x0 - cx, y0 - cy, z0 - cz  # centroid → thumb, and its part in the plane
    k = ax * px + ay * py + az * pz
    qx, qy, qz = px - k * ax, py - k * ay, pz - k * az
    w = np.array([px, py, pz])
    wp_norm = math.sqrt(qx * qx + qy * qy + qz * qz)
    eye = np.eye(3)
    dc = np.hstack([eye, eye, eye]) / 3.0
    # n = u × v, u = p2 - p1, v = p3 - p1
    dn = np.hstack([_skew(v) - _skew(u), -_skew(v), _skew(u)])
    da = (eye - np.outer(a, a)) @ dn / n_norm
    G = (P[[0, 0, 1]] - P[[1, 2, 2]]) / d[:, None]
    de = np.zeros((3, 9))
    de[0, 0:3], de[0, 3:6] = G[0], -G[0]
    de[1, 0:3], de[1, 6:9] = G[1], -G[1]
    de[2, 3:6], de[2, 6:9] = G[2], -G[2]
    dwv = np.hstack([eye, np.zeros((3, 6))]) - dc  # d(p_th - c)
    dw_perp = (eye - np.outer(a, a)) @ dwv - (np.outer(a, w) + float(a @ w) * eye) @ da
    dx = (eye - np.outer(x, x)) @ dw_perp / wp_norm
    dy = -_skew(x) @ da + _skew(a) @ dx
    # angular velocity of [x y z]: ω = x (z·ẏ) + y (x·ż) + z (y·ẋ)
    dw = np.outer(x, a @ dy) + np.outer(y, x @ da) + np.outer(a, y @ dx)
    return TripodJacobians(dc, da, de, dw)
