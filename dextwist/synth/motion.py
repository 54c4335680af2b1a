"""Small building blocks of the scripted motions: timing, interpolation, rotations, wrist poses in the world.

World frame: z up, metres (the Vision Pro stream after its y-up → z-up conversion); the floor at z = 0.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

DEG = np.pi / 180.0


def min_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile s(u) = 10u³ − 15u⁴ + 6u⁵ for u in [0, 1] (clipped)."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def n_frames(duration_s: float, rate: float) -> int:
    """Frames of a segment lasting ``duration_s`` seconds at ``rate`` Hz (at least one)."""
    return max(1, round(duration_s * rate))


def ramp(a: np.ndarray | float, b: np.ndarray | float, n: int) -> np.ndarray:
    """(n, ...) min-jerk samples from a (excluded) to b (included, the last sample is exactly b)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    s = min_jerk(np.arange(1, n + 1) / n).reshape(-1, *([1] * a.ndim))
    out = a + (b - a) * s
    out[-1] = b
    return out


def hold(a: np.ndarray | float, n: int) -> np.ndarray:
    """(n, ...) copies of a."""
    a = np.asarray(a, float)
    return np.repeat(a[None], n, axis=0)


def rotation(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """(..., 3, 3) rotation about the unit ``axis`` (3,) by ``angle`` (...,) rad (Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    ang = np.asarray(angle, float)[..., None, None]
    return np.eye(3) + np.sin(ang) * K + (1.0 - np.cos(ang)) * (K @ K)


def smooth_noise(
    rng: np.random.Generator,
    t: np.ndarray,
    amplitude: float,
    periods: tuple[float, float],
    n_terms: int = 3,
    dims: int = 3,
) -> np.ndarray:
    """(T, dims) a smooth random signal: sums of sinusoids with random periods (s) and phases.

    Each dimension has a peak amplitude of about ``amplitude`` (the terms' amplitudes sum to it).
    """
    out = np.zeros((len(t), dims))
    for d in range(dims):
        w = rng.uniform(0.5, 1.0, n_terms)
        w *= amplitude / w.sum()
        per = rng.uniform(*periods, n_terms)
        ph = rng.uniform(0.0, 2 * np.pi, n_terms)
        out[:, d] = np.sum(w * np.sin(2 * np.pi * t[:, None] / per + ph), axis=1)
    return out


def wrist_poses(
    rng: np.random.Generator,
    t: np.ndarray,
    R_base: np.ndarray,
    p_base: np.ndarray,
    drift_m: float,
    drift_deg: float,
    extra_rotvec_in_wrist: np.ndarray | None = None,
    extra_offset_in_world: np.ndarray | None = None,
) -> np.ndarray:
    """(T, 4, 4) T_wrist_to_world: a base pose with smooth drift (m, deg peak) and optional extras.

    ``extra_rotvec_in_wrist`` (T, 3) rad turns the hand about wrist-frame axes (e.g. waving);
    ``extra_offset_in_world`` (T, 3) m moves it (e.g. the approach to the cap).
    """
    T = len(t)
    p = p_base + smooth_noise(rng, t, drift_m, (2.5, 9.0))
    rv = smooth_noise(rng, t, drift_deg * DEG, (3.0, 10.0))
    R = R_base @ Rotation.from_rotvec(rv).as_matrix()
    if extra_rotvec_in_wrist is not None:
        R = R @ Rotation.from_rotvec(extra_rotvec_in_wrist).as_matrix()
    if extra_offset_in_world is not None:
        p = p + extra_offset_in_world
    out = np.tile(np.eye(4), (T, 1, 1))
    out[:, :3, :3] = R
    out[:, :3, 3] = p
    return out


def palm_down_base(
    rng: np.random.Generator,
    pitch_deg: tuple[float, float] = (0.0, 15.0),
    yaw_deg: float = 25.0,
    roll_deg: float = 8.0,
) -> np.ndarray:
    """(3, 3) R_wrist_to_world with the palm facing down (wrist +z → world −z), fingers forward (+x).

    The fingers pitch down by ``pitch_deg`` (range), the hand yaws by up to ±``yaw_deg`` about the
    world's z and rolls by up to ±``roll_deg`` about its fingers.
    """
    R0 = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])  # columns: x, y, z of wrist
    pitch = rng.uniform(*pitch_deg) * DEG
    yaw = rng.uniform(-yaw_deg, yaw_deg) * DEG
    roll = rng.uniform(-roll_deg, roll_deg) * DEG
    R_pitch = rotation(np.array([0.0, 1.0, 0.0]), pitch)  # world y: turns +x toward −z
    R_yaw = rotation(np.array([0.0, 0.0, 1.0]), yaw)
    R_roll = rotation(np.array([1.0, 0.0, 0.0]), roll)  # about the wrist's own x
    return R_yaw @ R_pitch @ R0 @ R_roll


def to_world(kp_in_wrist: np.ndarray, T_wrist_to_world: np.ndarray) -> np.ndarray:
    """(T, J, 3) world keypoints from wrist-frame keypoints (T, J, 3) and poses (T, 4, 4)."""
    R = T_wrist_to_world[:, :3, :3]
    return np.einsum("tij,tkj->tki", R, kp_in_wrist) + T_wrist_to_world[:, None, :3, 3]
