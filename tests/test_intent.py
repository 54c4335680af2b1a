"""The intent estimator against generated tripod motions with known truth."""

import numpy as np
import pytest

from dextwist.arm_math import rotation_about
from dextwist.intent import IntentConfig, IntentEstimator

RATE = 30.0


def _tripod(radius=0.02):
    ang = np.radians([180.0, 35.0, -35.0])
    return np.stack([radius * np.cos(ang), radius * np.sin(ang), np.zeros(3)], axis=1)


def _session(grips_deg, axis=(0.0, 0.2, 1.0), noise_mm=0.0, seed=0, rate=RATE):
    """Tips (T, 3, 3) in the palm frame: closes, twists, opens, returns, per grip; truth angle."""
    rng = np.random.default_rng(seed)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    R_axis = rotation_about(np.cross([0, 0, 1.0], a), np.arccos(a[2])) if abs(a[2]) < 1 else np.eye(3)
    center = np.array([0.08, 0.0, 0.05])
    base = _tripod() @ R_axis.T
    tips, truth, active = [], [], []
    theta = 0.0
    n_tw = int(1.0 * rate)
    for g in grips_deg:
        for s in np.linspace(0, 1, int(0.3 * rate)):  # close from 3x open
            tips.append(center + base * (3 - 2 * s))
            truth.append(theta)
            active.append(False)
        for _ in range(int(0.3 * rate)):  # hold still
            tips.append(center + base)
            truth.append(theta)
            active.append(True)
        for s in np.linspace(0, 1, n_tw):
            ph = np.radians(g) * (10 * s**3 - 15 * s**4 + 6 * s**5)
            tips.append(center + base @ rotation_about(a, ph).T)
            truth.append(theta + ph)
            active.append(True)
        theta += np.radians(g)
        R_end = rotation_about(a, np.radians(g))
        for s in np.linspace(0, 1, int(0.3 * rate)):  # open
            tips.append(center + (base @ R_end.T) * (1 + 2 * s))
            truth.append(theta)
            active.append(False)
        for s in np.linspace(0, 1, int(0.3 * rate)):  # come back while open
            tips.append(center + 3 * base @ rotation_about(a, np.radians(g) * (1 - s)).T)
            truth.append(theta)
            active.append(False)
    tips = np.array(tips) + rng.normal(scale=noise_mm * 1e-3, size=(len(tips), 3, 3))
    return tips, np.array(truth), np.array(active)


def _run(est, tips, rate=RATE):
    return [est.update(P, k / rate) for k, P in enumerate(tips)]


def test_recovers_the_true_twist_and_ratchets():
    tips, truth, _ = _session([40, 35, -50, 60])
    out = _run(IntentEstimator(), tips)
    assert out[-1].episode == 4
    assert np.degrees(out[-1].theta_task) == pytest.approx(np.degrees(truth[-1]), abs=1.5)
    act = np.array([s.active for s in out])
    err = np.degrees(np.array([s.theta_task for s in out]) - truth)[act]
    err -= err[0]
    assert np.sqrt(np.mean(err**2)) < 2.0


def test_theta_target_restarts_at_each_grip():
    tips, _, _ = _session([40, 40])
    out = _run(IntentEstimator(), tips)
    starts = [s for s in out if s.activated]
    assert len(starts) == 2
    assert all(s.theta_target == 0.0 for s in starts)
    assert out[-1].theta_task > np.radians(70)


def test_axis_is_the_screw_axis_with_palm_normal_sign():
    axis = np.array([0.0, 0.3, 1.0])
    tips, _, _ = _session([40], axis=axis)
    out = _run(IntentEstimator(), tips)
    axes = [s.axis for s in out if s.active]
    a = axis / np.linalg.norm(axis)
    assert all(ax @ a > np.cos(np.radians(2)) for ax in axes)
    tips_flip, _, _ = _session([40], axis=-axis)  # tripod normal points into the palm
    out2 = _run(IntentEstimator(), tips_flip)
    assert all(s.axis[2] > 0 for s in out2 if s.active)  # sign chosen by the palm normal
    assert out2[-1].theta_task == pytest.approx(-out[-1].theta_task, abs=np.radians(1))


def test_noise_is_filtered():
    tips, truth, _ = _session([50, 50, 50], noise_mm=2.0, seed=3)

    def frame_error(out):
        act = np.array([o.active for o in out])
        th = np.array([o.theta_task for o in out])
        ep = np.array([o.episode for o in out])
        e = []
        for k in np.unique(ep[act]):
            sel = act & (ep == k)
            i0 = np.argmax(sel)
            e.append((th[sel] - th[i0]) - (truth[sel] - truth[i0]))
        return np.sqrt(np.mean(np.concatenate(e) ** 2)), abs(th[-1] - truth[-1])

    raw_rms, raw_end = frame_error(_run(IntentEstimator(IntentConfig(filter=False)), tips))
    f_rms, f_end = frame_error(_run(IntentEstimator(), tips))
    assert f_rms < raw_rms  # the One-Euro filter removes per-frame jitter
    assert np.degrees(f_end) < 5.0 and np.degrees(raw_end) < 5.0  # no drift with or without it


