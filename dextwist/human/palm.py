"""Palm frame {P} and operator frame {O} of a human hand (design §3.2).

One implementation serves a single frame and a whole recording: the functions take keypoints of shape
(..., J, 3) and work element by element (no BLAS, no reductions whose order depends on the batch
size), so a frame gives bit-for-bit the same frame alone as inside a batch. Degenerate hands give NaN
poses in the batched forms and an :class:`InputError` in the single-frame ones.
"""

from __future__ import annotations

import numpy as np

from dextwist.errors import InputError
from dextwist.geometry.elementwise import cross, dot, pose, unit
from dextwist.human.layouts import Layout


def palm_frames(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_palm_to_input (..., 4, 4) for keypoints (..., J, 3); NaN where the palm is degenerate.

    Origin at the wrist; x toward the index knuckle; z out of the palm (the side the fingers curl to):
    ``unit(x × v)`` for a right hand and ``unit(v × x)`` for a left one, with v toward the little knuckle.
    """
    p_w = keypoints[..., layout.wrist, :]
    x = unit(keypoints[..., layout.index_knuckle, :] - p_w)
    v = keypoints[..., layout.little_knuckle, :] - p_w
    z = unit(cross(x, v) if hand == "right" else cross(v, x))
    return pose(x, cross(z, x), z, p_w)


def operator_frames(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_operator_to_input (..., 4, 4), the operator frame {O} used to map hand shape onto a robot;
    NaN where degenerate.

    x: the palm-side normal of the wrist–index–middle knuckle plane; z: toward the middle knuckle
    (orthogonalised); y = z × x (toward the thumb on a right hand).
    """
    p_w = keypoints[..., layout.wrist, :]
    u_i = keypoints[..., layout.index_knuckle, :] - p_w
    u_m = keypoints[..., layout.middle_knuckle, :] - p_w
    x = unit(cross(u_i, u_m) if hand == "right" else cross(u_m, u_i))
    z = unit(u_m - dot(x, u_m)[..., None] * x)
    return pose(x, cross(z, x), z, p_w)


def palm_lengths(keypoints: np.ndarray, layout: Layout) -> np.ndarray:
    """Wrist-to-middle-knuckle distances (...,) (m), the hand-size unit for relative gate thresholds."""
    d = keypoints[..., layout.middle_knuckle, :] - keypoints[..., layout.wrist, :]
    return np.sqrt(dot(d, d))


def _single(T: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(T)):
        raise InputError(f"cannot build the {what}: degenerate or missing keypoints")
    return T


def palm_frame(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_palm_to_input (4, 4) of one frame's keypoints (J, 3) (see :func:`palm_frames`)."""
    return _single(palm_frames(np.asarray(keypoints, float), layout, hand), "palm frame")


def operator_frame(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_operator_to_input (4, 4) of one frame's keypoints (J, 3) (see :func:`operator_frames`)."""
    return _single(operator_frames(np.asarray(keypoints, float), layout, hand), "operator frame")


def palm_length(keypoints: np.ndarray, layout: Layout) -> float:
    """Wrist-to-middle-knuckle distance (m) of one frame's keypoints (J, 3)."""
    return float(palm_lengths(np.asarray(keypoints, float), layout))
