"""Named scenario families of synthetic recordings (issue 14), each a function of a seed.

A family draws everything it varies from its seed: the hand (left or right), its size (0.85, 1.0,
1.15 × the skeleton), the frame rate (30 or 90 Hz), the layout (``avp25``, with the wrist pose in the
world as the Vision Pro gives it, or ``mano21``), and the conditions the family is about. Every twist
family holds a cap fixed in the world (:mod:`dextwist.synth.world`), with 1 mm of tracking noise
unless it says otherwise.

Seeds are split in two, in code: **tuning seeds** (:data:`TUNING_SEEDS`, 0–999) are the only ones any
parameter of the library may be chosen on; **report seeds** (:data:`REPORT_SEEDS`, 1000 on) are the
only ones figures are reported on (``dextwist eval`` uses them by default).
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from dextwist.errors import InputError
from dextwist.recording import Recording
from dextwist.synth.noise import NoiseModel
from dextwist.synth.world import make_world_twist_recording

TUNING_SEEDS = range(0, 1000)
REPORT_SEEDS = range(1000, 1_000_000)


def tuning_seeds(n: int, start: int = 0) -> list[int]:
    """``n`` tuning seeds from ``start`` (choices of parameters are made on these only)."""
    seeds = list(range(TUNING_SEEDS.start + start, TUNING_SEEDS.start + start + n))
    if seeds and seeds[-1] not in TUNING_SEEDS:
        raise InputError(f"only {len(TUNING_SEEDS)} tuning seeds exist, asked for {start}+{n}")
    return seeds


def report_seeds(n: int, start: int = 0) -> list[int]:
    """``n`` report seeds from ``start`` (never used for a choice)."""
    return list(range(REPORT_SEEDS.start + start, REPORT_SEEDS.start + start + n))


@dataclass(frozen=True)
class Family:
    """A scenario family: ``make(seed)`` gives its recording for a seed; ``twist``: it has grips;
    ``object``: the kind of object its grips hold (a :mod:`dextwist.sim` object kind)."""

    name: str
    description: str
    make: Callable[[int], Recording]
    twist: bool = True
    object: str = "cap"


FAMILIES: dict[str, Family] = {}


def _register(name: str, description: str, twist: bool = True, object: str = "cap"):
    def deco(fn: Callable[[int], Recording]) -> Callable[[int], Recording]:
        FAMILIES[name] = Family(name, description, fn, twist, object)
        return fn

    return deco


def _draws(name: str, seed: int) -> np.random.Generator:
    """The family's own parameter stream for a seed (independent of the motion's)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(name.encode())]))