def test_glitches_and_missing_frames_add_no_twist():
    tips, truth, _ = _session([45])
    tips = tips.copy()
    tips[40, 0] += [0.06, 0.0, 0.0]  # a thumb glitch mid-grip
    out = []
    est = IntentEstimator()
    for k, P in enumerate(tips):
        out.append(est.update(None if k in (30, 31, 45) else P, k / RATE))
    assert np.degrees(abs(out[-1].theta_task - truth[-1])) < 2.0


def test_rate_clip_is_in_radians_per_second():
    for rate in (30.0, 90.0):
        t2, _, _ = _session([60], rate=rate)
        est = IntentEstimator(IntentConfig(dtheta_max=0.5))  # 0.5 rad/s
        out = _run(est, t2, rate)
        dmax = max(abs(s.dtheta) for s in out)
        assert dmax <= 0.5 / rate + 1e-12


def test_free_motion_never_activates():
    rng = np.random.default_rng(0)
    est = IntentEstimator()
    for k in range(300):  # open tripod wandering around
        P = _tripod(0.05 + 0.01 * np.sin(k / 10)) + rng.normal(scale=0.002, size=(3, 3))
        assert not est.update(P + np.array([0.08, 0, 0.05]), k / RATE).active


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_a_hover_closing_with_a_turn_is_restarted_and_its_turn_undone(rate):
    """A pre-grasp pause (the tripod settled 1.5x wider than the grip: 57 mm) opens the gate; the
    fingers then close onto the rim while turning 20° (not twist: they were not on the object), hold,
    and twist 30°. The hover's episode ends as restarted, θ_task is back where it was, and the grip's
    own episode measures the 30°; without ``restart_on_close`` the closing's 20° is taken for twist."""
    from dataclasses import replace

    center, base = np.array([0.08, 0.0, 0.05]), _tripod()
    a = np.array([0.0, 0.0, 1.0])
    n = int(0.4 * rate)
    tips = [center + 1.5 * base] * n
    for s in np.linspace(0, 1, n)[1:]:
        tips.append(center + (1.5 - 0.5 * s) * base @ rotation_about(a, np.radians(20.0) * s).T)
    R20 = rotation_about(a, np.radians(20.0))
    tips += [center + base @ R20.T] * n
    for s in np.linspace(0, 1, int(rate))[1:]:
        ph = np.radians(30.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        tips.append(center + base @ rotation_about(a, np.radians(20.0) + ph).T)
    tips += [center + base @ rotation_about(a, np.radians(50.0)).T] * n
    for restart, expect in ((True, 30.0), (False, 50.0)):
        cfg = IntentConfig()
        cfg = replace(cfg, gate=replace(cfg.gate, restart_on_close=restart))
        out = _run(IntentEstimator(cfg), tips, rate)
        assert out[n - 1].active  # the hover opened the gate
        restarts = [s for s in out if s.restarted]
        assert len(restarts) == (1 if restart else 0)
        assert out[-1].active and out[-1].episode == (2 if restart else 1)
        assert np.degrees(out[-1].theta_task) == pytest.approx(expect, abs=3.0)
        if restart:
            assert restarts[0].theta_task == 0.0 and restarts[0].deactivated


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_a_release_crossing_the_freeze_threshold_back_and_forth_is_not_twist(rate):
    """A held grip starts to open while turning back 2° per frame, its mean tip distance alternating
    3.0 and 2.0 mm above the grip (the freeze threshold is 2.5 mm: noise makes a release cross it back
    and forth). With the hysteresis (``freeze_resume`` 0.5) θ stays held through the release; letting
    the frames below the threshold through (``freeze_resume`` 1) measures the back-turn, and each such
    frame would catch up all of the turn since the last measured one."""
    from dextwist.geometry.elementwise import pair_distances

    center, base = np.array([0.08, 0.0, 0.05]), _tripod()
    a = np.array([0.0, 0.0, 1.0])
    e0 = float(np.mean(pair_distances(base)))
    n = int(0.6 * rate)
    tips = [center + base] * n
    for k in range(1, 7):
        grow = 1.0 + (0.0030 if k % 2 else 0.0020) / e0
        tips.append(center + grow * base @ rotation_about(a, np.radians(-2.0 * k)).T)
    held = {}
    for resume in (0.5, 1.0):
        out = _run(IntentEstimator(IntentConfig(freeze_resume=resume)), tips, rate)
        assert all(s.active for s in out[n - 1 :])
        held[resume] = np.degrees(out[-1].theta_task - out[n - 1].theta_task)
    assert abs(held[0.5]) < 0.5, held
    assert held[1.0] < -5.0, held
