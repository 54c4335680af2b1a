"""Generated recordings for the batch tests and the throughput benchmark.

:func:`demo_recording` uses :func:`dextwist.synth.make_twist_recording` when the synth package provides it,
else a small built-in generator: an ARKit-proportioned hand (:class:`dextwist.synth.skeleton.HandSkeleton`)
whose thumb, index and middle tips close on a 20 mm circle, turn it by 30–60° and open again, a few grips
in a row, with the wrist drifting slowly in a z-up world. Either way the recording is deterministic in
``seed``.
"""

from __future__ import annotations

import numpy as np

from dextwist.recording import Recording


def _rot_z(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((*np.shape(a), 3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def simple_twist_recording(seed: int = 0, n_frames: int = 300, rate: float = 30.0, hand: str = "right",
                           noise_m: float = 0.0) -> Recording:
    """A compact twist recording (world frame, avp25) with ``truth_theta``/``truth_active``."""
    from dextwist.synth.skeleton import FINGER_ORDER, HandSkeleton, default_pose

    rng = np.random.default_rng(seed)
    sk = HandSkeleton(scale=float(rng.uniform(0.95, 1.05)), hand="right")
    t = np.arange(n_frames) / rate
    # phase pattern per grip: open 0.6 s, close 0.4 s, twist 1.0 s, release 0.4 s
    seg = np.array([0.6, 0.4, 1.0, 0.4]) * rate
    period = int(seg.sum())
    u = np.arange(n_frames) % period
    grip = np.arange(n_frames) // period
    angles = np.radians(rng.uniform(30.0, 60.0, grip.max() + 1) * rng.choice([-1.0, 1.0], grip.max() + 1))
    b1, b2, b3 = np.cumsum(seg)[:3]
    closing = np.clip((u - seg[0]) / seg[1], 0.0, 1.0)
    opening = np.clip((u - b3) / seg[3], 0.0, 1.0)
    closed = np.where(u < b3, closing, 1.0 - opening)  # 0 open … 1 closed
    twist_u = np.clip((u - b2) / seg[2], 0.0, 1.0)
    twist_u = twist_u * twist_u * (3 - 2 * twist_u)
    done = np.concatenate([[0.0], np.cumsum(angles)])[grip]
    theta = done + angles[grip] * twist_u  # accumulated cap angle
    centre = np.array([0.125, -0.012, 0.055]) * sk.scale
    radius = 0.02 * sk.scale
    base = {"thumb": np.pi, "index": np.radians(-35.0), "middle": np.radians(35.0)}
    tips = {}
    for f, a0 in base.items():
        r = radius + (1.0 - closed) * 0.035 * sk.scale
        ang = a0 + theta - done  # the rim turns with the grip; re-grasps start from the nominal hold
        ang = np.where(u < b2, a0, ang)
        p = centre + np.stack([r * np.cos(ang), r * np.sin(ang), -(1.0 - closed) * 0.01], axis=1)
        tips[f] = p
    q = np.tile(default_pose().reshape(-1), (n_frames, 1))
    for f in ("thumb", "index", "middle"):
        k = FINGER_ORDER.index(f)
        qf, _ = sk.solve_tip_path(f, tips[f])
        q[:, 4 * k: 4 * k + 4] = qf
    kp_w = sk.keypoints(q, "avp25")
    if hand == "left":
        kp_w = kp_w * np.array([1.0, -1.0, 1.0])
    # wrist: palm down, fingers forward, slow drift
    R0 = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    yaw = np.radians(rng.uniform(-20, 20)) + 0.05 * np.sin(2 * np.pi * t / 7.0)
    R = _rot_z(yaw) @ R0
    p = np.array([0.4, 0.0, 1.0]) + 0.02 * np.stack([np.sin(t / 3.0), np.cos(t / 4.0), np.sin(t / 5.0)], 1)
    wrist = np.tile(np.eye(4), (n_frames, 1, 1))
    wrist[:, :3, :3] = R
    wrist[:, :3, 3] = p
    kp = np.einsum("tij,tkj->tki", R, kp_w) + p[:, None, :]
    if noise_m > 0:
        kp = kp + rng.normal(0.0, noise_m, kp.shape)
    active = (u >= b1) & (u < b3)
    return Recording(keypoints=kp, layout="avp25", timestamps=t, hand=hand, wrist=wrist, frame="world",
                     truth={"truth_theta": theta, "truth_active": active}, source=f"demo seed {seed}")


def demo_recording(seed: int = 0, n_grips: int = 4, rate: float = 30.0, layout: str = "avp25") -> Recording:
    """A generated twist recording (about 40 + 70 × ``n_grips`` frames at 30 Hz): synth's generator
    (:func:`dextwist.synth.make_twist_recording`) when available, else :func:`simple_twist_recording`."""
    try:
        from dextwist.synth import make_twist_recording
    except ImportError:
        if layout != "avp25":
            raise
        return simple_twist_recording(seed, int((1.4 + 2.4 * n_grips) * rate), rate)
    return make_twist_recording(seed, n_grips=n_grips, rate=rate, layout=layout)
