"""The ``bolt`` grip strategy (dextwist.pipeline.strategies.bolt_grip): the ratchet's grip as a screw
motion that follows a bolt's head along its axis, kinematically (no physics)."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.errors import ConfigError
from dextwist.evaluation.runner import run_recording
from dextwist.geometry.se3 import T_rotation_about_line
from dextwist.pipeline.config import load_config
from dextwist.pipeline.grip_tasks import BoltConfig
from dextwist.pipeline.retargeter import Retargeter
from dextwist.pipeline.sections import replace
from dextwist.pipeline.strategies.bolt_grip import ScrewGrip
from dextwist.pipeline.strategies.ratchet_grip import RatchetGrip
from dextwist.synth.bolt import make_bolt_recording

LEAD = 0.00125 / (2 * np.pi)


def _grip() -> RatchetGrip:
    T = np.eye(4)
    T[:3, 3] = [0.3, 0.1, 0.2]
    axis = np.array([0.0, 0.6, 0.8])
    point = np.array([0.35, 0.1, 0.25])
    e = np.cross(axis, [1.0, 0.0, 0.0])
    e /= np.linalg.norm(e)
    tips = point + 0.02 * np.array([e, -e, np.cross(axis, e)])
    return RatchetGrip(T, axis, point, np.zeros(12), tips)


def test_a_screw_grip_turns_and_advances_along_its_axis():
    g = ScrewGrip.of(_grip(), LEAD)
    theta = 1.3
    T = g.arm_turned(theta)
    T_rot = T_rotation_about_line(g.axis, g.point, theta) @ g.T_arm
    np.testing.assert_allclose(T[:3, :3], T_rot[:3, :3], atol=1e-12)
    np.testing.assert_allclose(T[:3, 3] - T_rot[:3, 3], LEAD * theta * g.axis, atol=1e-12)
    # the grip ends: its dock, contact points and centre move along the axis by its advance
    T_arm0, tips0, point0 = g.T_arm.copy(), g.tips.copy(), g.point.copy()
    g.end(theta, docked=True)
    d = LEAD * theta * g.axis
    np.testing.assert_allclose(g.T_arm[:3, 3] - T_arm0[:3, 3], d, atol=1e-12)
    np.testing.assert_allclose(g.T_arm[:3, :3], T_arm0[:3, :3])
    np.testing.assert_allclose(g.tips - tips0, np.tile(d, (3, 1)), atol=1e-12)
    np.testing.assert_allclose(g.point - point0, d, atol=1e-12)
    np.testing.assert_allclose(g.T_end, T, atol=1e-12)  # the release starts where the grip left
    assert g.advance == pytest.approx(LEAD * theta)
    # a left-hand thread advances the other way
    assert ScrewGrip.of(_grip(), -LEAD).arm_turned(theta)[:3, 3] @ g.axis < T_rot[:3, 3] @ g.axis


def test_bolt_settings_are_checked():
    assert BoltConfig().lead == pytest.approx(LEAD)
    assert BoltConfig(thread="left").lead == pytest.approx(-LEAD)
    with pytest.raises(ConfigError, match="pitch"):
        BoltConfig(pitch=-1.0)
    with pytest.raises(ConfigError, match="thread"):
        BoltConfig(thread="up")
    with pytest.raises(ConfigError, match="arm_rate"):
        BoltConfig(arm_rate=-1.0)


@pytest.fixture(scope="module")
def runs():
    rec = make_bolt_recording(4, total_deg=(290.0, 310.0), min_grips=4, rate=30.0)
    out = {}
    for strategy in ("ratchet", "bolt"):
        cfg = replace(load_config("allegro_right"), {"mode": "dextwist", "twist.grip.strategy": strategy})
        out[strategy] = run_recording(Retargeter(cfg), rec)
    return out


def _grip_starts(res) -> np.ndarray:
    a = np.asarray(res["active"], bool)
    return np.flatnonzero(a & ~np.r_[False, a[:-1]])


def test_the_bolt_grip_follows_the_head_and_the_ratchet_does_not(runs):
    for strategy, res in runs.items():
        starts = _grip_starts(res)
        assert len(starts) >= 4
        # the dock: the arm on the frame before each start (on its first frame the arm has begun
        # to turn)
        p = res["arm_cmd"][starts - 1, :3, 3]
        d = p - p[0]
        if strategy == "ratchet":  # every grip latches at the first one's dock
            assert np.abs(d).max() < 1e-5  # (micrometres: the lift lowered by the closing)
            continue
        # the dock moves along the grip's axis by lead × the arm's turn of the grips before
        th = np.asarray(res["theta_robot"])
        turned = np.array([th[s - 1] for s in starts]) - th[starts[0] - 1]
        assert turned[-1] > np.radians(200)
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), LEAD * turned, atol=2e-5)
        u = d[-1] / np.linalg.norm(d[-1])
        assert np.linalg.norm(d - np.outer(d @ u, u), axis=1).max() < 1e-5  # along one line


def test_the_bolt_arm_turn_is_slew_limited(runs):
    res = runs["bolt"]
    a = np.asarray(res["active"], bool)
    th = np.asarray(res["theta_robot"])
    dt = np.diff(res["timestamps"])
    step = np.abs(np.diff(th))[a[1:] & a[:-1]]
    assert step.max() <= BoltConfig().arm_rate * dt.max() * 1.001
    # and it still turns what the operator meant by the grip's end
    for s in _grip_starts(res):
        e = s + np.argmin(a[s:]) - 1
        assert th[e] - th[s - 1] == pytest.approx(res["theta_task"][e] - res["theta_task"][s - 1], abs=0.05)
