"""The named scenario families of dextwist.synth (issue 14): world-fixed caps, re-grasps, noise."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dextwist.errors import InputError
from dextwist.human.palm import palm_frames
from dextwist.synth.families import (
    FAMILIES,
    REPORT_SEEDS,
    TUNING_SEEDS,
    family_suite,
    get_family,
    report_seeds,
    tuning_seeds,
)
from dextwist.synth.noise import NoiseModel
from dextwist.synth.scripts import PHASE_CLOSE, TRIPOD
from dextwist.synth.world import make_world_twist_recording

DEG = np.pi / 180.0


def _tips(rec) -> np.ndarray:
    return rec.keypoints[:, [rec.layout.tips[f] for f in TRIPOD]]


def _circumcentre(P: np.ndarray) -> np.ndarray:
    a, b, c = P
    u, v = b - a, c - a
    w = np.cross(u, v)
    return a + (np.dot(u, u) * np.cross(v, w) + np.dot(v, v) * np.cross(w, u)) / (2 * np.dot(w, w))


def test_tuning_and_report_seeds_never_overlap():
    assert set(TUNING_SEEDS).isdisjoint(range(REPORT_SEEDS.start, REPORT_SEEDS.start + 10_000))
    assert tuning_seeds(5) == [0, 1, 2, 3, 4] and report_seeds(2) == [1000, 1001]
    with pytest.raises(InputError):
        tuning_seeds(10, start=995)
    with pytest.raises(InputError, match="unknown scenario family"):
        get_family("nope")


def test_every_family_is_deterministic_and_varies_hand_rate_layout_size():
    for fam in FAMILIES.values():
        a, b = fam.make(3), fam.make(3)
        np.testing.assert_array_equal(a.keypoints, b.keypoints)
        assert fam.twist == bool(a.truth["truth_active"].any())
    recs = family_suite("world_cap", tuning_seeds(8))
    assert {r.hand for r in recs} == {"right", "left"}
    assert {round(1.0 / np.median(np.diff(r.timestamps))) for r in recs} == {30, 90}
    assert {r.layout.name for r in recs} == {"avp25", "mano21"}
    assert all(r.wrist is not None and r.frame == "world" for r in recs)


@pytest.mark.parametrize("hand", ["right", "left"])
def test_world_fixed_cap_stays_put_while_the_wrist_drifts(hand):
    rec = make_world_twist_recording(7, hand=hand, hand_scale=1.15, n_grips=3, noise=NoiseModel())
    tips, g = _tips(rec), rec.truth["truth_grip"]
    held = np.flatnonzero(g >= 0)
    centres = np.array([_circumcentre(tips[t]) for t in held])
    assert np.abs(centres - centres[0]).max() < 0.5e-3  # the cap's axis point does not move in the world
    wrist = rec.wrist[held, :3, 3]
    drift = np.linalg.norm(wrist - wrist.mean(0), axis=1).max()
    assert 2e-3 < drift < 8e-3
    R = rec.wrist[held, :3, :3]
    ang = np.linalg.norm(Rotation.from_matrix(R @ R[0].T).as_rotvec(), axis=1).max()
    assert 0.5 * DEG < ang < 4.0 * DEG
    # the wrist came from 10-15 cm away
    app = np.linalg.norm(rec.wrist[0, :3, 3] - rec.wrist[held[0], :3, 3])
    assert 0.09 < app < 0.16


@pytest.mark.parametrize("hand", ["right", "left"])
def test_world_truth_is_the_twist_of_the_tripod_in_the_palm(hand):
    """Design §3.5 done independently on the noise-free tips in {P}: the summed tool-frame increments
    of each grip give truth_theta (palm-relative), which differs from the cap's world angle by the
    wrist's own turn."""
    rec = make_world_twist_recording(2, hand=hand, n_grips=3, noise=NoiseModel(), drift_deg=2.5)
    T_P = palm_frames(rec.keypoints, rec.layout, hand)
    P = np.einsum("tji,tkj->tki", T_P[:, :3, :3], _tips(rec) - T_P[:, None, :3, 3])
    g, theta = rec.truth["truth_grip"], rec.truth["truth_theta"]
    for k in range(g.max() + 1):
        sel = np.flatnonzero(g == k)
        est = 0.0
        for t0, t1 in itertools.pairwise(sel):
            R0, R1 = _tool(P[t0]), _tool(P[t1])
            a = R1[:, 2]
            est += a @ Rotation.from_matrix(R1 @ R0.T).as_rotvec()
        assert abs(est - (theta[sel[-1]] - theta[sel[0]])) < 0.05 * DEG
    world = rec.truth["truth_theta_world"]
    assert 0.01 * DEG < np.abs(theta - world).max() < 4 * DEG


def _tool(P: np.ndarray) -> np.ndarray:
    c = P.mean(0)
    a = np.cross(P[1] - P[0], P[2] - P[0])
    a /= np.linalg.norm(a) * np.sign(a[2])
    x = P[0] - c - a * ((P[0] - c) @ a)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(a, x), a])


def test_regrasp_openings_and_quick_regrasps():
    for seed in tuning_seeds(4):
        rec = FAMILIES["regrasp_quick"].make(seed)
        d = _tips(rec)
        dmax = np.max(
            [np.linalg.norm(d[:, i] - d[:, j], axis=1) for i, j in ((0, 1), (0, 2), (1, 2))], axis=0
        )
        g, span = rec.truth["truth_grip"], rec.truth["truth_open_span"]
        rate = 1.0 / np.median(np.diff(rec.timestamps))
        close = rec.truth["truth_phase"] == PHASE_CLOSE
        for k in range(g.max()):
            end, nxt = np.flatnonzero(g == k)[-1], np.flatnonzero(g == k + 1)[0]
            between = slice(end + 1, nxt)
            assert 0.060 - 0.002 < np.nanmax(dmax[between]) < 0.100 + 0.003
            assert abs(np.nanmax(dmax[between]) - span[end + 1]) < 0.004  # the 1 mm noise
            t_open = (np.flatnonzero(close[end:nxt])[0]) / rate  # leaving the rim → closing again
            assert 0.2 - 1.5 / rate <= t_open <= 0.6 + 1.5 / rate


def test_tracking_noise_family_has_bursts_single_tips_and_glitches():
    recs = family_suite("tracking_noise", tuning_seeds(6))
    for rec in recs:
        kp = rec.keypoints
        frames_nan = np.isnan(kp).any(axis=(1, 2)).mean()
        assert 0.003 < frames_nan < 0.12
        # glitch frames: a tripod tip (or the whole hand) jumps 3-8 cm for one frame
        P = _tips(rec)
        step = np.linalg.norm(np.diff(P, axis=0), axis=2).max(axis=1)
        back = np.linalg.norm(P[2:] - P[:-2], axis=2).max(axis=1)
        spikes = np.flatnonzero((step[:-1] > 0.025) & (back < 0.015))
        assert 1 <= len(spikes) <= 2
    single = [np.isnan(_tips(r)).any(axis=2).sum(axis=1) == 1 for r in recs]
    assert any(s.any() for s in single)  # bursts of a single tip
    tips = [recs[0].layout.tips[f] for f in TRIPOD]
    conf = np.concatenate([r.confidence[:, tips][np.isfinite(_tips(r)).all(axis=2)] for r in recs])
    assert 0.3 < np.median(conf) < 0.8  # EgoDex-like tip confidences


def test_gestures_family_has_no_grip():
    rec = FAMILIES["gestures"].make(1000)
    assert not rec.truth["truth_active"].any() and np.all(rec.truth["truth_theta"] == 0)
