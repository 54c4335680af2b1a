"""The wrist ratchet (twist.grip.strategy = "ratchet"): its geometry, and the retargeter driving it."""

import numpy as np
import pytest

import dextwist
from dextwist import synth
from dextwist.errors import ConfigError
from dextwist.evaluation import apply_changes
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.pipeline.config import SolverConfig
from dextwist.pipeline.grip import GripConfig, T_rotation_about_line, circumcentre, radial_offsets
from dextwist.pipeline.ratchet import RatchetGrip, blend_about_point, solve_tips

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
    with pytest.raises(ConfigError, match="ratchet_dock"):
        GripConfig(ratchet_dock=-0.01)


@pytest.fixture(scope="module")
def ratchet_run():
    cfg = apply_changes(
        dextwist.load_config("default"),
        {"solver": SolverConfig("gn_qp"), "twist": {"grip": {"strategy": "ratchet"}}},
    )
    rt = dextwist.Retargeter(cfg)
    rec = synth.make_twist_recording(3, n_grips=3)
    rs = []
    grips = []
    for f in rec:
        r = rt.step(f)
        rs.append(r)
        if r.intent.activated and rt._ratchet is not None:
            grips.append(rt._ratchet)
    return rt, rs, grips


def test_ratchet_holds_the_tripod_and_turns_the_arm(ratchet_run):
    rt, rs, grips = ratchet_run
    active = np.array([r.intent.active for r in rs])
    assert len(grips) == 3
    theta_task = np.array([r.intent.theta_task for r in rs])
    theta_robot = np.array([r.theta_robot for r in rs])
    assert np.sqrt(np.mean((theta_task - theta_robot)[active] ** 2)) < 0.2 * DEG
    for r in rs:
        assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.arm_cmd))
        assert np.all(r.q >= rt.hand.q_lower) and np.all(r.q <= rt.hand.q_upper)
    # in every grip the tripod joints go from the latched pose to the relieved one (the tips eased out
    # radially by ratchet_relief) and then hold; the arm turns about the grip's axis by theta_arm
    relief = rt.config.twist.grip.ratchet_relief
    n_ease = round(rt.config.twist.grip.retreat_time * 30.0)
    starts = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    for s, g in zip(starts, grips, strict=True):
        d = g.q_relieved - g.q_tripod  # the first frame is a part of the way there
        f = float((rs[s].q[rt.tripod_idx] - g.q_tripod) @ d / (d @ d))
        assert 0.0 < f < 1.0
        np.testing.assert_allclose(rs[s].q[rt.tripod_idx], g.q_tripod + f * d, atol=1e-12)
        # the relieved tips lie ratchet_relief further out from the grip's axis (palm frame)
        q0, q1 = rs[s].q.copy(), rs[s].q.copy()
        q0[rt.tripod_idx], q1[rt.tripod_idx] = g.q_tripod, g.q_relieved
        P0, P1 = rt.hand.tips_in_palm(q0, TRIPOD_ROLES), rt.hand.tips_in_palm(q1, TRIPOD_ROLES)
        o = circumcentre(P0)
        a = np.cross(P0[1] - P0[0], P0[2] - P0[0])
        a /= np.linalg.norm(a)
        _, rho0 = radial_offsets(P0, a, o)
        _, rho1 = radial_offsets(P1, a, o)
        np.testing.assert_allclose(rho1 - rho0, relief, atol=5e-5)
        e = s
        while e < len(rs) and active[e]:
            if e >= s + n_ease:
                np.testing.assert_allclose(rs[e].q[rt.tripod_idx], g.q_relieved, atol=1e-12)
            ep = rs[e].theta_arm - rs[s - 1].theta_arm  # (the carried arm turn before the grip)
            np.testing.assert_allclose(rs[e].arm_cmd, g.arm_turned(ep), atol=1e-9)
            assert rs[e].closure_change < 2.0 * relief + 1e-4 and rs[e].centroid_drift < relief + 1e-4
            e += 1


def test_ratchet_regrasps_at_the_last_grips_contact_points(ratchet_run):
    """Each re-grasp closes the tips onto where the previous grip held (robot base frame), with the arm
    docked at that grip's pose (the operator's hand stays within ratchet_dock between grips)."""
    grips = ratchet_run[2]
    for prev, nxt in zip(grips[:-1], grips[1:], strict=True):
        assert np.abs(nxt.tips - prev.tips).max() < 1e-3
        np.testing.assert_allclose(nxt.T_arm, prev.T_arm, atol=1e-3)


def test_ratchet_survives_lost_and_wild_frames_mid_grip():
    """Tracking lost (NaN) or glitching during grips, releases and re-grasps: every command stays
    finite, within the joint limits, and the arm command a rigid transform; a lost frame holds."""
    cfg = apply_changes(dextwist.load_config("default"), {"twist": {"grip": {"strategy": "ratchet"}}})
    rt = dextwist.Retargeter(cfg)
    rec = synth.make_twist_recording(5, n_grips=3)
    rng = np.random.default_rng(1)
    n_active, engaged = 0, False
    for k, f in enumerate(rec):
        kp = f.keypoints.copy()
        if k % 9 == 4:
            kp[:] = np.nan
        elif k % 9 == 7:
            kp += rng.normal(scale=0.05, size=kp.shape)
        out = rt.step(dextwist.HandFrame(kp, f.layout, f.timestamp, hand=f.hand, frame=f.frame))
        n_active += bool(out.intent.active)
        engaged = engaged or rt._ratchet is not None
        assert np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.arm_cmd))
        assert np.all(out.q >= rt.hand.q_lower) and np.all(out.q <= rt.hand.q_upper)
        R = out.arm_cmd[:3, :3]
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
        if k % 9 == 4:
            assert out.held
    assert n_active > 30 and engaged  # the ratchet's grips still happen between the bad frames
