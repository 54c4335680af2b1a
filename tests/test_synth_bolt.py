"""Bolt-driving sessions of dextwist.synth (issue 16): ≥ 720° through ≥ 8 re-grasps, the head and the
fingertips advancing along the axis by the pitch, in the operator's world."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.errors import InputError
from dextwist.synth.bolt import M8_PITCH, bolt_grips, make_bolt_recording
from dextwist.synth.families import FAMILIES, family_suite, report_seeds
from dextwist.synth.noise import NoiseModel
from dextwist.synth.scripts import TRIPOD

DEG = np.pi / 180.0


def _tips(rec) -> np.ndarray:
    return rec.keypoints[:, [rec.layout.tips[f] for f in TRIPOD]]


def _circumcentre(P: np.ndarray) -> np.ndarray:
    a, b, c = P
    u, v = b - a, c - a
    w = np.cross(u, v)
    return a + (np.dot(u, u) * np.cross(v, w) + np.dot(v, v) * np.cross(w, u)) / (2 * np.dot(w, w))


def test_bolt_grips_turn_two_turns_through_many_regrasps():
    for seed in range(20):
        g = bolt_grips(np.random.default_rng(seed))
        assert g.sum() >= 720 * DEG and len(g) >= 9  # ≥ 8 re-grasps
        assert np.all(g >= 45 * DEG - 1e-9) and np.all(g <= 80 * DEG + 1e-9)
    with pytest.raises(InputError):
        bolt_grips(np.random.default_rng(0), total_deg=(2000.0, 2000.0), mean_grip_deg=200.0)


@pytest.mark.parametrize(("hand", "scale"), [("right", 1.0), ("left", 0.85)])
def test_the_tips_follow_the_head_as_it_advances(hand, scale):
    rec = make_bolt_recording(5, hand=hand, hand_scale=scale, noise=NoiseModel())
    tr = rec.truth
    turn = tr["truth_theta_world"]
    assert turn[-1] >= 720 * DEG and tr["truth_grip"].max() + 1 >= 9
    np.testing.assert_allclose(tr["truth_advance"], M8_PITCH * turn / (2 * np.pi))
    # the operator's tripod holds the head: its circumcentre moves along the axis by the advance
    tips, held = _tips(rec), np.flatnonzero(tr["truth_grip"] >= 0)
    c = np.array([_circumcentre(tips[t]) for t in held])
    n0 = np.cross(tips[held[0], 1] - tips[held[0], 0], tips[held[0], 2] - tips[held[0], 0])
    n0 /= np.linalg.norm(n0)
    d = c - c[0]
    adv = tr["truth_advance"][held] - tr["truth_advance"][held[0]]
    assert np.abs(np.abs(d @ n0) - adv).max() < 0.2e-3
    assert np.linalg.norm(d - np.outer(d @ n0, n0), axis=1).max() < 0.3e-3  # only along the axis
    # away from the palm (into the hole) for a right-hand thread driven in
    p_palm = rec.keypoints[held[-1], 0]
    assert np.linalg.norm(c[-1] - p_palm) > np.linalg.norm(c[0] - p_palm)
    assert adv[-1] == pytest.approx(tr["truth_advance"][-1] - tr["truth_advance"][held[0]])


def test_backing_out_and_the_thread_hand_set_the_advance_sign():
    out = make_bolt_recording(2, direction="out", noise=NoiseModel())
    assert out.truth["truth_theta_world"][-1] <= -720 * DEG and out.truth["truth_advance"][-1] < -2.5e-3
    left = make_bolt_recording(2, thread="left", noise=NoiseModel())
    assert left.truth["truth_theta_world"][-1] <= -720 * DEG and left.truth["truth_advance"][-1] > 2.5e-3
    with pytest.raises(InputError, match="direction"):
        make_bolt_recording(2, direction="sideways")


def test_bolt_family_is_registered_for_the_bolt_object():
    fam = FAMILIES["bolt_drive"]
    assert fam.object == "bolt" and fam.twist
    recs = family_suite("bolt_drive", report_seeds(2))
    assert {r.hand for r in recs} == {"right", "left"}
    for r in recs:
        assert r.truth["truth_theta_world"][-1] >= 720 * DEG
        assert r.truth["truth_grip"].max() + 1 >= 9
    from dextwist.sim.families import twist_family_names

    assert twist_family_names("bolt") == ["bolt_drive"]
    assert "bolt_drive" not in twist_family_names("cap") and "world_cap" in twist_family_names("cap")
