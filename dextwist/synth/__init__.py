"""Synthetic recordings of a human hand with known truth: tripod twisting of a virtual cap, gestures.

Recordings follow the file contract (design §5): ``keypoints`` (T, J, 3) m in the world frame (z up,
the hand 1.0–1.2 m above the floor), ``wrist`` (T, 4, 4) = T_wrist_to_world, ``confidence`` (T, J),
and truth arrays in ``Recording.truth``:

- ``truth_theta`` (T,) rad: the cap's accumulated angle, counter-clockwise about the cap axis oriented
  along the palm normal (design §3.5); it changes only while the tips hold the rim (ratchet);
- ``truth_active`` (T,) bool: the tips are on the rim (from the frame they reach it to the last frame
  before they leave it);
- ``truth_axis_in_palm`` (T, 3): the cap axis in the palm frame {P} (a · z_P > 0); NaN in gestures;
- ``truth_phase`` (T,) int8 (twist; codes ``PHASE_*`` of :mod:`dextwist.synth.scripts`) or
  ``truth_gesture`` (T,) int8 (gestures; codes of :data:`dextwist.synth.gestures.GESTURE_CODE`).

Conventions. Wrist frame {W} (:mod:`dextwist.synth.skeleton`): origin at the wrist keypoint, +x along
the middle metacarpal (the middle knuckle is on +x), +z out of the palm (the side the fingers curl
toward), +y = z × x (toward the little finger on a right hand; a left hand is the mirror image y → −y,
so its +y points toward the thumb; both frames right-handed). The palm frame {P} of
:func:`dextwist.human.palm.palm_frame` then has x toward the index knuckle (15° from +x_W), z 6° from
+z_W (the palm's arch), y toward the little finger (right) or the thumb (left: x and z mirror, y = z × x).
The cap is fixed relative to the palm (a virtual cap; :mod:`dextwist.synth.scripts`): centre
(125, −12, 55) mm × hand scale in {W} of a right hand, 3 cm beyond the knuckles and 5.5 cm out of the
palm. The wrist drifts in the world by a few mm and degrees. Motion and noise come from independent
streams of the seed: the same seed with and without noise gives the same underlying motion.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from dextwist.errors import InputError
from dextwist.human.layouts import get_layout
from dextwist.human.palm import palm_frame
from dextwist.recording import Recording, save_recording
from dextwist.synth.gestures import GestureMotion, gesture_session
from dextwist.synth.motion import DEG, min_jerk, palm_down_base, to_world, wrist_poses
from dextwist.synth.noise import NoiseModel, apply_noise
from dextwist.synth.scripts import (
    PHASE_APPROACH,
    PHASE_OPEN,
    TwistMotion,
    grip_angles,
    place_cap,
    twist_session,
)
from dextwist.synth.skeleton import MIRROR, HandSkeleton, to_layout

__all__ = [
    "HandSkeleton",
    "make_gesture_recording",
    "make_twist_recording",
    "standard_suite",
    "write_suite",
]

RIM_TOLERANCE_M = 0.5e-3
APPROACH_LIFT_M = 0.03


def _motion_rng(seed: int, kind: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), kind]))


def _check_hand(hand: str) -> None:
    if hand not in ("right", "left"):
        raise InputError(f"hand must be 'right' or 'left', got {hand!r}")


def _approach_lift(phase: np.ndarray, height: float) -> np.ndarray:
    """(T, 3) world offset: the hand starts ``height`` m higher, lowers in the approach, rises at the end."""
    T = len(phase)
    z = np.zeros(T)
    app = np.flatnonzero(phase == PHASE_APPROACH)
    z[: app[0]] = height
    z[app] = height * (1.0 - min_jerk((np.arange(len(app)) + 1) / len(app)))
    tail = np.flatnonzero(phase != PHASE_OPEN)[-1] + 1  # the final opening
    n = T - tail
    if n > 0:
        z[tail:] = height * min_jerk((np.arange(n) + 1) / n)
    out = np.zeros((T, 3))
    out[:, 2] = z
    return out


def _finish(
    kp25_right: np.ndarray,
    hand: str,
    scale: float,
    rate: float,
    wrist: np.ndarray,
    layout: str,
    truth: dict[str, np.ndarray],
    noise: NoiseModel,
    seed: int,
    source: str,
) -> Recording:
    kp_w = kp25_right @ MIRROR if hand == "left" else kp25_right
    kp = to_world(to_layout(kp_w, layout, scale), wrist)
    kp, conf, _ = apply_noise(kp, layout, noise, seed)
    t = np.arange(len(kp)) / float(rate)
    return Recording(
        kp, layout, t, hand=hand, wrist=wrist, frame="world", confidence=conf, truth=truth, source=source
    )


def twist_motion(
    seed: int = 0,
    *,
    hand: str = "right",
    hand_scale: float = 1.0,
    rate: float = 30.0,
    n_grips: int = 4,
    grip_deg: tuple[float, float] = (30.0, 70.0),
    direction: str = "mixed",
    cap_radius: float = 0.018,
    axis_tilt_deg: float = 10.0,
) -> tuple[TwistMotion, np.random.Generator]:
    """The noise-free twist session of a seed in right-hand wrist coordinates (grips signed as truth
    for ``hand``), and the motion generator's state after it (for the wrist pose)."""
    _check_hand(hand)
    if not (0.005 <= cap_radius <= 0.05):
        raise InputError(f"cap_radius {cap_radius} m is outside 5–50 mm")
    rng = _motion_rng(seed, 1)
    grips = grip_angles(rng, n_grips, grip_deg, direction)
    cap = place_cap(hand_scale, cap_radius, axis_tilt_deg, rng.uniform(0.0, 2.0 * np.pi))
    sk = HandSkeleton(hand_scale, "right")
    # a left hand is the mirror image: a turn of +g for it is −g in right-hand coordinates
    m = twist_session(rng, sk, rate, grips if hand == "right" else -grips, cap)
    worst = float(m.tip_error[m.active].max(initial=0.0))
    if worst > RIM_TOLERANCE_M:
        raise InputError(
            f"the hand (scale {hand_scale}) cannot hold a cap of radius {cap_radius} m tilted "
            f"{axis_tilt_deg}° through grips of {np.round(grips / DEG, 1)}°: tip error {worst * 1e3:.2f} mm"
        )
    return m, rng


