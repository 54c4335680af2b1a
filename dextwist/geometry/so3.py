"""SO(3) helpers over Pinocchio's ``log3``/``Jlog3`` (rotations in palm coordinates)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def log3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) rad of a rotation matrix (3, 3)."""
    return np.asarray(pin.log3(np.ascontiguousarray(R)))


def Jlog3(R: np.ndarray) -> np.ndarray:
    """(3, 3) derivative of log3 with respect to a right (body) perturbation of R."""
    return np.asarray(pin.Jlog3(np.ascontiguousarray(R)))


def project_twist(R_new: np.ndarray, R_old: np.ndarray, axis: np.ndarray) -> float:
    """Signed rotation (rad) about ``axis`` of ``R_new R_oldᵀ`` (both in the same, palm, frame)."""
    return float(axis @ log3(R_new @ R_old.T))


def best_rotation(P_old: np.ndarray, P_new: np.ndarray) -> np.ndarray:
    """Least-squares rotation R (3, 3) with P_new - mean ≈ R (P_old - mean) (Kabsch), points as rows."""
    A = P_old - P_old.mean(axis=0)
    B = P_new - P_new.mean(axis=0)
    H = A.T @ B
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    return Vt.T @ D @ U.T
