"""The arm turn's follower (:class:`dextwist.pipeline.strategies.base.TurnFollower`): rate and
acceleration limits, no overshoot on a goal that stands still, a pass-through when off."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.pipeline.strategies.base import TurnFollower

DT = 1.0 / 30.0


def run(f: TurnFollower, goals) -> np.ndarray:
    return np.array([f(g, DT) for g in goals])


def test_a_step_is_followed_within_the_rate_and_acceleration_without_overshoot() -> None:
    f = TurnFollower(rate=6.0, accel=80.0)
    theta = run(f, [1.0] * 60)
    v = np.diff(np.r_[0.0, theta]) / DT
    assert np.all(np.abs(v) <= 6.0 + 1e-9)
    assert np.all(np.diff(np.r_[0.0, v])[:-8] <= 80.0 * DT + 1e-9)  # speeding up within the limit
    assert theta.max() <= 1.0 + 1e-9  # it slows in time and stops on the goal
    assert theta[-1] == pytest.approx(1.0, abs=1e-9)


def test_a_slow_ramp_is_followed_with_a_bounded_lag() -> None:
    f = TurnFollower(rate=6.0, accel=80.0)
    goals = 2.0 * DT * np.arange(1, 91)  # an operator turning at 2 rad/s (115°/s)
    theta = run(f, goals)
    assert np.abs(theta[30:] - goals[30:]).max() < 0.01


def test_a_repeated_frame_then_a_jump_is_spread_over_frames() -> None:
    f = TurnFollower(rate=6.0, accel=80.0)
    goals = [0.1, 0.2, 0.2, 0.48, 0.58]  # a repeated tracking frame, then 16° in one frame
    theta = run(f, goals + [0.58] * 10)
    assert np.max(np.diff(np.r_[0.0, theta])) <= 6.0 * DT + 1e-9  # not 16° at once
    assert theta[-1] == pytest.approx(0.58, abs=1e-9)


def test_off_is_a_pass_through_and_reset_starts_again() -> None:
    f = TurnFollower(rate=0.0, accel=0.0)
    assert run(f, [0.3, -2.0]).tolist() == [0.3, -2.0]
    g = TurnFollower(rate=3.0, accel=0.0)
    g(1.0, DT)
    g.reset(0.5)
    assert g(0.5, DT) == 0.5 and g.speed == 0.0
