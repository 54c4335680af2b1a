"""Key-unlock sessions of dextwist.synth.key (issue 16): scripts, the bow pinched on its faces, truth."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.errors import InputError
from dextwist.intent.face_pinch import face_pinch
from dextwist.synth.families import FAMILIES, tuning_seeds
from dextwist.synth.key import OPEN_DEG, SCRIPTS, make_key_recording
from dextwist.synth.noise import NoiseModel
from dextwist.synth.scripts import TRIPOD

DEG = np.pi / 180.0


def _tips(rec) -> np.ndarray:
    return rec.keypoints[:, [rec.layout.tips[f] for f in TRIPOD]]


@pytest.mark.parametrize("hand", ["right", "left"])
@pytest.mark.parametrize("script", SCRIPTS)
def test_key_scripts_turn_the_world_fixed_key_as_they_say(script, hand):
    sign = 1.0 if script in ("unlock", "regrasp_lock") else -1.0
    rec = make_key_recording(4, script=script, sign=sign, hand=hand, hand_scale=1.15, noise=NoiseModel())
    world, grip = rec.truth["truth_theta_world"], rec.truth["truth_grip"]
    n_grips = {"unlock": 1, "unlock_lock": 2, "regrasp": 2, "regrasp_lock": 3}[script]
    assert grip.max() + 1 == n_grips
    peak = world[np.argmax(np.abs(world))]
    assert np.sign(peak) == sign  # (counter-clockwise about the palm-side normal, either hand)
    assert 60 * DEG - 1e-6 <= abs(peak) <= 90 * DEG + 1e-6
    assert rec.truth["truth_key_open"].any() and np.abs(world).max() >= OPEN_DEG * DEG
    if script.endswith("_lock"):
        assert abs(world[-1]) < 1e-6  # turned back to the locked position
    else:
        assert abs(world[-1]) >= OPEN_DEG * DEG
    if script.startswith("regrasp"):  # the first grip stops past a detent, inside the lock's range
        first = world[np.flatnonzero(grip == 0)[-1]]
        assert 35 * DEG - 1e-6 <= abs(first) <= 50 * DEG + 1e-6
    # the bow is pinched on its faces, and stays where it is in the world while the wrist drifts
    tips = _tips(rec)
    held = np.flatnonzero(grip >= 0)
    centres = []
    for t in held[:: max(1, len(held) // 25)]:
        P = tips[t]
        a = np.cross(P[1] - P[0], P[2] - P[0])
        fp = face_pinch(P, a)
        assert fp.faces
        assert fp.gap == pytest.approx(2 * 10e-3 * 1.15, rel=0.12)  # face_mm 10 on either side
        centres.append(fp.centre)
    centres = np.array(centres)
    assert np.abs(centres - centres[0]).max() < 2.5e-3  # (the tips' ±4° jitter moves the midpoint)


def test_key_family_cycles_scripts_directions_and_hands():
    recs = [FAMILIES["key_unlock"].make(s) for s in tuning_seeds(8)]
    scripts = {r.source.split("(")[0].removeprefix("synth:key_") for r in recs}
    assert scripts == set(SCRIPTS)
    assert {r.hand for r in recs} == {"right", "left"}
    peaks = [r.truth["truth_theta_world"][np.argmax(np.abs(r.truth["truth_theta_world"]))] for r in recs]
    assert {float(np.sign(p)) for p in peaks} == {1.0, -1.0}
    assert all(r.truth["truth_key_open"].any() for r in recs)


def test_key_recording_rejects_bad_arguments():
    with pytest.raises(InputError, match="script"):
        make_key_recording(0, script="jiggle")
    with pytest.raises(InputError, match="sign"):
        make_key_recording(0, sign=0.5)


def test_a_held_key_stays_open_in_the_pinch():
    short = make_key_recording(2, script="unlock", noise=NoiseModel())
    held = make_key_recording(2, script="unlock", noise=NoiseModel(), hold_s=(1.0, 1.0))
    for rec, lo, hi in ((short, 0.1, 0.3), (held, 0.97, 1.03)):
        world, on = rec.truth["truth_theta_world"], rec.truth["truth_active"]
        still = on & (np.abs(world - world[on][-1]) < 1e-9)  # held at the final angle, tips on
        assert lo - 0.04 <= still.sum() / rec.rate <= hi + 0.04
    assert abs(held.truth["truth_theta_world"][-1]) >= OPEN_DEG * DEG
