"""Bolt-driving sessions in the operator's world (issue 16): the operator tripod-pinches a bolt's round
head and drives it in by at least two full turns through many re-grasps, the head advancing along its
axis by the thread's pitch as it turns.

The bolt is fixed in the world like the cap of :mod:`dextwist.synth.world` (the wrist approaches from
10–15 cm, drifts by a few millimetres and degrees while it holds the head, and leaves); its head is the
world cap moved along its axis (away from the palm, into the hole, for a right-hand thread driven in)
by pitch × angle / 2π: the fingertips follow the head as it advances.

Truth (besides that of :func:`dextwist.synth.world.make_world_twist_recording`):

- ``truth_advance`` (T,) m: the head's advance along its axis since the start (positive into the hole),
  pitch × ``truth_theta_world`` / 2π for a right-hand thread (the pitch is in the recording's
  ``source``).
"""

from __future__ import annotations

import numpy as np

from dextwist.errors import InputError
from dextwist.recording import Recording
from dextwist.synth.motion import DEG
from dextwist.synth.noise import NoiseModel
from dextwist.synth.world import make_world_twist_recording

M8_PITCH = 0.00125  # m per turn (ISO coarse)
#: the largest grip the skeleton's tripod reaches on every hand size (tests/test_synth.py: ±80°)
GRIP_MAX_DEG = 80.0


def bolt_grips(
    rng: np.random.Generator,
    total_deg: tuple[float, float] = (820.0, 900.0),
    grip_deg: tuple[float, float] = (45.0, GRIP_MAX_DEG),
    mean_grip_deg: float = 68.0,
    min_grips: int = 9,
) -> np.ndarray:
    """(G,) grip angles (rad, all positive: driving in) whose sum is drawn in ``total_deg``: about
    ``mean_grip_deg`` each (at least ``min_grips`` of them, i.e. ``min_grips`` − 1 re-grasps), jittered
    by ±15 % and kept within ``grip_deg``."""
    lo, hi = grip_deg
    if not 0 < lo <= hi <= GRIP_MAX_DEG:
        raise InputError(f"grip_deg must satisfy 0 < lo ≤ hi ≤ {GRIP_MAX_DEG}, got {grip_deg}")
    total = float(rng.uniform(*total_deg))
    n = max(min_grips, int(np.ceil(total / mean_grip_deg)))
    if total / n > hi or total / n < lo:
        raise InputError(f"{total:.0f}° in {n} grips of {lo}–{hi}° is not possible")
    g = total / n * (1.0 + rng.uniform(-0.15, 0.15, n))
    for _ in range(50):  # renormalise to the total within the bounds
        g = np.clip(g * total / g.sum(), lo, hi)
        if abs(g.sum() - total) < 1e-9:
            break
    return g * DEG


def make_bolt_recording(
    seed: int = 0,
    *,
    hand: str = "right",
    hand_scale: float = 1.0,
    rate: float = 30.0,
    head_radius: float = 0.017,
    pitch: float = M8_PITCH,
    thread: str = "right",
    total_deg: tuple[float, float] = (820.0, 900.0),
    min_grips: int = 9,
    direction: str = "in",
    axis_tilt_deg: float = 5.0,
    approach_m: tuple[float, float] = (0.10, 0.15),
    drift_mm: float = 6.0,
    drift_deg: float = 2.5,
    open_span_m: tuple[float, float] | None = None,
    noise: NoiseModel | None = None,
    layout: str = "avp25",
) -> Recording:
    """A bolt-driving session (module docstring) with its truth.

    Args:
        seed: the motion's seed (grips, wrist, noise).
        hand, hand_scale, rate, layout: the operator's hand and the stream.
        head_radius: the head's radius (m) the operator's tips hold.
        pitch: the thread's pitch (m per turn); ``thread``: ``right`` or ``left``.
        total_deg: range of the total turn (deg) drawn for the session (820–900° by default: the
            intent may fall 10 % short of the operator's twist, and the bolt must still turn ≥ 720°), in at
            least ``min_grips`` grips (:func:`bolt_grips`).
        direction: ``in`` (driven in, the head advancing away from the palm for a right-hand thread)
            or ``out`` (backed out).
        axis_tilt_deg, approach_m, drift_mm, drift_deg, open_span_m, noise: as in
            :func:`dextwist.synth.world.make_world_twist_recording`.
    """
    if direction not in ("in", "out"):
        raise InputError(f"direction must be 'in' or 'out', got {direction!r}")
    if thread not in ("right", "left"):
        raise InputError(f"thread must be 'right' or 'left', got {thread!r}")
    if not 0 < pitch <= 0.01:
        raise InputError(f"pitch must be in (0, 0.01] m per turn, got {pitch!r}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 16, 1]))
    grips = bolt_grips(rng, total_deg, min_grips=min_grips)
    # a right-hand thread is driven in by a counter-clockwise turn about the axis pointing into the hole
    turn_sign = (1.0 if direction == "in" else -1.0) * (1.0 if thread == "right" else -1.0)
    lead = (1.0 if thread == "right" else -1.0) * pitch / (2.0 * np.pi)
    rec = make_world_twist_recording(
        seed,
        hand=hand,
        hand_scale=hand_scale,
        rate=rate,
        grips=turn_sign * grips,
        cap_radius=head_radius,
        axis_tilt_deg=axis_tilt_deg,
        approach_m=approach_m,
        drift_mm=drift_mm,
        drift_deg=drift_deg,
        open_span_m=open_span_m,
        noise=noise or NoiseModel(1.0),
        layout=layout,
        lead=lead,
    )
    truth = dict(rec.truth)
    truth["truth_advance"] = lead * np.asarray(truth["truth_theta_world"])
    src = (
        f"synth:bolt(seed={seed}, hand={hand}, scale={hand_scale}, rate={rate:g}, pitch={pitch}, {direction})"
    )
    return Recording(
        rec.keypoints,
        rec.layout,
        rec.timestamps,
        hand=rec.hand,
        wrist=rec.wrist,
        frame=rec.frame,
        confidence=rec.confidence,
        truth=truth,
        source=src,
    )
