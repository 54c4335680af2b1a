"""The ratchet strategy (dextwist.pipeline.strategies.ratchet) over a stream and alone."""

import itertools

import numpy as np
import pytest

import dextwist
from dextwist import synth
from dextwist.evaluation import apply_changes
from dextwist.geometry.se3 import T_rotation_about_line, radial_offsets
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.pipeline.config import SolverConfig
from dextwist.pipeline.grip import circumcentre

DEG = np.pi / 180.0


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
        if r.intent.activated and rt.strategy.engaged:
            grips.append(rt.strategy.grip)
    return rt, rs, grips


def test_ratchet_holds_the_tripod_and_turns_the_arm(ratchet_run):
    rt, rs, grips = ratchet_run
    active = np.array([r.intent.active for r in rs])
    assert len(grips) == 3
    theta_task = np.array([r.intent.theta_task for r in rs])
    theta_robot = np.array([r.theta_robot for r in rs])
    # within the arm follower's lag (twist.ratchet.arm_rate, arm_accel)
    assert np.sqrt(np.mean((theta_task - theta_robot)[active] ** 2)) < 0.5 * DEG
    for r in rs:
        assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.arm_cmd))
        assert np.all(r.q >= rt.hand.q_lower) and np.all(r.q <= rt.hand.q_upper)
    # in every grip the tripod joints go from the latched pose to the relieved one and then hold: the
    # first grip's tips eased out radially by ratchet.relief, a docked re-grasp's (latched at the
    # standoff) closed in by standoff - relief; the arm turns about the grip's axis by theta_arm
    relief, standoff = rt.config.twist.ratchet.relief, rt.config.twist.ratchet.standoff
    n_ease = round(rt.config.twist.grip.retreat_time * 30.0)
    starts = np.flatnonzero(active[1:] & ~active[:-1]) + 1
    for k, (s, g) in enumerate(zip(starts, grips, strict=True)):
        eased = relief if k == 0 else relief - standoff
        d = g.q_relieved - g.q_tripod  # the first frame is a part of the way there
        f = float((rs[s].q[rt.tripod_idx] - g.q_tripod) @ d / (d @ d))
        assert 0.0 < f < 1.0
        np.testing.assert_allclose(rs[s].q[rt.tripod_idx], g.q_tripod + f * d, atol=1e-12)
        # the relieved tips lie ratchet.relief further out from the grip's axis (palm frame)
        q0, q1 = rs[s].q.copy(), rs[s].q.copy()
        q0[rt.tripod_idx], q1[rt.tripod_idx] = g.q_tripod, g.q_relieved
        P0, P1 = rt.hand.tips_in_palm(q0, TRIPOD_ROLES), rt.hand.tips_in_palm(q1, TRIPOD_ROLES)
        o = circumcentre(P0)
        a = np.cross(P0[1] - P0[0], P0[2] - P0[0])
        a /= np.linalg.norm(a)
        _, rho0 = radial_offsets(P0, a, o)
        _, rho1 = radial_offsets(P1, a, o)
        np.testing.assert_allclose(rho1 - rho0, eased, atol=5e-5)
        e = s
        while e < len(rs) and active[e]:
            if e >= s + n_ease:
                np.testing.assert_allclose(rs[e].q[rt.tripod_idx], g.q_relieved, atol=1e-12)
            ep = rs[e].theta_arm - rs[s - 1].theta_arm  # (the carried arm turn before the grip)
            np.testing.assert_allclose(rs[e].arm_cmd, g.arm_turned(ep), atol=1e-9)
            assert rs[e].closure_change < 2.0 * abs(eased) + 1e-4
            assert rs[e].centroid_drift < abs(eased) + 1e-4
            e += 1


def test_ratchet_regrasps_at_the_last_grips_contact_points(ratchet_run):
    """Each re-grasp closes the tips onto where the previous grip held (robot base frame), with the arm
    docked at that grip's pose (the operator's hand stays within ratchet.dock between grips)."""
    grips = ratchet_run[2]
    for prev, nxt in zip(grips[:-1], grips[1:], strict=True):
        assert np.abs(nxt.tips - prev.tips).max() < 1e-3
        np.testing.assert_allclose(nxt.T_arm, prev.T_arm, atol=1e-3)


