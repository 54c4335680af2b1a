"""The twist's Kalman filter and the online noise level (dextwist.intent.twist_filter)."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.intent.twist_filter import NoiseLevel, TwistKalman


@pytest.mark.parametrize("sigma", [0.02, 0.1])
def test_noise_level_finds_the_noise_of_a_smooth_twist(sigma):
    rng = np.random.default_rng(0)
    t = np.arange(600) / 30.0
    z = 1.2 * np.sin(0.5 * t) + rng.normal(0.0, sigma, len(t))
    lvl = NoiseLevel(sigma0=0.05)
    for v in z:
        lvl.add(float(v))
    assert lvl.sigma == pytest.approx(sigma, rel=0.2)


def _run(kf: TwistKalman, z: np.ndarray, dt: float, R: float) -> np.ndarray:
    out = []
    for v in z:
        kf.predict(dt)
        kf.update(float(v), R)
        out.append(kf.twist)
    return np.array(out)


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_a_steady_twist_after_a_rest_is_followed_without_lag_and_with_less_noise(rate):
    """The grip rests 0.3 s, then turns at 86 deg/s; the anchor is frozen after 0.2 s (as the estimator
    does): after the start, no lag or bias (the rate is a state), and less noise than one frame."""
    rng = np.random.default_rng(1)
    dt, sigma = 1.0 / rate, 0.1
    t = np.arange(1, int(3 * rate)) * dt
    truth = 1.5 * np.maximum(t - 0.3, 0.0)
    errs = []
    for _ in range(40):
        z = truth + rng.normal(0.0, sigma, len(t)) - rng.normal(0.0, sigma)  # minus the reference's noise
        kf = TwistKalman(q=30.0, rate_sigma0=0.3)
        kf.start(sigma**2)
        kf.anchor()
        est = []
        for tk, v in zip(t, z, strict=True):
            kf.predict(dt)
            kf.update(float(v), sigma**2)
            if tk > 0.2:
                kf.freeze_anchor()
            est.append(kf.twist)
        errs.append((np.array(est) - truth)[t > 1.0])
    err = np.array(errs)
    assert abs(err.mean()) < 0.1 * sigma  # no lag, no bias
    assert np.sqrt(np.mean(err**2)) < 0.9 * np.sqrt(2.0) * sigma  # a one-frame estimate: √2 σ
    assert err.std(axis=1).mean() < 0.75 * sigma  # within a grip, less jitter than one frame


@pytest.mark.parametrize(("q", "bound"), [(1.0, 0.6), (30.0, 1.0)])
def test_the_anchor_is_refined_by_the_frames_after_it(q, bound):
    """A grip at rest: with a one-frame anchor the twist would be off by both frames' noise (√2 σ); the
    anchor is a state that the next frames refine, the more the slower the model lets the rate change."""
    rng = np.random.default_rng(2)
    dt, sigma = 1.0 / 30.0, 0.1
    errs = []
    for _ in range(200):
        kf = TwistKalman(q=q, rate_sigma0=0.3)
        kf.start(sigma**2)
        kf.anchor()
        z = rng.normal(0.0, sigma, 9) - rng.normal(0.0, sigma)  # resting: the twist is 0
        errs.append(_run(kf, z, dt, sigma**2)[-1])
    assert np.sqrt(np.mean(np.square(errs))) < bound * np.sqrt(2.0) * sigma


def test_a_single_outlier_is_rejected_but_a_jump_that_stays_is_taken():
    kf = TwistKalman(q=30.0, gate_sigma=5.0, max_rejects=2)
    kf.start(1e-4)
    dt, R = 1.0 / 30.0, 1e-4
    for _ in range(20):
        kf.predict(dt)
        kf.update(0.0, R)
    kf.predict(dt)
    assert not kf.update(1.0, R)  # a glitch
    kf.predict(dt)
    assert kf.update(0.0, R)
    for _ in range(3):
        kf.predict(dt)
        kf.update(0.5, R)
    assert kf.twist > 0.3  # after two rejections the jump is real
