"""The figures against the generator's truth: θ_robot vs the true twist, merged grips, velocity."""

from __future__ import annotations

import numpy as np

from dextwist.evaluation.metrics import grip_counts, truth_error, velocity_over


def _result(active, episode, theta_robot, truth_grip, truth_theta):
    return {
        "active": np.asarray(active, bool),
        "episode": np.asarray(episode, int),
        "theta_robot": np.asarray(theta_robot, float),
        "truth_grip": np.asarray(truth_grip, int),
        "truth_theta": np.asarray(truth_theta, float),
        "truth_active": np.asarray(truth_grip) >= 0,
    }


def test_merged_and_missed_grips():
    g = [-1, 0, 0, -1, 1, 1, -1, 2, 2, -1]
    # separate episodes for grips 0 and 1; grip 2 never seen by the gate
    r = _result([0, 1, 1, 0, 1, 1, 0, 0, 0, 0], [0, 1, 1, 1, 2, 2, 2, 2, 2, 2], np.zeros(10), g, np.zeros(10))
    assert grip_counts(r) == (3, 0, 1)
    # the gate stays on from grip 0 through grip 1: merged
    r = _result([0, 1, 1, 1, 1, 1, 0, 1, 1, 0], [0, 1, 1, 1, 1, 1, 1, 2, 2, 2], np.zeros(10), g, np.zeros(10))
    assert grip_counts(r) == (3, 1, 0)


def test_truth_error_is_per_grip_and_offset_free():
    g = [-1, 0, 0, 0, -1, 1, 1]
    truth = [0.0, 0.0, 0.1, 0.2, 0.2, 0.2, 0.1]
    robot = [5.0, 5.0, 5.1, 5.2, 9.0, 9.0, 8.85]  # offsets between grips do not count
    e = truth_error(_result(np.ones(7), np.ones(7), robot, g, truth))
    np.testing.assert_allclose(e, [0, 0, 0, 0, -0.05], atol=1e-12)


def test_velocity_over_uses_the_limits_and_the_frame_interval():
    t = np.arange(4) / 30.0
    q = np.zeros((4, 2))
    q[1, 0] = 0.2  # 6 rad/s: under 7
    q[2, 0] = 0.2 + 0.25  # 7.5 rad/s: over
    q[3, 1] = 0.1  # 3 rad/s on joint 1, whose limit is 2
    r = {"q": q, "timestamps": t, "v_limit": np.array([7.0, 2.0])}
    assert velocity_over(r).tolist() == [False, False, True, True]