def make_twist_recording(
    seed: int = 0,
    *,
    hand: str = "right",
    hand_scale: float = 1.0,
    rate: float = 30.0,
    n_grips: int = 4,
    grip_deg: tuple[float, float] = (30.0, 70.0),
    direction: str = "mixed",
    cap_radius: float = 0.018,
    axis_tilt_deg: float = 10.0,
    noise_mm: float = 0.0,
    dropout: float = 0.0,
    glitch_rate: float = 0.0,
    layout: str = "avp25",
) -> Recording:
    """A tripod twist session (approach, n_grips × [close, twist, release, return], open) with truth.

    ``grip_deg`` (deg) bounds each grip's magnitude; ``direction``: ``positive`` | ``negative`` |
    ``mixed``; ``cap_radius`` m; ``axis_tilt_deg`` the cap axis' tilt from the palm normal; noise as
    in :class:`dextwist.synth.noise.NoiseModel`; ``layout``: avp25, avp27 or mano21.
    """
    get_layout(layout)
    noise = NoiseModel(noise_mm, dropout, glitch_rate)
    m, rng = twist_motion(
        seed,
        hand=hand,
        hand_scale=hand_scale,
        rate=rate,
        n_grips=n_grips,
        grip_deg=grip_deg,
        direction=direction,
        cap_radius=cap_radius,
        axis_tilt_deg=axis_tilt_deg,
    )
    sk = HandSkeleton(hand_scale, "right")
    kp25 = sk.keypoints(m.q)
    T = len(kp25)
    sign = 1.0 if hand == "right" else -1.0
    axis_w = m.cap.axis if hand == "right" else MIRROR @ m.cap.axis
    kp0 = kp25[0] @ MIRROR if hand == "left" else kp25[0]
    R_palm = palm_frame(kp0, get_layout("avp25"), hand)[:3, :3]
    axis_p = R_palm.T @ axis_w
    t = np.arange(T) / float(rate)
    side = -1.0 if hand == "right" else 1.0
    p_base = np.array([rng.uniform(0.30, 0.40), side * rng.uniform(0.08, 0.16), rng.uniform(1.10, 1.15)])
    wrist = wrist_poses(
        rng,
        t,
        palm_down_base(rng),
        p_base,
        drift_m=0.003,
        drift_deg=2.5,
        extra_offset_in_world=_approach_lift(m.phase, APPROACH_LIFT_M),
    )
    truth = {
        "truth_theta": sign * m.theta,
        "truth_active": m.active.copy(),
        "truth_axis_in_palm": np.tile(axis_p, (T, 1)),
        "truth_phase": m.phase.copy(),
    }
    src = f"synth:twist(seed={seed}, hand={hand}, scale={hand_scale}, direction={direction})"
    return _finish(kp25, hand, hand_scale, rate, wrist, layout, truth, noise, seed, src)


def gesture_motion(
    seed: int = 0, *, hand_scale: float = 1.0, rate: float = 30.0, duration: float = 8.0
) -> tuple[GestureMotion, np.random.Generator]:
    """The noise-free gesture session of a seed (right-hand wrist coordinates) and the generator after it."""
    rng = _motion_rng(seed, 2)
    return gesture_session(rng, HandSkeleton(hand_scale, "right"), rate, duration), rng


