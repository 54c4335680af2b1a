"""Palm frame {P} and operator frame {O} of a human hand (design §3.2).

Both are computed per frame on the pipeline's hot path, so the 3-vector arithmetic is done on Python
floats (numpy's per-call overhead dominates at this size).
"""

from __future__ import annotations

import math

import numpy as np

from dextwist.errors import InputError
from dextwist.human.layouts import Layout


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _unit(v, what: str):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if not math.isfinite(n) or n < 1e-9:
        raise InputError(f"cannot build the {what}: degenerate or missing keypoints")
    return (v[0] / n, v[1] / n, v[2] / n)


def _pose(x, y, z, p) -> np.ndarray:
    return np.array(
        [[x[0], y[0], z[0], p[0]], [x[1], y[1], z[1], p[1]], [x[2], y[2], z[2], p[2]], [0.0, 0.0, 0.0, 1.0]]
    )


def palm_frame(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_palm_to_input (4, 4): the palm frame {P} in the frame of ``keypoints``.

    Origin at the wrist; x toward the index knuckle; z out of the palm (the side the fingers curl to):
    ``unit(x × v)`` for a right hand and ``unit(v × x)`` for a left one, with v toward the little knuckle.
    """
    p_w = keypoints[layout.wrist].tolist()
    x = _unit(_sub(keypoints[layout.index_knuckle].tolist(), p_w), "palm frame")
    v = _sub(keypoints[layout.little_knuckle].tolist(), p_w)
    z = _unit(_cross(x, v) if hand == "right" else _cross(v, x), "palm frame")
    return _pose(x, _cross(z, x), z, p_w)


def operator_frame(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_operator_to_input (4, 4): the operator frame {O} used to map hand shape onto a robot.

    x: the palm-side normal of the wrist–index–middle knuckle plane; z: toward the middle knuckle
    (orthogonalised); y = z × x (toward the thumb on a right hand).
    """
    p_w = keypoints[layout.wrist].tolist()
    u_i = _sub(keypoints[layout.index_knuckle].tolist(), p_w)
    u_m = _sub(keypoints[layout.middle_knuckle].tolist(), p_w)
    x = _unit(_cross(u_i, u_m) if hand == "right" else _cross(u_m, u_i), "operator frame")
    k = x[0] * u_m[0] + x[1] * u_m[1] + x[2] * u_m[2]
    z = _unit((u_m[0] - k * x[0], u_m[1] - k * x[1], u_m[2] - k * x[2]), "operator frame")
    return _pose(x, _cross(z, x), z, p_w)


def palm_length(keypoints: np.ndarray, layout: Layout) -> float:
    """Wrist-to-middle-knuckle distance (m), the hand-size unit for relative gate thresholds."""
    d = _sub(keypoints[layout.middle_knuckle].tolist(), keypoints[layout.wrist].tolist())
    return math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
