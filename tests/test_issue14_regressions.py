"""Regression tests of issue 14's failure classes, each on short recordings of dextwist.synth's
scenario families: merged re-grasps at 75–85 mm openings, real-like low confidences, glitch frames,
jitter over the joint velocity limit, and the intent's error against the true twist at 3.5 mm of
tracking noise."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dextwist.evaluation.metrics import grip_counts, velocity_over
from dextwist.evaluation.runner import run_recording
from dextwist.intent import IntentEstimator
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter
from dextwist.synth.families import tuning_seeds
from dextwist.synth.noise import NoiseModel
from dextwist.synth.world import make_world_twist_recording

DEG = np.pi / 180.0


@pytest.fixture(scope="module")
def rt():
    return Retargeter(load_config("default"))


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_regrasps_opening_75_to_85_mm_are_never_merged(rt, rate):
    """Issue 14, 1: re-grasps that open to 75-85 mm (below d_off) ended the episode; the fingers'
    return was read as a counter-twist of ~50 deg. Now each grip is its own episode and θ_task
    does not move between grips, with NaN bursts in the releases too."""
    noise = NoiseModel(1.0, dropout=0.03, tips_only_share=0.5)
    for seed in tuning_seeds(2, start=40):
        rec = make_world_twist_recording(
            seed, rate=rate, n_grips=3, open_span_m=(0.075, 0.085), open_time_s=(0.3, 0.6), noise=noise
        )
        res = run_recording(rt, rec)
        n, merged, missed = grip_counts(res)
        assert (n, merged, missed) == (3, 0, 0)
        between = ~res["truth_active"] & (np.cumsum(res["truth_active"]) > 0) & ~res["active"]
        th = res["theta_task"]
        # the frame that ends an episode may set θ back (the release roll-back), not after it
        after_end = between[1:] & ~res["active"][:-1]
        moved = np.abs(np.diff(th))[after_end]
        assert moved.max(initial=0.0) < 1e-12  # nothing integrated while released


def test_real_like_low_confidences_do_not_hold_frames(rt):
    """Issue 14, 2: EgoDex-like fingertip confidences (medians 0.38-0.75) held 30-78 % of frames
    with min_confidence 0.3. A positive confidence is a measurement: nothing held; a tip reported
    with confidence 0 (not seen) still holds."""
    rec = make_world_twist_recording(3, n_grips=2, noise=NoiseModel(1.0, confidence="egodex"))
    tips = [rec.layout.tips[f] for f in ("thumb", "index", "middle")]
    assert np.mean(rec.confidence[:, tips].min(axis=1) < 0.5) > 0.5  # as in EgoDex: 83-100 %
    res = run_recording(rt, rec)
    assert not res["held"].any()
    rec.confidence[50:53, tips[2]] = 0.0
    assert run_recording(rt, rec)["held"][50:53].all()


@pytest.mark.parametrize("hand_share", [0.0, 1.0])
def test_glitch_frames_never_reach_the_command(rt, hand_share):
    """Issue 14, 3: a frame whose keypoints jump 3-8 cm gave a 38 deg joint step and back. Now its
    command is the last one, and every result field of every frame comes from the q returned."""
    noise = NoiseModel(
        1.0, n_glitches=2, glitch_mm=(30.0, 80.0), glitch_hand_share=hand_share, glitch_confidence=1.0
    )
    for seed in tuning_seeds(2, start=60):
        rec = make_world_twist_recording(seed, n_grips=2, noise=noise)
        clean = make_world_twist_recording(seed, n_grips=2, noise=NoiseModel(1.0))
        glitch = np.flatnonzero(np.abs(rec.keypoints - clean.keypoints).max(axis=(1, 2)) > 0.02)
        assert len(glitch) == 2
        rt.reset()
        prev = None
        for k in range(len(rec)):
            r = rt.step(rec[k])
            if k in glitch:
                assert r.held and np.array_equal(r.q, prev)
            if r.intent.active and r.grip is not None:
                theta, tri = rt.twist_objective.measure(r.q)
                assert r.theta_episode == pytest.approx(theta, abs=1e-12)
                a_ref = r.grip.reference.a_ref
                assert r.axis_dev == pytest.approx(np.arccos(min(1.0, abs(tri.normal @ a_ref))), abs=1e-9)
                P = r.grip.tips  # the tripod at activation
                e_act = np.linalg.norm(P[[0, 0, 1]] - P[[1, 2, 2]], axis=1)
                d = np.abs(tri.closure - e_act).max()
                assert r.closure_change == pytest.approx(d, abs=1e-9)
            prev = r.q


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_jitter_never_drives_a_joint_over_its_velocity_limit(rt, rate):
    """Issue 14, 4: with 1-4 mm noise 16-19 % of frames commanded a joint faster than 2π rad/s. Now no
    frame moves any joint faster than RobotHand.v_max, and the twist still follows."""
    rec = make_world_twist_recording(5, rate=rate, n_grips=2, noise=NoiseModel(4.0))
    res = run_recording(rt, rec)
    assert not velocity_over(res).any()
    assert np.allclose(res["v_limit"], rt.hand.v_max)
    a = res["active"] & res["truth_active"]
    assert a.sum() > 0.3 * res["truth_active"].sum()


def _intent_truth_rmse_deg(rt: Retargeter, rec) -> float:
    """θ_task of the intent estimator alone (the pipeline's human stage, its config) against the true
    twist over each true grip, both from the grip's first frame (as Table I's truth RMSE)."""
    inp = rt.prepare(rec)
    est = IntentEstimator(rt.config.intent)
    th = np.array(
        [
            est.update(
                inp.tips_in_palm[k] if inp.usable[k] else None, t, float(inp.palm_length[k])
            ).theta_task
            for k, t in enumerate(rec.timestamps)
        ]
    )
    gid, tr = rec.truth["truth_grip"], rec.truth["truth_theta"]
    err = [
        (th[s] - th[s[0]]) - (tr[s] - tr[s[0]])
        for s in (np.flatnonzero(gid == g) for g in range(gid.max() + 1))
    ]
    return float(np.degrees(np.sqrt(np.mean(np.concatenate(err) ** 2))))


def test_tracking_noise_of_3_5_mm_keeps_the_intent_near_the_true_twist(rt):
    """Issue 14 (the noise case of Table I): at 3-4 mm of noise the estimator re-anchored its key frame
    every 20 deg (a random walk of one frame's angle noise each time) and held activation back: RMSE
    7.3 deg on these recordings (90 Hz, tuning seeds 100-103). Now one reference per grip, a Kalman
    filter of the angle and a noise-aware settling test: 4.7 deg."""
    errs = [
        _intent_truth_rmse_deg(rt, make_world_twist_recording(s, rate=90.0, n_grips=3, noise=NoiseModel(3.5)))
        for s in tuning_seeds(4, start=100)
    ]
    assert np.sqrt(np.mean(np.square(errs))) < 5.5
    assert max(errs) < 8.0


def test_a_finger_moving_fast_is_not_a_glitch_but_a_tip_jumping_alone_is(rt):
    """Issue 14, 2-3 on real recordings: in the EgoDex samples, 25 of the 26 frames the glitch guard held
    were a whole finger moving 20-65 mm in one frame (its tip and last joint alike, and it stayed
    there). The guard watches the distal bones: a finger that jumps whole is followed, a tip that jumps
    alone is held; another finger's tip that is not seen (confidence 0) holds nothing."""
    rec = make_world_twist_recording(7, n_grips=2, noise=NoiseModel(1.0))
    L = rec.layout
    k = len(rec) // 2
    finger = list(L.chains["middle"][-3:])  # the middle finger's last joints and tip
    moved = rec.keypoints.copy()
    moved[k:, finger] += np.array([0.0, 0.04, 0.0])  # the whole finger, from frame k on
    assert not run_recording(rt, replace(rec, keypoints=moved))["held"][k - 2 : k + 3].any()
    tip_only = rec.keypoints.copy()
    tip_only[k, L.tips["middle"]] += np.array([0.0, 0.04, 0.0])  # the tip alone, one frame
    assert run_recording(rt, replace(rec, keypoints=tip_only))["held"][k]
    conf = rec.confidence.copy()
    conf[k : k + 5, L.tips["ring"]] = 0.0  # the ring tip (vector stage only) not seen
    assert not run_recording(rt, replace(rec, confidence=conf))["held"][k : k + 5].any()


def test_the_twist_carried_over_many_grips_is_not_lost_at_each_release():
    """Issue 14 (bolt_drive): the first frames of each release were integrated as twist before the
    gate ended the episode, so θ_task fell 2-7 % short of the true twist over 13 grips. Over 9-grip
    bolt sessions (8 seeds) θ_task's carried error was −11.6° on average; the release freeze (default)
    halves it, and with the roll-back on (``rollback_window``) it is within a few degrees."""
    from dextwist.evaluation.metrics import carried_error
    from dextwist.synth.bolt import make_bolt_recording

    cfg = load_config("default")
    recs = [
        make_bolt_recording(seed, total_deg=(560.0, 600.0), min_grips=9) for seed in tuning_seeds(8, start=60)
    ]
    for rollback, bound in ((cfg.intent.rollback_window, 8.5), (0.3, 4.5)):
        rt = Retargeter(cfg.replace(intent=replace(cfg.intent, rollback_window=rollback)))
        errs = np.array([carried_error(run_recording(rt, rec)) / DEG for rec in recs])
        assert abs(errs.mean()) < bound, (rollback, errs)
        assert np.sqrt(np.mean(errs**2)) < bound + 4.0, (rollback, errs)
