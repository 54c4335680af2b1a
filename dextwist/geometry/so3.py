"""SO(3) helpers over Pinocchio's ``log3``/``Jlog3`` (rotations in palm coordinates)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin


def _floats(a):
    return a.tolist() if isinstance(a, np.ndarray) else a


def log3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) rad of a rotation matrix (3, 3)."""
    return np.asarray(pin.log3(np.ascontiguousarray(R)))


def exp3(w: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a rotation vector (3,) rad."""
    return np.asarray(pin.exp3(np.ascontiguousarray(w, dtype=float)))


def Jlog3(R: np.ndarray) -> np.ndarray:
    """(3, 3) derivative of log3 with respect to a right (body) perturbation of R."""
    return np.asarray(pin.Jlog3(np.ascontiguousarray(R)))


def project_twist(R_new: np.ndarray, R_old: np.ndarray, axis: np.ndarray) -> float:
    """Signed rotation (rad) about ``axis`` of ``R_new R_oldᵀ`` (both in the same, palm, frame)."""
    return float(axis @ log3(R_new @ R_old.T))


def inplane_rotation(P_old, P_new, axis) -> float:
    """Least-squares rotation angle (rad) about unit ``axis`` taking the centred points P_old (k, 3)
    to the centred points P_new (k, 3): the 2-D Procrustes angle in the plane normal to the axis,
    atan2(Σ a·(p × q), Σ p⊥·q⊥). Points must already be centred. Arrays or nested sequences."""
    ax, ay, az = _floats(axis)
    s = c = 0.0
    for (px, py, pz), (qx, qy, qz) in zip(_floats(P_old), _floats(P_new)):
        s += ax * (py * qz - pz * qy) + ay * (pz * qx - px * qz) + az * (px * qy - py * qx)
        c += px * qx + py * qy + pz * qz - (ax * px + ay * py + az * pz) * (ax * qx + ay * qy + az * qz)
    return math.atan2(s, c)