def test_every_docked_regrasp_holds_where_the_first_grip_held(ratchet_run):
    """The held (relieved) pose of each docked re-grasp puts the tips where the first grip held them
    (palm frame, the arm at the same dock): re-latched from each re-grasp's own tips, the hold walked
    out of the rim by the relief and the re-grasp IK's error at every re-grasp."""
    rt, rs, grips = ratchet_run

    def held(g):
        q = rs[0].q.copy()
        q[rt.tripod_idx] = g.q_relieved
        return rt.hand.tips_in_palm(q, TRIPOD_ROLES)

    for g in grips[1:]:
        np.testing.assert_allclose(g.T_arm, grips[0].T_arm, atol=1e-9)
        assert np.abs(held(g) - held(grips[0])).max() < 5e-5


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
        engaged = engaged or rt.strategy.engaged
        assert np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.arm_cmd))
        assert np.all(out.q >= rt.hand.q_lower) and np.all(out.q <= rt.hand.q_upper)
        R = out.arm_cmd[:3, :3]
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
        if k % 9 == 4:
            assert out.held
    assert n_active > 30 and engaged  # the ratchet's grips still happen between the bad frames


def test_control_relieves_the_held_grip_then_retreats_regrasps_and_lets_go(allegro):
    """RatchetStrategy alone, on the Allegro: the held pose eases into the relief (tips 0.6 mm out),
    the pause keeps the arm at the turned grip while the tips retreat, the re-grasp closes onto the
    latched contact points as the pinch holds, and past ``memory_time`` the ratchet lets go."""
    from dextwist.pipeline.grip import GripConfig, RatchetConfig
    from dextwist.pipeline.pinch import PinchConfig
    from dextwist.pipeline.regrasp import RegraspLevers
    from dextwist.pipeline.strategies import EpisodeEnd, LatchedGrip, StrategyFrame
    from dextwist.pipeline.strategies.ratchet import RatchetStrategy

    g, r = GripConfig(strategy="ratchet"), RatchetConfig()
    idx = allegro.finger_joints(TRIPOD_ROLES)
    levers = RegraspLevers(g, PinchConfig())
    ctl = RatchetStrategy(allegro, idx, g, r, t_ramp=0.2, T_mount_palm=np.eye(4), levers=levers)
    q = allegro.neutral()
    q[idx] += 0.3
    tips = allegro.tips_in_palm(q, TRIPOD_ROLES)
    point = circumcentre(tips)
    n = np.cross(tips[1] - tips[0], tips[2] - tips[0])
    axis = n / np.linalg.norm(n)
    T_arm = np.eye(4)

    def frame(q_vector, q_last, T_live=T_arm, T_sent=T_arm, theta=0.0):
        return StrategyFrame(q_vector, q_last, 1.0 / 30.0, theta, T_live, T_sent, np.eye(4), True)

    grip = LatchedGrip(axis, point, None, tips, q, np.eye(4))
    levers.remember(grip)
    ctl.begin(frame(q, q), grip)
    assert ctl.engaged
    q_latch = ctl.latch_pose(frame(allegro.neutral(), q))  # docked: the closed re-grasp pose
    assert np.abs(allegro.tips_in_palm(q_latch, TRIPOD_ROLES) - tips).max() < 5e-4
    q_held = q.copy()
    for _ in range(10):
        q_held[idx] = ctl.hold(1.0 / 30.0)
    _, rho0 = radial_offsets(tips, axis, point)
    _, rho1 = radial_offsets(allegro.tips_in_palm(q_held, TRIPOD_ROLES), axis, point)
    assert np.allclose(rho1 - rho0, r.relief, atol=5e-5)
    theta = 0.6
    dt, last = 1.0 / 30.0, 0.0
    for _ in range(60):  # the arm follows the intent's step within its rate limit, and stops on it
        turn = ctl.turn(frame(q, q_held, theta=theta), grip, 0.0)
        assert 0.0 <= turn.theta_arm - last <= r.arm_rate * dt + 1e-12
        last = turn.theta_arm
    T_turned = turn.arm_cmd
    assert turn.theta_arm == pytest.approx(theta, abs=1e-9)
    assert np.allclose(T_turned, T_rotation_about_line(axis, point, theta) @ T_arm)
    # the release: the tips retreat radially from the remembered grip axis
    ctl.end(frame(q, q_held), EpisodeEnd(0.0, theta))
    _, rho_ret = radial_offsets(allegro.tips_in_palm(q_held, TRIPOD_ROLES), axis, point)
    q_ret = q_held.copy()
    q_ret[idx] = ctl.retreat.q_to
    _, rho_out = radial_offsets(allegro.tips_in_palm(q_ret, TRIPOD_ROLES), axis, point)
    assert np.all(rho_out > rho_ret + 0.25 * g.retreat)  # out (as far as the joint limits let them)
    q_cmd, t, T_sent = q_held, 0.0, T_turned
    while t < 1.5:  # the operator stays put (live = the grip's own pose) and pinches again
        q_cmd, T_sent = ctl.pause(q, q_cmd, 1.0 / 30.0, T_arm, T_sent, pinch_engaged=t > 0.6)
        t += 1.0 / 30.0
        assert np.all(np.isfinite(q_cmd)) and np.all(allegro.clip(q_cmd) == q_cmd)
        if t < g.retreat_time:  # the arm holds the turned grip while the tips open
            assert np.allclose(T_sent, T_turned)
    assert ctl.closing == pytest.approx(1.0) and np.allclose(T_sent, T_arm)  # docked, closed, lowered
    err = np.abs(allegro.tips_in_palm(q_cmd, TRIPOD_ROLES) - tips).max()
    assert err < 1e-3  # at the latched contact points
    while t < g.memory_time + 1.0:  # past memory_time: the ratchet lets go
        q_cmd, T_sent = ctl.pause(q, q_cmd, 1.0 / 30.0, T_arm, T_sent, pinch_engaged=False)
        t += 1.0 / 30.0
        if not ctl.engaged:
            break
    assert not ctl.engaged and np.allclose(q_cmd[idx], q[idx])


