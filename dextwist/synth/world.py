"""Twist sessions on a cap fixed in the world, while the wrist approaches and drifts (issue 14).

The hand of :func:`dextwist.synth.make_twist_recording` holds a virtual cap fixed to its palm. Here the
cap stays where it is in the world: the wrist comes from ``approach_m`` away (10–15 cm by default), and
while it holds the cap it drifts by up to about ``drift_mm`` / ``drift_deg``; the fingertips follow the
rim in the world, so in the hand's own frame they move with the drift.

Truth (design §5, ``Recording.truth``):

- ``truth_theta`` (T,) rad: the twist of the tripod relative to the palm, about the cap axis (the
  palm-side normal, design §3.5), accumulated only over frames where the tips hold the rim. It is what
  the operator's fingers did, the quantity θ_task estimates and the robot's fingers reproduce (the robot
  arm follows the wrist, so the robot's object turns by it plus the wrist's own turn, as the human's);
- ``truth_theta_world`` (T,) rad: the cap's own angle in the world;
- ``truth_active`` (T,) bool, ``truth_phase`` (T,) int8, ``truth_axis_in_palm`` (T, 3) as in
  :mod:`dextwist.synth`; ``truth_grip`` (T,) int: the grip (0, 1, ...) the frame belongs to while the
  tips hold the rim, −1 elsewhere; ``truth_open_span`` (T,) m: after a grip, the largest tripod
  distance its release opens to (NaN before the first grip and in grips).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from dextwist.errors import InputError
from dextwist.human.layouts import get_layout
from dextwist.human.palm import palm_frame
from dextwist.recording import Recording
from dextwist.synth.motion import DEG, min_jerk, palm_down_base, to_world, wrist_poses
from dextwist.synth.noise import NoiseModel, apply_noise
from dextwist.synth.scripts import PHASE_APPROACH, PHASE_OPEN, Cap, grip_angles, place_cap, twist_session
from dextwist.synth.skeleton import MIRROR, HandSkeleton, to_layout

RIM_TOLERANCE_M = 0.5e-3


def _rng(seed: int, kind: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), 31, kind]))


def _approach_profile(phase: np.ndarray) -> np.ndarray:
    """(T,) 1 before the approach, falling to 0 at its end (min-jerk), 0 in the session, rising to
    1 over the final opening."""
    T = len(phase)
    s = np.zeros(T)
    app = np.flatnonzero(phase == PHASE_APPROACH)
    s[: app[0]] = 1.0
    s[app] = 1.0 - min_jerk((np.arange(len(app)) + 1) / len(app))
    tail = np.flatnonzero(phase != PHASE_OPEN)[-1] + 1
    n = T - tail
    if n > 0:
        s[tail:] = min_jerk((np.arange(n) + 1) / n)
    return s


def _twist_about(R: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """(T,) the twist angle (rad) of rotations R (T, 3, 3) about the unit ``axis`` (swing-twist)."""
    q = Rotation.from_matrix(R).as_quat()  # x, y, z, w
    return 2.0 * np.arctan2(q[:, :3] @ axis, q[:, 3])


def make_world_twist_recording(
    seed: int = 0,
    *,
    hand: str = "right",
    hand_scale: float = 1.0,
    rate: float = 30.0,
    n_grips: int = 4,
    grip_deg: tuple[float, float] = (30.0, 70.0),
    direction: str = "mixed",
    alternate: bool = False,
    cap_radius: float = 0.018,
    axis_tilt_deg: float = 10.0,
    approach_m: tuple[float, float] = (0.10, 0.15),
    drift_mm: float = 6.0,
    drift_deg: float = 2.5,
    open_span_m: tuple[float, float] | None = None,
    open_time_s: tuple[float, float] | None = None,
    noise: NoiseModel | None = None,
    layout: str = "avp25",
    grips: np.ndarray | None = None,
    cap: Cap | None = None,
    hold_s: tuple[float, float] = (0.1, 0.3),
    lead: float = 0.0,
) -> Recording:
    """A twist session on a world-fixed cap (see the module docstring), with its truth.

    ``alternate``: the grips alternate in sign (counter-turns); ``approach_m``: range of the distance
    (m) the wrist comes from; ``drift_mm``, ``drift_deg``: about the largest drift of the wrist in the
    session; ``open_span_m``, ``open_time_s``: as in :func:`dextwist.synth.scripts.twist_session`;
    ``noise``: the tracking imperfections (glitch frames are placed in the grips); ``grips``: the
    signed grip angles (rad, right-hand sense) instead of drawing ``n_grips`` of them; ``cap``: the
    held object (anything with :class:`~dextwist.synth.scripts.Cap`'s interface, e.g. a key's bow,
    :mod:`dextwist.synth.key`) instead of a cap of ``cap_radius`` tilted by ``axis_tilt_deg``;
    ``hold_s``: the range (s) of the hold after each twist; ``lead`` (m/rad): the cap moves
    along its axis (away from the palm for a positive ``lead``) by ``lead`` × its angle
    ``truth_theta_world`` (a bolt's head, :mod:`dextwist.synth.bolt`).
    """
    if hand not in ("right", "left"):
        raise InputError(f"hand must be 'right' or 'left', got {hand!r}")
    get_layout(layout)
    noise = noise or NoiseModel()
    rng = _rng(seed, 1)
    drawn = grip_angles(rng, n_grips, grip_deg, direction)
    grips = drawn if grips is None else np.asarray(grips, dtype=float)
    n_grips = len(grips)
    if alternate:
        grips = np.abs(grips) * np.where(np.arange(n_grips) % 2 == 0, 1.0, -1.0) * rng.choice([-1.0, 1.0])
    placed = place_cap(hand_scale, cap_radius, axis_tilt_deg, rng.uniform(0.0, 2.0 * np.pi))
    cap = placed if cap is None else cap
    sk = HandSkeleton(hand_scale, "right")
    r_w = _rng(seed, 2)  # the wrist's own stream
    R_base = palm_down_base(r_w)
    side = -1.0 if hand == "right" else 1.0
    p_base = np.array([r_w.uniform(0.30, 0.40), side * r_w.uniform(0.08, 0.16), r_w.uniform(1.10, 1.15)])
    d_app = np.array([-r_w.uniform(0.2, 0.6), side * r_w.uniform(-0.4, 0.4), 1.0])
    d_app *= r_w.uniform(*approach_m) / np.linalg.norm(d_app)
    S = MIRROR  # right-hand wrist coordinates ↔ this hand's (a reflection; its own inverse)
    out: dict[str, np.ndarray] = {}

    def cap_motion(phase: np.ndarray) -> np.ndarray:
        T = len(phase)
        t = np.arange(T) / float(rate)
        offset = _approach_profile(phase)[:, None] * d_app
        # smooth drift per axis of ~0.58 × the largest norm (three axes peak rarely together)
        W = wrist_poses(
            r_w, t, R_base, p_base, 0.58e-3 * drift_mm, 0.58 * drift_deg, extra_offset_in_world=offset
        )
        out["wrist"] = W
        W_ref = np.eye(4)
        W_ref[:3, :3], W_ref[:3, 3] = R_base, p_base
        M = np.linalg.inv(W) @ W_ref  # the cap's reference wrist frame in each frame's wrist frame
        if hand == "left":
            M = M.copy()
            M[:, :3, :3] = S @ M[:, :3, :3] @ S
            M[:, :3, 3] = M[:, :3, 3] @ S
        return M

    m = twist_session(
        rng,
        sk,
        rate,
        grips if hand == "right" else -grips,
        cap,
        open_span_m=open_span_m,
        open_time_s=open_time_s,
        cap_motion=cap_motion,
        hold_s=hold_s,
        advance_per_rad=lead if hand == "right" else -lead,
    )
    worst = float(m.tip_error[m.active].max(initial=0.0))
    if worst > RIM_TOLERANCE_M:
        raise InputError(
            f"the hand (scale {hand_scale}) cannot hold a world-fixed cap of radius {cap_radius} m tilted "
            f"{axis_tilt_deg}° through grips of {np.round(grips / DEG, 1)}°: tip error {worst * 1e3:.2f} mm"
        )
    wrist = out["wrist"]
    T = len(m.q)
    sign = 1.0 if hand == "right" else -1.0
    R_M = m.cap_pose[:, :3, :3]
    phi = m.theta + _twist_about(R_M, m.cap.axis)  # palm-relative angle, right-hand coordinates
    held = m.active & np.concatenate([[False], m.active[:-1]])
    truth_theta = sign * np.cumsum(np.where(held, np.diff(phi, prepend=phi[0]), 0.0))
    kp25 = sk.keypoints(m.q)
    kp_w = kp25 @ S if hand == "left" else kp25
    R_palm = palm_frame(kp_w[0], get_layout("avp25"), hand)[:3, :3]
    axis_w = np.einsum("tij,j->ti", R_M, m.cap.axis)
    if hand == "left":
        axis_w = axis_w @ S
    starts = m.active & ~np.concatenate([[False], m.active[:-1]])
    last = np.cumsum(starts) - 1  # the grip under way or last ended
    grip_id = np.where(m.active, last, -1)
    open_span = np.where(~m.active & (last >= 0), np.asarray(m.open_spans)[np.maximum(last, 0)], np.nan)
    truth = {
        "truth_theta": truth_theta,
        "truth_theta_world": sign * m.theta,
        "truth_active": m.active.copy(),
        "truth_axis_in_palm": axis_w @ R_palm,
        "truth_phase": m.phase.copy(),
        "truth_grip": grip_id,
        "truth_open_span": open_span,
    }
    kp = to_world(to_layout(kp_w, layout, hand_scale), wrist)
    kp, conf, _ = apply_noise(kp, layout, noise, seed, glitch_where=m.active)
    t = np.arange(T) / float(rate)
    src = (
        f"synth:world_twist(seed={seed}, hand={hand}, scale={hand_scale}, rate={rate:g}, "
        f"direction={direction}, alternate={alternate})"
    )
    return Recording(
        kp, layout, t, hand=hand, wrist=wrist, frame="world", confidence=conf, truth=truth, source=src
    )
