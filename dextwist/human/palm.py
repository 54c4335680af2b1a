"""Palm frame {P} and operator frame {O} of a human hand (design §3.2)."""

from __future__ import annotations

import numpy as np

from dextwist.errors import InputError
from dextwist.geometry.tripod import cross
from dextwist.human.layouts import Layout


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < 1e-9:
        raise InputError(f"cannot build the {what}: degenerate or missing keypoints")
    return v / n


def palm_frame(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_palm_to_input (4, 4): the palm frame {P} in the frame of ``keypoints``.

    Origin at the wrist; x toward the index knuckle; z out of the palm (the side the fingers curl to):
    ``unit(x × v)`` for a right hand and ``unit(v × x)`` for a left one, with v toward the little knuckle.
    """
    p_w = keypoints[layout.wrist]
    x = _unit(keypoints[layout.index_knuckle] - p_w, "palm frame")
    v = keypoints[layout.little_knuckle] - p_w
    z = _unit(cross(x, v) if hand == "right" else cross(v, x), "palm frame")
    y = cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = p_w
    return T


def operator_frame(keypoints: np.ndarray, layout: Layout, hand: str) -> np.ndarray:
    """T_operator_to_input (4, 4): the operator frame {O} used to map hand shape onto a robot.

    x: the palm-side normal of the wrist–index–middle knuckle plane; z: toward the middle knuckle
    (orthogonalised); y = z × x (toward the thumb on a right hand).
    """
    p_w = keypoints[layout.wrist]
    u_i = keypoints[layout.index_knuckle] - p_w
    u_m = keypoints[layout.middle_knuckle] - p_w
    x = _unit(cross(u_i, u_m) if hand == "right" else cross(u_m, u_i), "operator frame")
    z = _unit(u_m - x * float(x @ u_m), "operator frame")
    y = cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = p_w
    return T


def palm_length(keypoints: np.ndarray, layout: Layout) -> float:
    """Wrist-to-middle-knuckle distance (m), the hand-size unit for relative gate thresholds."""
    return float(np.linalg.norm(keypoints[layout.middle_knuckle] - keypoints[layout.wrist]))
