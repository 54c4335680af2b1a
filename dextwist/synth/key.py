"""Key-unlock sessions (issue 16): the operator pinches a key's bow and turns it 60–90° to unlock.

The key is fixed in the world (its lock is), the wrist approaches and drifts as in
:mod:`dextwist.synth.world`, whose session machinery runs it with the key's bow as the held object
(:class:`KeyBow`) and a script of grips (:func:`key_script`):

- ``unlock``: one grip turns the key by 60–90°;
- ``unlock_lock``: one grip unlocks (60–90°), the hand lets go, re-grasps and turns it back to 0;
- ``regrasp``: the unlock in two grips, the first of 35–50° (past a lock's detent), the second the rest;
- ``regrasp_lock``: the unlock in two grips, then a third turns it back;

and in half the seeds the operator holds the key 0.8–1.5 s after each turn before letting go
(otherwise 0.1–0.3 s).

The bow is pinched on its two faces: the thumb's tip on one face, the index's and middle's side by side
on the other (the tripod with contacts on the plate's two faces, docs/simulation.md "Key"). The tip
keypoints (at the fingertips' ends, beyond the pads) sit ``face_mm`` from the bow's mid-plane; the
index and middle 1.4 × ``face_mm`` apart along the bow's width. The three tips stay non-collinear in the
plane across the key's axis, so the tripod's normal is the key's axis and the tripod's in-plane turn is
the key's turn (design §3.3–3.5 hold unchanged).

Truth (as :mod:`dextwist.synth.world`): ``truth_theta`` the key's angle relative to the palm,
``truth_theta_world`` its angle in the world (0 locked), plus ``truth_key_open`` (T,) bool: the key is
beyond the session's ``open_deg`` (the unlock angle, the smallest turn of the family: 60°) in the world.
Directions: the sign of the unlock cycles with the seed (a lock opening either way), the hand, size,
rate and layout as every family does (:mod:`dextwist.synth.families`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import InputError
from dextwist.recording import Recording
from dextwist.synth.motion import DEG
from dextwist.synth.noise import NoiseModel
from dextwist.synth.scripts import Cap, place_cap
from dextwist.synth.world import make_world_twist_recording

SCRIPTS = ("unlock", "unlock_lock", "regrasp", "regrasp_lock")
#: the smallest unlock turn of the family (deg): a session reaches it in the world
OPEN_DEG = 60.0
UNLOCK_DEG = (60.0, 90.0)
FIRST_REGRASP_DEG = (35.0, 50.0)
#: s: the hold of a session that holds the key after each turn (half the family's seeds)
HOLD_S = (0.8, 1.5)


@dataclass(frozen=True)
class KeyBow(Cap):
    """A key's bow held on its faces, in the (right-hand) wrist frame; :class:`Cap`'s interface.

    ``radius`` (3,) m: the distance of the thumb, index and middle tip keypoints from the key's axis
    (at the tips' nominal angles 180°, −35°, +35° about it: the thumb on the −e0 face, index and middle
    on the +e0 face). ``thickness`` m: the bow's own thickness; ``width`` m: its width along e1.
    """

    thickness: float = 0.0025
    width: float = 0.025

    def rim(self, angle: np.ndarray) -> np.ndarray:
        """(..., 3, 3) tip points at angles (..., 3) rad (the last axis: thumb, index, middle)."""
        a = np.asarray(angle, float)[..., None]
        r = np.asarray(self.radius, float)[:, None]
        return self.center + r * (np.cos(a) * self.e0 + np.sin(a) * self.e1)


def key_bow(hand_scale: float, face_mm: float, tilt_deg: float, tilt_azimuth: float) -> KeyBow:
    """The bow for a hand of ``hand_scale``: the tip keypoints ``face_mm`` (m × 1e-3) from the bow's
    mid-plane on either side (the index and middle, at ±35° about the axis, are then 2 tan 35° ×
    ``face_mm`` = 1.4 × ``face_mm`` apart), the key's axis tilted ``tilt_deg`` from the palm normal."""
    c = place_cap(hand_scale, 0.01, tilt_deg, tilt_azimuth)
    f = 1e-3 * face_mm
    r_f = f / np.cos(np.radians(35.0))
    return KeyBow(c.center, c.axis, c.e0, c.e1, np.array([f, r_f, r_f]))


def key_script(r: np.random.Generator, script: str, sign: float) -> np.ndarray:
    """(G,) signed grip angles (rad) of a session ``script`` (:data:`SCRIPTS`), unlocking in ``sign``."""
    if script not in SCRIPTS:
        raise InputError(f"key script must be one of {SCRIPTS}, got {script!r}")
    total = float(r.uniform(*UNLOCK_DEG))
    if script.startswith("regrasp"):
        first = float(r.uniform(*FIRST_REGRASP_DEG))
        grips = [first, total - first]
    else:
        grips = [total]
    if script.endswith("_lock"):
        grips.append(-total)
    return sign * np.array(grips) * DEG


def make_key_recording(
    seed: int = 0,
    *,
    script: str = "unlock",
    sign: float = 1.0,
    hand: str = "right",
    hand_scale: float = 1.0,
    rate: float = 30.0,
    face_mm: float = 10.0,
    tilt_deg: float = 5.0,
    noise: NoiseModel | None = None,
    layout: str = "avp25",
    approach_m: tuple[float, float] = (0.10, 0.15),
    drift_mm: float = 6.0,
    drift_deg: float = 2.5,
    hold_s: tuple[float, float] = (0.1, 0.3),
) -> Recording:
    """A key-unlock session on a world-fixed key (module docstring), with its truth; ``hold_s``: the
    range (s) of the hold after each turn, before the hand lets go."""
    if sign not in (1.0, -1.0):
        raise InputError(f"sign must be +1 or -1, got {sign!r}")
    r = np.random.default_rng(np.random.SeedSequence([int(seed), 16, 1]))
    grips = key_script(r, script, sign)
    bow = key_bow(hand_scale, face_mm * hand_scale, tilt_deg, r.uniform(0.0, 2.0 * np.pi))
    rec = make_world_twist_recording(
        seed,
        hand=hand,
        hand_scale=hand_scale,
        rate=rate,
        n_grips=len(grips),
        grips=grips,
        cap=bow,
        approach_m=approach_m,
        drift_mm=drift_mm,
        drift_deg=drift_deg,
        noise=noise or NoiseModel(1.0),
        layout=layout,
        hold_s=hold_s,
    )
    world = rec.truth["truth_theta_world"]
    rec.truth["truth_key_open"] = np.abs(world) >= (OPEN_DEG - 0.5) * DEG
    rec.source = rec.source.replace("synth:world_twist", f"synth:key_{script}")
    return rec


def key_family_params(seed: int, r: np.random.Generator) -> dict:
    """The script, direction, hold and geometry a ``key_unlock`` seed draws (the hand, size, rate and
    layout come from the family's common cycle)."""
    return {
        "script": SCRIPTS[(seed + seed // 4) % len(SCRIPTS)],
        "sign": (1.0, -1.0)[(seed // 3) % 2],
        "face_mm": float(r.uniform(8.0, 12.0)),
        "tilt_deg": float(r.uniform(0.0, 10.0)),
        "hold_s": HOLD_S if (seed // 6) % 2 else (0.1, 0.3),
    }