def _common(r: np.random.Generator, seed: int) -> dict:
    """Hand, size, rate and layout, cycling with the seed so every combination occurs in 24 seeds."""
    return {
        "hand": ("right", "left")[seed % 2],
        "hand_scale": (0.85, 1.0, 1.15)[seed % 3],
        "rate": (30.0, 90.0)[(seed // 2) % 2],
        "layout": ("avp25", "mano21")[(seed // 4) % 2],
    }


def _twist(name: str, seed: int, **kw) -> Recording:
    r = _draws(name, seed)
    p = _common(r, seed)
    p.setdefault("cap_radius", float(r.uniform(0.014, 0.020)))
    p.setdefault("axis_tilt_deg", float(r.uniform(0.0, 10.0)))
    p.setdefault("n_grips", int(r.integers(3, 5)))
    p.update(kw)
    p.setdefault("noise", NoiseModel(1.0))
    return make_world_twist_recording(seed, **p)


@_register("world_cap", "cap fixed in the world, the wrist approaching from 10–15 cm, drifting ≤ 6 mm / 2.5°")
def world_cap(seed: int) -> Recording:
    return _twist("world_cap", seed, approach_m=(0.10, 0.15), drift_mm=6.0, drift_deg=2.5)


@_register("regrasp_narrow", "re-grasps that open to 60–100 mm (the tripod's largest distance)")
def regrasp_narrow(seed: int) -> Recording:
    return _twist("regrasp_narrow", seed, open_span_m=(0.060, 0.100), n_grips=4)


@_register("regrasp_quick", "quick re-grasps: 0.2–0.6 s from leaving the rim to closing again, 60–100 mm")
def regrasp_quick(seed: int) -> Recording:
    return _twist("regrasp_quick", seed, open_span_m=(0.060, 0.100), open_time_s=(0.2, 0.6), n_grips=5)


@_register("counter_turn", "grips alternating in direction (turn, counter-turn)")
def counter_turn(seed: int) -> Recording:
    return _twist("counter_turn", seed, alternate=True, n_grips=4, open_span_m=(0.070, 0.100))


@_register("cap_geometry", "cap axis tilted 0–20° from the palm normal, radii 12–22 mm")
def cap_geometry(seed: int) -> Recording:
    r = _draws("cap_geometry/size", seed)
    for _ in range(8):  # a cap the hand cannot hold (a small cap for a large hand): draw again
        try:
            return _twist(
                "cap_geometry",
                seed,
                cap_radius=float(r.uniform(0.012, 0.022)),
                axis_tilt_deg=float(r.uniform(0.0, 20.0)),
            )
        except InputError:
            continue
    raise InputError(f"cap_geometry: no holdable cap drawn for seed {seed}")


@_register(
    "tracking_noise",
    "1–4 mm noise; NaN bursts over 1–5 % of frames (whole hand, fingertips, single tips); 1–2 glitch "
    "frames of 3–8 cm; EgoDex-like confidences",
)
def tracking_noise(seed: int) -> Recording:
    r = _draws("tracking_noise/noise", seed)
    noise = NoiseModel(
        noise_mm=float(r.uniform(1.0, 4.0)),
        dropout=float(r.uniform(0.01, 0.05)),
        tips_only_share=0.6,
        single_tip_share=0.5,
        n_glitches=int(r.integers(1, 3)),
        glitch_mm=(30.0, 80.0),
        glitch_hand_share=0.3,
        glitch_confidence=1.0,
        confidence="egodex",
    )
    return _twist("tracking_noise", seed, noise=noise, open_span_m=(0.070, 0.100))


@_register(
    "bolt_drive",
    "a bolt's round head driven in by 820–900° through 13–14 grips (M8, 1.25 mm per turn: the head "
    "advances 2.8–3.1 mm along its axis), bolt fixed in the world, the wrist approaching and drifting",
    object="bolt",
)
def bolt_drive(seed: int) -> Recording:
    from dextwist.synth.bolt import make_bolt_recording

    r = _draws("bolt_drive", seed)
    p = _common(r, seed)
    for _ in range(8):  # a head the hand cannot hold through its grips: draw again
        try:
            return make_bolt_recording(
                seed,
                head_radius=float(r.uniform(0.014, 0.020)),
                axis_tilt_deg=float(r.uniform(0.0, 10.0)),
                approach_m=(0.10, 0.15),
                drift_mm=6.0,
                drift_deg=2.5,
                noise=NoiseModel(1.0),
                **p,
            )
        except InputError:
            continue
    raise InputError(f"bolt_drive: no holdable bolt head drawn for seed {seed}")


@_register("gestures", "free-space gestures (wave, fist, point, pinch, flex): no twist", twist=False)
def gestures(seed: int) -> Recording:
    from dextwist.synth import make_gesture_recording

    r = _draws("gestures", seed)
    p = _common(r, seed)
    return make_gesture_recording(seed, duration=12.0, noise_mm=1.0, **p)


@_register(
    "key_unlock",
    "a world-fixed key pinched on its bow's faces, turned 60–90° to unlock (in one grip or two), or "
    "unlocked and turned back to lock; both directions (dextwist.synth.key)",
    object="key",
)
def key_unlock(seed: int) -> Recording:
    from dextwist.synth.key import key_family_params, make_key_recording

    r = _draws("key_unlock", seed)
    return make_key_recording(seed, **_common(r, seed), **key_family_params(seed, r))


def family_names() -> list[str]:
    return list(FAMILIES)


def get_family(name: str) -> Family:
    try:
        return FAMILIES[name]
    except KeyError:
        raise InputError(f"unknown scenario family {name!r}; known: {', '.join(FAMILIES)}") from None


def family_suite(name: str, seeds: Sequence[int]) -> list[Recording]:
    """The recordings of a family for the given seeds."""
    fam = get_family(name)
    return [fam.make(int(s)) for s in seeds]