def make_gesture_recording(
    seed: int = 0,
    *,
    hand: str = "right",
    hand_scale: float = 1.0,
    rate: float = 30.0,
    duration: float = 8.0,
    noise_mm: float = 0.0,
    layout: str = "avp25",
) -> Recording:
    """Free-space gestures (wave, fist, point, pinch, flex; no tripod grip) for ``duration`` s."""
    _check_hand(hand)
    get_layout(layout)
    m, rng = gesture_motion(seed, hand_scale=hand_scale, rate=rate, duration=duration)
    kp25 = HandSkeleton(hand_scale, "right").keypoints(m.q)
    T = len(kp25)
    t = np.arange(T) / float(rate)
    side = -1.0 if hand == "right" else 1.0
    p_base = np.array([rng.uniform(0.28, 0.42), side * rng.uniform(0.05, 0.2), rng.uniform(1.05, 1.15)])
    R0 = palm_down_base(rng, pitch_deg=(-10.0, 30.0), yaw_deg=40.0, roll_deg=45.0)
    freq = rng.uniform(1.2, 2.0)
    wave = np.zeros((T, 3))
    wave[:, 2] = 0.45 * m.wave * np.sin(2 * np.pi * freq * t)  # about the palm normal (side to side)
    wrist = wrist_poses(rng, t, R0, p_base, drift_m=0.03, drift_deg=12.0, extra_rotvec_in_wrist=wave)
    truth = {
        "truth_theta": np.zeros(T),
        "truth_active": np.zeros(T, bool),
        "truth_axis_in_palm": np.full((T, 3), np.nan),
        "truth_gesture": m.gesture.copy(),
    }
    src = f"synth:gesture(seed={seed}, hand={hand}, scale={hand_scale})"
    return _finish(kp25, hand, hand_scale, rate, wrist, layout, truth, NoiseModel(noise_mm), seed, src)


# ---- the standard suites ---------------------------------------------------------------------------

_SCALES = (0.85, 1.0, 1.15)
_DIRECTIONS = ("positive", "negative", "mixed")
_RADII = (0.018, 0.014, 0.022, 0.016, 0.024, 0.020)  # i % 6: 0.85 gets 18/16 mm, 1.0 14/24, 1.15 22/20
_TILTS = (10.0, 0.0, 20.0, 5.0, 15.0)
_N_GRIPS = (4, 3, 5)


def suite_params(kind: str = "twist", n: int = 20, seed: int = 0, **overrides: Any) -> list[dict[str, Any]]:
    """The keyword arguments of each recording of :func:`standard_suite` (deterministic)."""
    if kind not in ("twist", "gesture"):
        raise InputError(f"kind must be 'twist' or 'gesture', got {kind!r}")
    hands = tuple(overrides.pop("hands", ("right",)))
    for h in hands:
        _check_hand(h)
    out = []
    for i in range(n):
        p: dict[str, Any] = {
            "seed": int(seed) * 1000 + i,
            "hand": hands[i % len(hands)],
            "hand_scale": _SCALES[i % 3],
        }
        if kind == "twist":
            p.update(
                direction=_DIRECTIONS[(i // 3) % 3],
                cap_radius=_RADII[i % 6],
                axis_tilt_deg=_TILTS[i % 5],
                n_grips=_N_GRIPS[(i // 9) % 3],
            )
        else:
            p.update(duration=15.0)
        p.update(overrides)
        out.append(p)
    return out


def standard_suite(kind: str = "twist", n: int = 20, seed: int = 0, **overrides: Any) -> list[Recording]:
    """A fixed, deterministic set of recordings.

    Twist: hand scales 0.85/1.0/1.15 (i % 3), directions positive/negative/mixed ((i // 3) % 3), cap
    radii 14–24 mm (i % 6; at most 18 mm for the small hand), tilts 0–20° (i % 5), 3–5 grips.
    Gesture: the same scales, 15 s each (all five gestures). ``hands=("right", "left")`` alternates
    hands (default right only); other keyword arguments go to every recording (e.g. ``noise_mm``,
    ``rate``, ``layout``) and override the table.
    """
    make = make_twist_recording if kind == "twist" else make_gesture_recording
    return [make(**p) for p in suite_params(kind, n, seed, **overrides)]


def write_suite(
    out_dir: str | os.PathLike, kind: str = "twist", n: int = 20, seed: int = 0, **overrides: Any
) -> list[Path]:
    """Write :func:`standard_suite` as ``<out_dir>/<kind>_<i:03d>_<hand>.npz``; returns the paths."""
    out = Path(out_dir)
    make = make_twist_recording if kind == "twist" else make_gesture_recording
    return [
        save_recording(out / f"{kind}_{i:03d}_{p['hand']}.npz", make(**p))
        for i, p in enumerate(suite_params(kind, n, seed, **overrides))
    ]
