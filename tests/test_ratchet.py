"""The wrist ratchet's geometry (dextwist.pipeline.strategies.ratchet_grip): grip, phases; the tip IK
(dextwist.robot.tip_ik)."""

import numpy as np
import pytest

from dextwist.errors import ConfigError
from dextwist.geometry.se3 import T_rotation_about_line
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.pipeline.grip import GripConfig, RatchetConfig
from dextwist.pipeline.grip_tasks import BoltConfig
from dextwist.pipeline.strategies.ratchet_grip import RatchetGrip, blend_about_point
from dextwist.robot.tip_ik import solve_tips

DEG = np.pi / 180.0


def _pose(rng: np.random.Generator) -> np.ndarray:
    w = rng.normal(size=3)
    T = np.eye(4)
    T[:3, :3] = T_rotation_about_line(w / np.linalg.norm(w), np.zeros(3), float(rng.uniform(0.2, 2.0)))[
        :3, :3
    ]
    T[:3, 3] = rng.normal(scale=0.2, size=3)
    return T


def _grip(rng: np.random.Generator) -> RatchetGrip:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    point = rng.normal(scale=0.1, size=3)
    u = np.cross(axis, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    tips = np.array(
        [point + T_rotation_about_line(axis, np.zeros(3), a)[:3, :3] @ (0.03 * u) for a in (0, 2.2, 4.1)]
    )
    return RatchetGrip(_pose(rng), axis, point, np.zeros(12), tips)


def test_blend_about_point_ends_and_keeps_a_rotation_about_the_point(rng):
    T0 = _pose(rng)
    T1 = _pose(rng)
    o = rng.normal(scale=0.1, size=3)
    np.testing.assert_allclose(blend_about_point(T0, T1, o, 0.0), T0, atol=1e-12)
    np.testing.assert_allclose(blend_about_point(T0, T1, o, 1.0), T1, atol=1e-12)
    # T1 = a rotation of T0 about a line through o: every blend is the rotation by a fraction of the angle
    a = rng.normal(size=3)
    a /= np.linalg.norm(a)
    T1 = T_rotation_about_line(a, o, 1.2) @ T0
    for s in (0.25, 0.5, 0.8):
        np.testing.assert_allclose(
            blend_about_point(T0, T1, o, s), T_rotation_about_line(a, o, 1.2 * s) @ T0, atol=1e-9
        )


def test_arm_turned_rotates_about_the_grip_axis(rng):
    g = _grip(rng)
    theta = 0.7
    T = g.arm_turned(theta)
    # the grip's centre is fixed; a hand point at a tip goes round the axis by theta
    x = np.linalg.inv(g.T_arm) @ np.r_[g.tips[0], 1.0]
    p = (T @ x)[:3]
    r0, r1 = g.tips[0] - g.point, p - g.point
    assert abs(np.linalg.norm(r1) - np.linalg.norm(r0)) < 1e-12
    assert abs(float(g.axis @ np.cross(r0, r1)) / np.linalg.norm(r0) ** 2 - np.sin(theta)) < 1e-9
    assert g.offset_from_dock(g.T_arm) < 1e-12
    assert abs(g.offset_from_dock(g.lifted(g.T_arm, 0.01)) - 0.01) < 1e-12


def test_release_phases_retreat_lift_return_regrasp(rng):
    g = _grip(rng)
    g.end(0.9, docked=True)
    T_live = _pose(rng)
    hold, ret, lift = 0.15, 0.4, 0.01
    seen = []
    for t in np.arange(0.0, 1.0, 0.01):
        g.t_since_end = float(t)
        T, phase = g.arm_after(T_live, hold, ret, lift, closing=0.0)
        seen.append(phase)
        if t < hold:
            np.testing.assert_allclose(T, g.T_end)
        if phase == "regrasp":  # docked: back at the grip's own pose, lifted along −axis
            np.testing.assert_allclose(T, g.lifted(g.T_arm, lift), atol=1e-12)
    assert seen[0] == "retreat" and "return" in seen and seen[-1] == "regrasp"
    T, _ = g.arm_after(T_live, hold, ret, lift, closing=1.0)
    np.testing.assert_allclose(T, g.T_arm, atol=1e-12)
    g.undock(T, hold)  # let go: it blends into the operator's command
    g.t_since_end += 1.01 * ret
    T, phase = g.arm_after(T_live, hold, ret, lift, closing=1.0)
    assert phase == "undocked"
    np.testing.assert_allclose(T, T_live)


def test_regrasp_tips_open_radially(rng):
    g = _grip(rng)
    T = np.eye(4)
    closed = g.regrasp_tips(T, 1.0, 0.02)
    opened = g.regrasp_tips(T, 0.0, 0.02)
    np.testing.assert_allclose(closed, g.tips, atol=1e-12)
    d = opened - closed
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 0.02, atol=1e-12)
    np.testing.assert_allclose(d @ g.axis, 0.0, atol=1e-12)


def test_solve_tips_reaches_reachable_tips(allegro):
    q_goal = allegro.neutral()
    idx = allegro.finger_joints(TRIPOD_ROLES)
    q_goal[idx] += 0.15
    goal = allegro.tips_in_palm(q_goal, TRIPOD_ROLES)
    for adaptive in (False, True):
        q = solve_tips(allegro, allegro.neutral(), goal, TRIPOD_ROLES, idx, 20, adaptive=adaptive)
        err = np.abs(allegro.tips_in_palm(q, TRIPOD_ROLES) - goal).max()
        assert err < 5e-4, (adaptive, err)
        assert np.all(q >= allegro.q_lower - 1e-12) and np.all(q <= allegro.q_upper + 1e-12)


def test_bad_strategy_and_dock_are_config_errors():
    with pytest.raises(ConfigError, match="strategy"):
        GripConfig(strategy="wrist")
    with pytest.raises(ConfigError, match=r"ratchet\.dock"):
        RatchetConfig(dock=-0.01)
    with pytest.raises(ConfigError, match=r"ratchet\.standoff"):
        RatchetConfig(standoff=-0.0005)
    with pytest.raises(ConfigError, match=r"bolt\.standoff"):
        BoltConfig(standoff=0.01)


def test_an_undock_during_the_release_lets_it_finish(rng):
    """The operator leaving while the tips still open: the arm stays where the grip ended until they
    are open, lifts, and only then blends into the operator's command (an undock used to cut the
    release short and sweep the half-open tips over the object)."""
    g = _grip(rng)
    g.end(0.4, docked=True)
    T_end, T_live = g.T_end.copy(), _pose(rng)
    hold, ret, lift = 0.15, 0.4, 0.01
    g.t_since_end = 0.05
    g.undock(_pose(rng), hold)
    assert not g.docked
    T, phase = g.arm_after(T_live, hold, ret, lift, closing=0.0)
    assert phase == "retreat"
    np.testing.assert_allclose(T, T_end)
    g.t_since_end = 2.0 * hold - 1e-9  # lifted off the object along −axis, still above it
    T, phase = g.arm_after(T_live, hold, ret, lift, closing=0.0)
    np.testing.assert_allclose(T, g.lifted(T_end, lift), atol=1e-9)
    g.t_since_end = 2.0 * hold + 1.01 * ret
    T, phase = g.arm_after(T_live, hold, ret, lift, closing=0.0)
    assert phase == "undocked"
    np.testing.assert_allclose(T, T_live)