def test_a_noisy_live_command_does_not_undock_the_grip():
    """tracking_noise, tuning seed 0 (1–4 mm keypoint noise, NaN bursts, glitches; a cap fixed in the
    world): one frame of that noise moves the operator's live command's grip centre by 10–31 mm, and a
    single frame beyond ``ratchet.dock`` (30 mm) used to let the grip go at once — the arm then followed
    the operator's noisy wrist and came back to the cap somewhere else (in PyBullet: 150° of cap motion
    in one pause, the next two grips missed the cap). Every re-grasp must dock at the previous grip's
    arm pose, and every release must open before the arm moves."""
    from dextwist.synth.families import FAMILIES

    cfg = apply_changes(dextwist.load_config("default"), {"twist": {"grip": {"strategy": "ratchet"}}})
    rt = dextwist.Retargeter(cfg)
    rec = FAMILIES["tracking_noise"].make(0)
    grips, A, active = [], [], []
    for f in rec:
        r = rt.step(f)
        A.append(r.arm_cmd)
        active.append(r.intent.active)
        if r.intent.active and rt.strategy.grip is not None and not any(rt.strategy.grip is g for g in grips):
            grips.append(rt.strategy.grip)
    assert len(grips) >= 3
    for prev, nxt in itertools.pairwise(grips):  # docked: latched at the previous grip's arm pose
        np.testing.assert_allclose(nxt.T_arm, prev.T_arm, atol=1e-3)
    A, a = np.array(A), np.array(active)
    hold = round(cfg.twist.grip.retreat_time * rec.rate)
    for e in np.flatnonzero(a[:-1] & ~a[1:]) + 1:  # the first frame after each grip
        if e + hold < len(A):  # the tips open first, with the arm where the grip ended
            np.testing.assert_allclose(A[e : e + hold - 1], np.broadcast_to(A[e - 1], (hold - 1, 4, 4)))


def test_after_a_held_frame_the_arm_turns_no_faster_than_its_rate(allegro):
    """A frame the tracker lost sends the last arm command again; on the next usable frame (``dt`` two
    frames, ``dt_sent`` one) the intent may have jumped, and the arm turns at most ``arm_rate`` over
    one frame: on ``tracking_noise`` the arm had stepped 17° (45 mm at the mount) and the thumb
    pressed at 70 N."""
    from dextwist.pipeline.grip import GripConfig, RatchetConfig
    from dextwist.pipeline.strategies import LatchedGrip, StrategyFrame
    from dextwist.pipeline.strategies.ratchet import RatchetStrategy

    g, r = GripConfig(strategy="ratchet"), RatchetConfig()
    idx = allegro.finger_joints(TRIPOD_ROLES)
    ctl = RatchetStrategy(allegro, idx, g, r, t_ramp=0.2, T_mount_palm=np.eye(4))
    q = allegro.clip(allegro.neutral() + 0.3)
    tips = allegro.tips_in_palm(q, TRIPOD_ROLES)
    axis = np.cross(tips[1] - tips[0], tips[2] - tips[0])
    axis /= np.linalg.norm(axis)
    grip = LatchedGrip(axis, circumcentre(tips), None, tips, q, np.eye(4))
    dt = 1.0 / 30.0

    def frame(theta, dt_usable, dt_sent):
        return StrategyFrame(q, q, dt_usable, theta, np.eye(4), np.eye(4), np.eye(4), True, 0.0, dt_sent)

    ctl.begin(frame(0.0, dt, dt), grip)
    last = 0.0
    for k in range(1, 6):  # turning at the rate limit
        last = ctl.turn(frame(r.arm_rate * dt * k, dt, dt), grip, 0.0).theta_arm
    jump = ctl.turn(frame(last + 0.3, 2 * dt, dt), grip, 0.0).theta_arm  # a held frame, then 17°
    assert jump - last <= r.arm_rate * dt + 1e-9


def _latched_ratchet(allegro, r):
    """A RatchetStrategy with ``r`` on the Allegro, a grip latched at the neutral pose + 0.3 rad (the
    palm and the arm at the identity): the strategy, q (n,), the tips (3, 3) and the grip's axis (3,)."""
    from dextwist.pipeline.grip import GripConfig
    from dextwist.pipeline.strategies.ratchet import RatchetStrategy

    idx = allegro.finger_joints(TRIPOD_ROLES)
    ctl = RatchetStrategy(allegro, idx, GripConfig(strategy="ratchet"), r, 0.2, np.eye(4))
    q = allegro.clip(allegro.neutral() + 0.3)
    tips = allegro.tips_in_palm(q, TRIPOD_ROLES)
    axis = np.cross(tips[1] - tips[0], tips[2] - tips[0])
    axis /= np.linalg.norm(axis)
    ctl.grip_latched(np.eye(4), np.eye(4), axis, circumcentre(tips), q, tips)
    return ctl, q, tips, axis


@pytest.mark.parametrize("hold", [False, True])
def test_a_docked_regrasp_keeps_the_memory_with_hold_axis(allegro, hold):
    """``ratchet.hold_axis``: a docked re-grasp that latches tips 0.3 mm off the remembered ones (its
    IK error) keeps the remembered contact points, axis and centre; without it they are re-latched."""
    from dextwist.pipeline.grip import RatchetConfig

    ctl, q, tips, axis = _latched_ratchet(allegro, RatchetConfig(hold_axis=hold))
    first = ctl.grip
    first.docked = True  # the grip ended and the arm came back to its dock
    off = tips + np.array([0.0003, 0.0, 0.0])
    ctl.grip_latched(np.eye(4), np.eye(4), axis, circumcentre(off), q, off)
    kept = np.allclose(ctl.grip.tips, first.tips) and np.allclose(ctl.grip.point, first.point)
    assert kept == hold


def test_a_regrasp_caught_on_the_joint_limits_starts_again_from_the_held_pose(allegro, monkeypatch):
    """From the tripod's lower joint limits the re-grasp's IK stays 12.8 mm off its goal; it starts
    again from the grip's held pose and lands on the goal (the LEAP's middle tip, tuning seeds)."""
    from dextwist.pipeline.grip import RatchetConfig
    from dextwist.pipeline.strategies import ratchet

    r = RatchetConfig()
    ctl = _latched_ratchet(allegro, r)[0]
    goal = ctl.grip.regrasp_tips(np.eye(4), 1.0, ctl.g.retreat, r.standoff)

    def miss(retry: float) -> float:
        monkeypatch.setattr(ratchet, "REGRASP_RETRY", retry)
        q_re = ctl.regrasp_pose(allegro.q_lower.copy(), np.eye(4), 1.0)
        assert np.all(allegro.clip(q_re) == q_re)
        return float(np.abs(allegro.tips_in_palm(q_re, TRIPOD_ROLES) - goal).max())

    retry = ratchet.REGRASP_RETRY
    assert miss(np.inf) > 5e-3  # (the start alone: caught)
    assert miss(retry) < 5e-5
