"""PyBullet validation (dextwist.sim): the simulated cap, scripted tripod twists, the episode runner,
Table II metrics and the ``sim`` command line."""

from __future__ import annotations

import numpy as np
import pytest

import dextwist

pytest.importorskip("pybullet")

from dextwist.errors import ConfigError
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.twist import TwistObjective
from dextwist.recording import RESULT_KEYS
from dextwist.sim.config import ObjectConfig, SimConfig, sim_config
from dextwist.sim.objects import Placement, SimObject, add_object
from dextwist.sim.scene import SimScene, connect
from dextwist.sim.scripted import pinch_pose, scripted_tripod_twist

DEG = np.pi / 180.0


SERVOS = ["rigid", "pd"]


def _cfg(servo: str, **changes) -> SimConfig:
    """The default simulation with the given joint servo."""
    hand = {"servo": servo, **changes.pop("hand", {})}
    return sim_config("cap", hand=hand, **changes)


@pytest.fixture(scope="module", params=SERVOS)
def twists(request):
    """Scripted +30° and −30° tripod twists of a cap (one scene each), per joint servo."""
    out = {}
    for sign in (+1, -1):
        scene = SimScene("allegro_right", _cfg(request.param))
        out[sign] = (scripted_tripod_twist(scene, sign * 30 * DEG), scene)  # the scene stays open
    out["servo"] = request.param
    yield out
    for sign in (+1, -1):
        out[sign][1].close()


def _short_recording(seed: int = 3, n_grips: int = 1):
    synth = pytest.importorskip("dextwist.synth")
    return synth.make_twist_recording(seed, n_grips=n_grips, direction="positive")


@pytest.mark.parametrize("servo", SERVOS)
def test_cap_stays_still_without_contact(servo):
    with SimScene("allegro_right", _cfg(servo)) as scene:
        scene.reset(scene.hand.neutral(), np.eye(4))
        # a cap 0.3 m from the hand, its axis tilted 40° from the vertical (gravity must not turn it)
        c, s = np.cos(40 * DEG), np.sin(40 * DEG)
        T = np.eye(4)
        T[:3, :3] = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        T[:3, 3] = [0.3, 0.0, 0.0]
        obj = SimObject(scene, ObjectConfig(), Placement(T, 0.02, 0.025, 0.0, np.zeros(3)))
        a0 = obj.angle()
        scene.step(240, scene.hand.neutral())  # 1 s at 240 Hz
        assert not scene.bc.getContactPoints(bodyA=scene.body, bodyB=obj.body)
        assert abs(obj.angle() - a0) < 0.1 * DEG


@pytest.mark.parametrize("sign", [+1, -1])
def test_scripted_tripod_twist_turns_the_cap(twists, sign):
    run, scene = twists[sign]
    turned = run.at("twist")[-1] - run.at("twist")[0]
    if twists["servo"] == "pd" and sign < 0:
        # measured: −3.5°. The thumb, commanded a few degrees into the cap with joint 12 at its upper
        # limit, presses 13–43 N (its sphere is ~15 mm from joint 15) while the compliant index and
        # middle press < 1 N: the thumb does not orbit and brakes the cap (docs/simulation.md). It
        # still turns the commanded way, and much less than the rigid hand does
        assert 0 < sign * turned < 15 * DEG, np.degrees(turned)
        return
    # at least half the commanded 30°, in the commanded direction
    assert sign * turned > 15 * DEG, np.degrees(turned)
    # the three tip spheres were on the rim while it turned
    twist = run.phase == "twist"
    assert np.mean(run.force[twist] > 0, axis=0).min() > 0.5
    # sign convention: the object angle is counter-clockwise about a_ref, like θ_robot (and θ_task):
    # the kinematic θ_r of the commanded tripod turns the same way as the object
    hand = scene.hand
    obj = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES))
    q0 = pinch_pose(hand)
    obj.latch(q0)
    a_world = scene.T_world_palm()[:3, :3] @ obj.ref.a_ref
    assert a_world @ run.obj.axis > 0.99  # the object's axis is the tripod's a_ref (palm normal side)


def test_scripted_twist_theta_r_sign():
    """θ_r of tips turned counter-clockwise about a_ref is positive (the object's convention)."""
    from dextwist.pipeline.arm import rotation_about
    from dextwist.robot.model import RobotHand
    from dextwist.sim.scripted import ik_tips

    hand = RobotHand.load("allegro_right")
    obj = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES))
    q0 = pinch_pose(hand)
    ref = obj.latch(q0)
    P0 = hand.tips_in_palm(q0, TRIPOD_ROLES)
    for ang in (+10 * DEG, -10 * DEG):
        R = rotation_about(ref.a_ref, ang)
        q = ik_tips(hand, q0, (P0 - ref.c_ref) @ R.T + ref.c_ref, iters=40)
        assert obj.theta(q) == pytest.approx(ang, abs=1.5 * DEG)


def test_release_leaves_the_cap_where_it_is(twists):
    run, scene = twists[+1]
    held = run.at("hold")[-1]
    assert abs(run.at("rest")[-1] - held) < 2.5 * DEG  # measured 0.1–1.7° (480 Hz steps) after a 65° turn
    # and the fingers are really off it at the end
    assert not scene.bc.getContactPoints(bodyA=scene.body, bodyB=run.obj.body)


@pytest.mark.parametrize("servo", SERVOS)
@pytest.mark.parametrize("kind", ["key", "knob"])
def test_key_and_knob_are_placed_at_the_tripod(kind, servo):
    cfg = sim_config(kind, hand={"servo": servo})
    with SimScene("allegro_right", cfg) as scene:
        q = pinch_pose(scene.hand, side=0.04)  # tips are the sphere centres (role file)
        scene.reset(q, np.eye(4))
        scene.step(24, q)
        obj = add_object(scene, cfg.object)
        assert obj.kind == kind
        scene.step(48, q)
        assert np.isfinite(obj.angle()) and abs(obj.angle()) < 10 * DEG
        if kind == "key":
            from dextwist.sim.key import HARD_MARGIN

            info = scene.bc.getJointInfo(obj.body, 0)
            # the lock's stop is at key_limit (sim.key: a stiff spring), the URDF's hard limits beyond
            lim = cfg.object.key_limit + HARD_MARGIN
            assert info[8] == pytest.approx(-lim) and info[9] == pytest.approx(lim)
        # the tips are at the object's surface, give or take the interference
        assert np.all(np.abs(obj.placement.tip_gaps) < 0.01)


def test_an_object_placed_while_the_base_lags_is_placed_about_the_arm_command():
    """The first grip places the object about the commanded grip, the joints' and the arm's: placed
    while the hand's base is still 2 mm short of its target, the rim is at each tip's planned gap
    once the base has arrived. (Placed about the lagging palm, each tip would end up to 3 mm off it:
    on ``world_cap`` tuning seed 7, the index then never touched the cap in any grip.)"""
    cfg = sim_config("cap")
    with SimScene("allegro_right", cfg) as scene:
        q = pinch_pose(scene.hand, side=0.04)
        scene.reset(q, np.eye(4))
        scene.step(24, q)
        P, _, _ = scene.commanded_tips_world(q)
        u = P[0] - P.mean(axis=0)
        T = np.eye(4)
        T[:3, 3] = 0.003 * u / np.linalg.norm(u)  # the arm command moves 3 mm toward the thumb
        scene.set_base_target(T)
        scene.step(1, q)
        lag = np.linalg.norm(scene.T_world_mount()[:3, 3] - T[:3, 3])
        assert lag > 2e-3, lag  # the base is on its way
        obj = add_object(scene, cfg.object, q=q)
        scene.step(120, q)
        assert np.linalg.norm(scene.T_world_mount()[:3, 3] - T[:3, 3]) < 2e-4
        _, C, R = scene.commanded_tips_world(q)  # the command, about the palm where it now is
        gaps, _ = obj.surface_coordinates(C, R)
        assert np.allclose(gaps, obj.placement.tip_gaps, atol=2e-4), (gaps, obj.placement.tip_gaps)


@pytest.mark.parametrize("servo", SERVOS)
def test_runner_never_sends_nan_or_out_of_limit_targets(servo):
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.recording import Recording
    from dextwist.sim.episode import run_sim

    rec = _short_recording()
    kp = rec.keypoints.copy()
    T = len(kp)
    active = np.flatnonzero(rec.truth["truth_active"])
    kp[active[5] : active[5] + 6] = np.nan  # a gap inside the grip
    kp[10:12, 4] = np.nan  # a missing thumb tip
    kp[20] = np.inf
    rec = Recording(
        kp, rec.layout, rec.timestamps, hand=rec.hand, wrist=rec.wrist, frame=rec.frame, truth=rec.truth
    )
    rt = Retargeter.from_config("allegro_right")
    sent = []
    cfg = _cfg(servo)
    with SimScene(rt.desc, cfg) as scene:
        scene.on_send = lambda q: sent.append(q.copy())
        res = run_sim(rt, rec, cfg, scene=scene, progress=False)
        lo, hi = scene.hand.q_lower, scene.hand.q_upper
    S = np.array(sent)
    assert len(S) >= T
    assert np.all(np.isfinite(S)) and np.all(lo <= S) and np.all(hi >= S)
    assert np.all(np.isfinite(res["q_target"])) and np.all(np.isfinite(res["q_actual"]))
    # the result contract of the runner, plus the simulation's arrays
    for k in RESULT_KEYS:
        assert k in res
    assert res["object_angle"].shape == (T,) and res["contact_force"].shape == (T, 3)
    assert res["contact_slip"].shape == (T, 3) and res["q_actual"].shape == (T, rt.hand.n)
    t0 = int(res["object_frame"])
    assert t0 >= 0 and np.all(np.isfinite(res["object_angle"][t0:]))
    assert np.all(np.isnan(res["object_angle"][:t0]))


def test_sim_metrics_on_a_made_up_result():
    from dextwist.sim.evaluation import grips, sim_metrics

    T = 60
    th = np.concatenate([np.zeros(10), np.linspace(0, 0.5, 20), np.full(10, 0.5), np.linspace(0.5, 1.0, 20)])
    active = np.zeros(T, bool)
    active[10:30] = active[40:60] = True
    episode = np.zeros(T, int)
    episode[10:40], episode[40:] = 1, 2
    frac = np.zeros((T, 3))
    frac[10:30] = 1.0  # grip 1 held by all three tips
    frac[40:60, 0] = 1.0  # grip 2: only the thumb touches → lost
    obj = np.full(T, np.nan)
    obj[10:] = th[10:]
    r = {
        "active": active,
        "episode": episode,
        "theta_task": th,
        "theta_robot": th,
        "object_angle": obj,
        "object_frame": np.array(10),
        "contact_frac": frac,
        "contact_force": frac * 5.0,
        "contact_slip": np.zeros((T, 3)),
    }
    m = sim_metrics([r])
    assert m.rmse_deg == pytest.approx(0.0, abs=1e-9) and m.rho == pytest.approx(1.0)
    assert m.grips == 2 and m.lost_grips == 1
    assert m.rotation_deg == pytest.approx(np.degrees(1.0), abs=1e-6)
    gs = grips(r)
    assert [g.lost for g in gs] == [False, True]
    assert np.isnan(m.tip_travel_mm)  # no tip orbit recorded
    assert m.slipped_grips == 0 and not any(g.slipped for g in gs)

    # slipped: grip 1's tips touch but the object stays put (0° for 28.6° intended); a lost grip is
    # not counted twice
    still = obj.copy()
    still[10:40] = 0.0
    m = sim_metrics([{**r, "object_angle": still}])
    assert [g.slipped for g in grips({**r, "object_angle": still})] == [True, False]
    assert m.slipped_grips == 1 and m.lost_grips == 1

    # tip travel: grip 1 rigid (the tips orbit with the object), grip 2 the tips stand still on a 20 mm rim
    orbit = np.full((T, 3), np.nan)
    orbit[10:40] = obj[10:40, None]
    orbit[40:] = obj[40]
    m = sim_metrics([{**r, "tip_orbit": orbit, "object_radius": np.array(0.02)}])
    assert m.tip_travel_mm == pytest.approx(0.5 * (0.0 + 0.5 * 20.0), rel=1e-9)

    # a late latch: in grip 1's first 5 frames the robot is still coming back (no tip touches, its open
    # tips orbit 0.8 rad with the returning arm), then it holds rigidly: no travel along the rim
    late = frac.copy()
    late[10:15] = 0.0
    orbit_late = orbit.copy()
    orbit_late[10:15] = obj[15] + np.linspace(0.8, 0.16, 5)[:, None]
    m = sim_metrics([{**r, "contact_frac": late, "tip_orbit": orbit_late, "object_radius": np.array(0.02)}])
    assert m.tip_travel_max_mm == pytest.approx(0.5 * 20.0, rel=1e-9)  # grip 2's, not grip 1's


def test_headless_connect_prints_nothing(capfd):
    """Bullet's connect writes ``argv[0]=`` to the C-level stdout; a batch of episodes must not."""
    bc = connect(gui=False)
    bc.disconnect()
    print("after")
    assert capfd.readouterr().out == "after\n"


def test_config_validation():
    with pytest.raises(ConfigError):
        ObjectConfig(kind="bottle")
    with pytest.raises(ConfigError):
        SimConfig().replace(hand={"hold_base": "sometimes"})
    assert sim_config("knob").object.kind == "knob"
    from dextwist.sim.scene import SimScene as S

    with S("allegro_right", SimConfig()) as scene:
        assert np.allclose(scene.max_torque, 0.7)  # "auto": the Allegro's real motors, not the URDF's 15
    with S("allegro_right", SimConfig().replace(hand={"max_torque": "urdf"})) as scene:
        assert np.allclose(scene.max_torque, 15.0)
    assert SimConfig().hand.servo == "rigid"
    for bad in ({"servo": "spring"}, {"stiffness": 0.0}, {"stiffness": "3"}, {"damping": -0.1}):
        with pytest.raises(ConfigError, match="hand\\."):
            SimConfig().replace(hand=bad)


def test_cli_sim_writes_result_and_plot(tmp_path):
    from dextwist.cli.main import main
    from dextwist.recording import load_result, save_recording

    rec = _short_recording(seed=5)
    src = save_recording(tmp_path / "rec.npz", rec)
    out, png = tmp_path / "res.npz", tmp_path / "res.png"
    assert (
        main(
            [
                "sim",
                str(src),
                "--object",
                "cap",
                "--mode",
                "vector",
                "-o",
                str(out),
                "--plot",
                str(png),
                "--no-progress",
            ]
        )
        == 0
    )
    res = load_result(out)
    assert str(res["mode"]) == "vector" and str(res["object_kind"]) == "cap"
    assert res["object_angle"].shape == (len(rec),) and res["q_actual"].shape == res["q"].shape
    assert png.stat().st_size > 10_000
    # the viewer draws the simulated object where it is: fixed in the world, at the robot's tips
    from dextwist.viz.scene import HandScene
    from dextwist.viz.states import FrameBuilder

    t0 = int(res["object_frame"])
    assert t0 >= 0
    hand = dextwist.RobotHand.load("allegro_right")
    frames = list(FrameBuilder(HandScene(hand, None)).from_result(res, rec))
    assert all(f.object_pose is None for f in frames[:t0])
    pose = frames[t0].object_pose
    tips = hand.tips_in_palm(res["q_actual"][t0], TRIPOD_ROLES)  # (3, 3) sphere centres, palm frame
    axis, origin = pose[:3, 2], pose[:3, 3]
    d = tips - origin
    radial = np.linalg.norm(d - np.outer(d @ axis, axis), axis=1)
    assert np.all(np.abs(radial - float(res["object_radius"]) - 0.012) < 0.004)
    assert main(["view", str(out), "--recording", str(src), "--html", str(tmp_path / "v.html")]) == 0


@pytest.mark.parametrize("servo", SERVOS)
@pytest.mark.parametrize("robot", ["allegro_right", "allegro_left", "leap_right"])
def test_every_bundled_hand_loads_and_follows_its_base_target(robot, servo):
    from dextwist.pipeline.arm import rotation_about

    T = np.eye(4)
    T[:3, :3] = rotation_about(np.array([0.3, -0.5, 0.8]), 0.7)
    T[:3, 3] = [0.3, -0.1, 1.1]
    with SimScene(robot, _cfg(servo)) as scene:
        q = scene.hand.neutral()
        scene.reset(q, T)
        assert np.allclose(scene.T_world_mount(), T, atol=1e-6)
        assert all(s.radius > 0 for s in scene.tip_sphere.values())
        T2 = T.copy()
        T2[:3, 3] += [0.02, 0.0, -0.01]
        scene.set_base_target(T2)
        scene.step(120, q)  # 0.5 s
        assert np.linalg.norm(scene.T_world_mount()[:3, 3] - T2[:3, 3]) < 2e-3
        # the kinematic model and Bullet agree on where the tips are
        P_cmd, C_cmd, _ = scene.commanded_tips_world(scene.q_actual())
        assert np.allclose(P_cmd, scene.tip_frames_world(), atol=2e-3)
        assert np.allclose(C_cmd, scene.tip_spheres_world()[0], atol=2e-3)


def test_a_ramped_base_follows_a_steady_arm_command_without_lag():
    """An arm command streamed at 30 Hz, moving at 0.3 m/s while turning at 60°/s: the hand's base is
    where each command puts it at the end of the frame. (A ramp that started from the last target sent,
    which runs ``base_lead_steps`` ahead, instead of from the last command, left it 0.67 mm off
    here, and under a grip's contact forces alternately 0.1 and 0.8° behind from frame to frame.)"""
    from dextwist.pipeline.arm import rotation_about

    with SimScene("allegro_right", _cfg("pd")) as scene:
        q = scene.hand.neutral()
        scene.reset(q, np.eye(4))
        scene.step(24, q)
        offsets = []
        for k in range(1, 31):
            T = np.eye(4)
            T[:3, :3] = rotation_about(np.array([0.0, 0.0, 1.0]), np.radians(60.0) * k / 30)
            T[:3, 3] = [0.3 * k / 30, 0.0, 0.0]
            scene.set_base_target(T, ramp=True)
            scene.step(8, q)
            offsets.append(np.linalg.norm(scene.T_world_mount()[:3, 3] - T[:3, 3]))
        assert max(offsets[5:]) < 1e-4, np.round(np.array(offsets) * 1e3, 2)


def test_release_retreat_lets_go_of_the_cap_between_grips():
    """With the re-grasp levers (default), the tripod tips have let go of the simulated cap 0.33 s after
    each grip ends (recording 5 of the Table II suite)."""
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import grips
    from dextwist.synth import standard_suite

    rec = standard_suite("twist", n=9, seed=0)[5]
    r = run_sim(Retargeter(dextwist.load_config("default")), rec, SimConfig(), progress=False)
    gs = grips(r)
    assert len(gs) == 4
    pressed = [float(r["contact_force"][g.last + 10].sum()) for g in gs[:-1]]
    assert max(pressed) < 0.5, pressed


# ---- the compliant (pd) joint servo -----------------------------------------------------------------


def _distal_torque(scene: SimScene, joint: str, tau: float) -> None:
    """Apply ``tau`` (N·m) to the link of ``joint`` about that joint's axis (for the next step only)."""
    j = int(scene.pb_joints[scene.hand.joint_names.index(joint)])
    axis_local = np.asarray(scene.bc.getJointInfo(scene.body, j)[13])
    R = np.array(scene.bc.getMatrixFromQuaternion(scene.bc.getLinkState(scene.body, j)[5])).reshape(3, 3)
    scene.bc.applyExternalTorque(scene.body, j, list(tau * (R @ axis_local)), scene.p.WORLD_FRAME)


@pytest.mark.parametrize("kp", [1.0, 3.0])
def test_pd_servo_static_stiffness(kp):
    """A joint pushed by a known torque τ deflects by τ / kp and stays still (no oscillation)."""
    tau = 0.05
    with SimScene("allegro_right", _cfg("pd", hand={"stiffness": kp}, gravity=(0.0, 0.0, 0.0))) as scene:
        h = scene.hand
        q0 = h.clip(h.neutral() + 0.4)
        scene.reset(q0, np.eye(4))
        scene.step(240, q0)
        for joint in ("joint_3.0", "joint_15.0", "joint_2.0"):  # index tip, thumb tip, index middle
            k = h.joint_names.index(joint)
            before = scene.q_actual()[k]
            for _ in range(360):
                _distal_torque(scene, joint, tau)
                scene.step(1)
            assert scene.q_actual()[k] - before == pytest.approx(tau / kp, rel=0.05), joint
            assert np.abs(scene.qd_actual()).max() < 1e-3
            scene.step(360)  # let go
            assert scene.q_actual()[k] - before == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("kp", [1.0, 3.0])
def test_pd_servo_free_hand_tracks_a_step_without_overshoot(kp):
    """Unloaded (gravity compensated), every joint follows a 17° step as a first-order lag with time
    constant ≈ kd/kp + dt, without overshoot, and comes to rest at the target."""
    cfg = _cfg("pd", hand={"stiffness": kp})
    with SimScene("allegro_right", cfg) as scene:
        h = scene.hand
        q0 = h.neutral()
        scene.reset(q0, np.eye(4))
        scene.step(120, q0)
        assert np.abs(scene.q_actual() - q0).max() < 0.1 * DEG
        q1 = h.clip(q0 + 0.3)
        Q = []
        for k in range(480):
            scene.step(1, q1 if k == 0 else None)
            Q.append(scene.q_actual())
        frac = (np.array(Q) - q0) / (q1 - q0)
        tc = np.argmax(frac >= 1 - np.exp(-1), axis=0) * cfg.time_step  # 63 % rise time per joint
        expected = cfg.hand.damping / kp + cfg.time_step
        assert np.all(np.abs(tc - expected) < 0.25 * expected), (tc, expected)
        assert frac.max() < 1.05  # no overshoot beyond 5 %
        assert np.abs(Q[-1] - q1).max() < 0.5 * DEG
        assert np.abs(scene.qd_actual()).max() < 1e-2


def test_pd_servo_blocked_finger_presses_with_its_spring_torque():
    """A finger commanded into a fixed box stops at it and presses with kp (q* − q) (+ gravity
    compensation), steadily: the motor's torque varies by < 2 % over the last 0.5 s."""
    from scipy.spatial.transform import Rotation

    kp = 3.0
    with SimScene("allegro_right", _cfg("pd", hand={"stiffness": kp})) as scene:
        h = scene.hand
        q0 = h.neutral()
        scene.reset(q0, np.eye(4))
        scene.step(120, q0)
        k = h.joint_names.index("joint_1.0")
        C, R = scene.tip_spheres_world(("index",))
        q1 = q0.copy()
        q1[k] += 0.05
        _, C1, _ = scene.commanded_tips_world(q1, ("index",))
        d = (C1[0] - C[0]) / np.linalg.norm(C1[0] - C[0])  # where the tip goes as joint 1 flexes
        x = np.cross(d, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        quat = Rotation.from_matrix(np.c_[x, np.cross(d, x), d]).as_quat()
        shape = scene.bc.createCollisionShape(scene.p.GEOM_BOX, halfExtents=[0.01] * 3)
        box = scene.bc.createMultiBody(0, shape, -1, list(C[0] + d * (R[0] + 0.012)), list(quat))
        q1[k] = q0[k] + 0.3
        j = int(scene.pb_joints[k])
        taus, qs = [], []
        for _ in range(480):
            scene.step(1, q1)
            st = scene.bc.getJointState(scene.body, j)
            taus.append(st[3])
            qs.append(st[0])
        taus, qs = np.array(taus[-120:]), np.array(qs[-120:])
        assert scene.bc.getContactPoints(bodyA=scene.body, bodyB=box)
        assert qs.mean() < q1[k] - 0.15  # stopped well short of the target
        spring = kp * (q1[k] - qs.mean()) + scene.gravity_torque(scene.q_actual())[k]
        assert taus.mean() == pytest.approx(spring, rel=0.03)
        assert taus.std() < 0.02 * abs(taus.mean())


def test_pd_servo_presses_less_than_the_rigid_servo(twists):
    """The point of the compliant servo: the same scripted grip presses the cap with a fraction of the
    rigid servo's saturated force (per finger, median over the twist)."""
    run, _scene = twists[+1]
    force = np.median(run.force[run.phase == "twist"], axis=0)
    if twists["servo"] == "rigid":
        assert force.max() > 15.0  # the thumb at its saturated torque (18 N measured)
    else:
        # measured 5.5 / 0.7 / 1.1 N with the URDF's boxes, 8.5 / 0.3 / 0.1 N with capsule fingertips
        assert force.max() < 10.0 and force[1:].max() < 2.0


def test_cli_chooses_the_servo():
    import argparse

    from dextwist.cli.sim import add_sim_arguments, sim_config_from_args

    p = argparse.ArgumentParser()
    add_sim_arguments(p)
    assert sim_config_from_args(p.parse_args([])).hand.servo == "rigid"
    args = ["--servo", "pd", "--stiffness", "1.0", "--damping", "0.2", "--gravity-compensation", "off"]
    hand = sim_config_from_args(p.parse_args(args)).hand
    assert (hand.servo, hand.stiffness, hand.damping, hand.gravity_compensation) == ("pd", 1.0, 0.2, False)
    with pytest.raises(ConfigError):
        sim_config_from_args(p.parse_args(["--servo", "pd", "--stiffness", "-1"]))


# ---- fingertip pad contact (hand.pad) ---------------------------------------------------------------
def _pad_bench(hand, mode: str, press_force: float = 10.0) -> float:
    """A free cap (R = 20 mm, the default cap's joint friction) and fingertip spheres (r = 12 mm) with
    ``hand``'s pad contact, in a bare Bullet world without gravity; returns the cap's turn (deg).

    ``"roll"``: two spheres on opposite sides of the rim, their orientation held fixed (like the Allegro's
    distal links, which barely turn in a grip), pressed with ``press_force`` (N) and carried 30° round the
    axis: rolling without slip turns the cap by (R + r)/R × 30° = 48°. ``"twist"``: one sphere pressed on
    the cap's face along the axis with ``press_force`` and spun 30° about the axis: only the torsional
    friction about the contact normal, (pair spinning coefficient) × N, can turn the cap."""
    import os
    import tempfile

    import pybullet as p
    from pybullet_utils import bullet_client

    from dextwist.sim.objects import object_urdf
    from dextwist.sim.scene import pad_dynamics

    R, r = 0.020, 0.012
    oc = ObjectConfig()
    bc = bullet_client.BulletClient(p.DIRECT)
    try:
        bc.setPhysicsEngineParameter(fixedTimeStep=1 / 240, numSolverIterations=100)
        bc.setGravity(0, 0, 0)
        fd, path = tempfile.mkstemp(suffix=".urdf")
        with os.fdopen(fd, "w") as f:
            f.write(object_urdf(oc, Placement(np.eye(4), R, oc.height, 0.0, np.zeros(3))))
        cap = bc.loadURDF(path, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE)
        os.unlink(path)
        pad = hand.contact(r)
        obj_spin, obj_roll = (0.0, 0.0) if pad.pair else (oc.spinning_friction, oc.rolling_friction)
        bc.changeDynamics(
            cap, 0, lateralFriction=oc.lateral_friction, spinningFriction=obj_spin, rollingFriction=obj_roll
        )
        bc.setJointMotorControl2(cap, 0, p.VELOCITY_CONTROL, targetVelocity=0.0, force=oc.friction_torque)
        col = bc.createCollisionShape(p.GEOM_SPHERE, radius=r)
        kw = pad_dynamics(pad, hand.lateral_friction, oc.lateral_friction)
        if mode == "roll":
            d = R + r - 0.0015  # commanded 1.5 mm into the rim: the constraint presses with its limit
            starts = [np.array([d, 0.0, 0.0]), np.array([-d, 0.0, 0.0])]
        else:
            starts = [np.array([0.0, 0.0, 0.5 * oc.height + r - 0.0015])]
        bodies = []
        for c0 in starts:
            s = bc.createMultiBody(0.05, col, -1, list(c0), [0, 0, 0, 1])
            bc.changeDynamics(s, -1, linearDamping=0.0, angularDamping=0.0, **kw)
            k = bc.createConstraint(s, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], list(c0))
            bc.changeConstraint(k, maxForce=press_force)
            bodies.append(k)
        for _ in range(60):
            bc.stepSimulation()
        a0 = bc.getJointState(cap, 0)[0]
        n = 480
        for i in range(n):
            ang = 30 * DEG * (i + 1) / n
            c, s_ = np.cos(ang), np.sin(ang)
            rot = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
            for k, c0 in zip(bodies, starts, strict=True):
                if mode == "roll":
                    bc.changeConstraint(k, list(rot @ c0), maxForce=press_force)
                else:
                    quat = [0.0, 0.0, np.sin(ang / 2), np.cos(ang / 2)]
                    bc.changeConstraint(k, list(c0), jointChildFrameOrientation=quat, maxForce=press_force)
            bc.stepSimulation()
        return float(np.degrees(bc.getJointState(cap, 0)[0] - a0))
    finally:
        bc.disconnect()


def test_pad_models_and_their_derivation():
    from dextwist.sim.config import HandSimConfig, hertz_patch_radius

    rigid = HandSimConfig(pad="rigid").contact()
    assert (rigid.spinning, rigid.rolling, rigid.pair, rigid.stiffness) == (0.003, 0.0001, False, None)
    assert (HandSimConfig().pad, HandSimConfig().pad_stiffness) == ("soft", True)  # the default
    soft = HandSimConfig(pad="soft", pad_stiffness=False)
    c = soft.contact(0.012)
    assert c.stiffness is None
    # Hertz: a = (3 N R*/(4 E*))^(1/3); R* = sqrt(r R/(r + R) · r) for a sphere on a cylinder
    r_eq = np.sqrt(0.012 * 0.020 / 0.032 * 0.012)
    a = (3 * 10.0 * r_eq / (4 * 4.0e6 / (1 - 0.25))) ** (1 / 3)
    assert c.patch_radius == pytest.approx(a) and 0.002 < a < 0.003  # a few millimetres at 10 N
    assert c.spinning == pytest.approx(3 * np.pi / 16 * 1.0 * a)  # Hertzian torsion, μ = 1
    assert c.rolling == pytest.approx(a) and c.pair  # the pressure centre at the patch's edge
    hyst = HandSimConfig(pad="soft", pad_rolling="hysteresis", pad_hysteresis=0.2).contact(0.012)
    assert hyst.rolling == pytest.approx(3 / 16 * 0.2 * a)
    # a ∝ N^(1/3), E^(-1/3)
    a8 = hertz_patch_radius(80.0, 0.012, 0.020, 4.0e6, 0.5)
    assert a8 == pytest.approx(2 * a)
    assert hertz_patch_radius(10.0, 0.012, 0.020, 32e6, 0.5) == pytest.approx(a / 2)
    stiff = HandSimConfig(pad="soft", pad_stiffness=True).contact(0.012)
    assert stiff.stiffness == pytest.approx(2 * 4.0e6 / 0.75 * a) and stiff.damping > 0
    # raw keys win over the model
    raw = HandSimConfig(pad="soft", rolling_friction=0.005, spinning_friction=0.0).contact(0.012)
    assert (raw.rolling, raw.spinning) == (0.005, 0.0)
    for bad in ({"pad": "gel"}, {"pad_rolling": "skid"}, {"pad_modulus": 0.0}, {"pad_poisson": 0.7}):
        with pytest.raises(ConfigError):
            SimConfig().replace(hand=bad)
    with pytest.raises(ConfigError):
        SimConfig().replace(hand={"contact_stiffness": 1e4})  # damping missing


def test_scene_gives_bullet_the_pad_values():
    # rigid: rounds 1–3's coefficients on every finger link, the object keeps its own (Bullet adds them)
    with SimScene("allegro_right", SimConfig().replace(hand={"pad": "rigid"})) as scene:
        link = scene.tip_sphere["index"].link
        info = scene.bc.getDynamicsInfo(scene.body, link)
        assert (info[1], info[6], info[7]) == (1.0, 0.0001, 0.003)
        assert scene.object_surface_friction(0.003, 0.0001) == (0.003, 0.0001)
    # soft: the pad carries the pair's values (÷ the object's μ), the object none
    cfg = SimConfig().replace(hand={"pad": "soft"}, object={"lateral_friction": 0.5})
    with SimScene("allegro_right", cfg) as scene:
        pad = scene.pad["index"]
        info = scene.bc.getDynamicsInfo(scene.body, scene.tip_sphere["index"].link)
        assert info[6] == pytest.approx(pad.rolling / 0.5) and info[7] == pytest.approx(pad.spinning / 0.5)
        assert scene.object_surface_friction(0.003, 0.0001) == (0.0, 0.0)


def _rolled_pad(threshold: float) -> tuple[int, float, float]:
    """A 12 mm pad sphere (the default pad's stiffness and damping, friction anchors on) pressed 0.5 mm
    into a fixed 20 mm cylinder's side and rolled 0.3 rad round it without slipping over 1 s, then held
    1 s: (most manifold points pressing at once, peak and mean normal force (N)) over the whole run."""
    import pybullet as p

    from dextwist.sim.config import HandSimConfig, pad_contact
    from dextwist.sim.scene import configure_world, pad_dynamics

    R, r, depth = 0.020, 0.012, 0.0005
    bc = connect(False)
    try:
        configure_world(bc, SimConfig(contact_breaking_threshold=threshold))
        cyl = bc.createMultiBody(0, bc.createCollisionShape(p.GEOM_CYLINDER, radius=R, height=0.025))
        sphere = bc.createMultiBody(
            0.05, bc.createCollisionShape(p.GEOM_SPHERE, radius=r), basePosition=[R + r - depth, 0, 0]
        )
        bc.changeDynamics(sphere, -1, **pad_dynamics(pad_contact(HandSimConfig()), 1.0, 1.0, True))
        bc.changeDynamics(cyl, -1, frictionAnchor=True, lateralFriction=1.0)
        hold = bc.createConstraint(
            sphere, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [R + r - depth, 0, 0]
        )
        points, forces = [], []
        for i in range(960):
            a = 0.3 * min(1.0, i / 480)
            spin = p.getQuaternionFromEuler(
                [0, 0, a * (R + r) / r]
            )  # rolling: arc on the cylinder = arc on the sphere
            bc.changeConstraint(
                hold, [(R + r - depth) * np.cos(a), (R + r - depth) * np.sin(a), 0], spin, maxForce=500
            )
            bc.stepSimulation()
            cs = bc.getContactPoints(sphere, cyl)
            points.append(sum(c[8] < 0 for c in cs))
            forces.append(sum(c[9] for c in cs))
        return max(points), max(forces), float(np.mean(forces))
    finally:
        bc.disconnect()


def test_an_anchored_pad_rolling_on_the_rim_is_not_counted_four_times():
    """A rolling pad is one Hertz patch (~2 mm): its force is its stiffness × depth (25.3 kN/m × 0.5 mm
    = 12.6 N). Bullet's own threshold (0.02: 0.24 mm for the sphere) keeps each anchored point as the
    contact rolls on, up to four, each a spring of the whole pad (measured 42 N peak, 24 N mean); the
    default 0.05 keeps at most three (25.1 N, 17.1 N)."""
    n, peak, mean = _rolled_pad(SimConfig().contact_breaking_threshold)
    assert n <= 3 and peak < 2.2 * 12.6 and 12.6 < mean < 1.5 * 12.6, (n, peak, mean)
    n, peak, mean = _rolled_pad(0.02)
    assert n >= 3 and peak > 2.5 * 12.6 and mean > 1.5 * 12.6, (n, peak, mean)


def test_soft_pad_twists_by_its_patch_torsion_only():
    """A sphere spun on the cap's face turns it through torsional friction alone: the rigid pair length
    (6 mm: 0.06 N·m at 10 N) beats the cap's 0.02 N·m, the Hertz patch's (1.4 mm: 0.014 N·m) does not."""
    from dextwist.sim.config import HandSimConfig

    assert _pad_bench(HandSimConfig(pad="rigid"), "twist") > 25.0
    assert abs(_pad_bench(HandSimConfig(pad="soft", pad_stiffness=False), "twist")) < 1.0
    assert abs(_pad_bench(HandSimConfig(), "twist")) < 1.0  # the default: soft, with its stiffness


def test_rolling_overturn_survives_a_soft_pad():
    """Two spheres carried 30° round a cap roll on it without slipping and overturn it toward
    (R + r)/R × 30° = 48°, rigid or soft: the patch's rolling torque N·a (a ≈ 2.4 mm) is far below the
    μ N R (R = 20 mm) the sticking contact transmits, so the patch cannot stop the rolling."""
    from dextwist.sim.config import HandSimConfig

    rigid = _pad_bench(HandSimConfig(pad="rigid"), "roll")
    soft = _pad_bench(HandSimConfig(pad="soft", pad_stiffness=False), "roll")
    assert rigid > 1.3 * 30 and soft > 1.3 * 30, (rigid, soft)
    assert soft <= rigid + 0.5 and abs(soft - rigid) < 0.05 * rigid, (rigid, soft)


def test_cli_pad_flags():
    import argparse

    from dextwist.cli.sim import add_sim_arguments, sim_config_from_args

    ap = argparse.ArgumentParser()
    add_sim_arguments(ap)
    cfg = sim_config_from_args(
        ap.parse_args(["--pad", "soft", "--pad-modulus", "1.5e6", "--pad-stiffness", "off"])
    )
    assert (cfg.hand.pad, cfg.hand.pad_modulus, cfg.hand.pad_stiffness) == ("soft", 1.5e6, False)
    default = sim_config_from_args(ap.parse_args([])).hand
    assert (default.pad, default.pad_stiffness) == ("soft", True)
    assert sim_config_from_args(ap.parse_args(["--pad", "rigid"])).hand.pad == "rigid"


def test_wrist_ratchet_turns_the_cap_with_the_intent_through_every_regrasp():
    """``strategy = "ratchet"`` (the tripod holds, the arm turns the grip, the re-grasp docks where the
    last grip held): on recording 2 of the Table II suite (R ≈ 24 mm, four grips of 38–68°) every grip
    turns the cap by its intended turn within 10 %, the tips move less than 1.5 mm along the rim relative to
    the cap (0.45 mm measured), and the pauses leave it within 3°."""
    from dextwist.evaluation import apply_changes
    from dextwist.pipeline.retargeter import Retargeter
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import grips, sim_metrics
    from dextwist.synth import standard_suite

    rec = standard_suite("twist", n=9, seed=0)[2]
    cfg = apply_changes(dextwist.load_config("default"), {"twist": {"grip": {"strategy": "ratchet"}}})
    r = run_sim(Retargeter(cfg), rec, SimConfig(), progress=False)
    gs = grips(r)
    assert len(gs) == 4 and not any(g.lost for g in gs)
    for g in gs:
        assert abs(g.d_object - g.d_task) < 0.1 * abs(g.d_task), (
            np.degrees(g.d_object),
            np.degrees(g.d_task),
        )
    phi = np.asarray(r["object_angle"])
    for a, b in zip(gs[:-1], gs[1:], strict=True):
        assert abs(phi[b.first - 1] - phi[a.last]) < 3.0 * DEG
    m = sim_metrics([r])
    assert m.rmse_deg < 8.0 and m.rho > 0.98, (m.rmse_deg, m.rho)
    assert m.tip_travel_mm < 1.5, m.tip_travel_mm  # the tips turn with the cap: no sliding, no rolling
    # the squeeze goes through the pad's contact stiffness (0.8 mm placement interference at ~25 kN/m,
    # relieved by 0.4 mm): no finger presses at more than 30 N, and every grip is held with a few N
    assert m.peak_force_n < 30.0, [np.round(g.peak_force, 1) for g in gs]
    assert all(g.mean_force.max() > 2.0 for g in gs), [np.round(g.mean_force, 1) for g in gs]


@pytest.mark.parametrize("collision", ["exact", "hull"])
def test_cap_contacts_begin_where_its_geometry_is(collision):
    """``object.collision = "exact"`` (the default) gives Bullet the implicit cylinder: a sphere 0.5 mm
    outside the rim is 0.5 mm away (so the placement interference is the real one); Bullet's default
    mesh hull of a URDF cylinder (``"hull"``, rounds 1–5) already overlaps it by ~0.4 mm."""
    cfg = sim_config("cap", object={"radius": 0.02, "collision": collision})
    with SimScene("allegro_right", cfg) as scene:
        scene.reset(scene.hand.neutral(), np.eye(4))
        T = np.eye(4)
        T[:3, 3] = (1.0, 0.0, 0.0)  # far from the hand
        pl = Placement(T, 0.02, cfg.object.height, 0.0, np.zeros(3))
        obj = add_object(scene, cfg.object, placement=pl)
        bc = scene.bc
        sph = bc.createCollisionShape(scene.p.GEOM_SPHERE, radius=0.012)
        gaps = []
        for ang in np.linspace(0.0, np.pi / 3, 5):
            d = 0.02 + 0.012 + 0.0005
            b = bc.createMultiBody(0, sph, basePosition=[1.0 + d * np.cos(ang), d * np.sin(ang), 0.0])
            gaps.append(min(c[8] for c in bc.getClosestPoints(obj.body, b, 0.01, linkIndexA=0)))
            bc.removeBody(b)
    gaps = np.array(gaps)
    if collision == "exact":
        assert np.all(np.abs(gaps - 0.0005) < 1e-4), gaps
    else:
        assert np.all(gaps < -0.0002), gaps


def _ratchet(robot: str = "allegro_right"):
    from dextwist.evaluation import apply_changes
    from dextwist.pipeline.retargeter import Retargeter

    cfg = apply_changes(dextwist.load_config("default"), {"twist": {"grip": {"strategy": "ratchet"}}})
    return Retargeter(cfg.replace(robot=robot))


def test_a_drifting_wrist_does_not_drag_a_latched_grip():
    """The operator's world (world_cap, tuning seed 0: a cap fixed in the world, the wrist drifting up
    to ~6 mm / 2.5° while the fingers hold it). While a ratchet grip is on, the arm command only turns
    about the grip's axis: the point of the hand on that axis stays put (it would follow the wrist's
    drift if the arm followed the wrist), while the operator's wrist moves by millimetres."""
    from dextwist.evaluation.runner import run_recording
    from dextwist.synth.families import FAMILIES

    rec = FAMILIES["world_cap"].make(0)
    rt = _ratchet()
    res = run_recording(rt, rec)
    a, ep, A = np.asarray(res["active"]), np.asarray(res["episode"]), np.asarray(res["arm_cmd"])
    wrist = np.asarray(rec.wrist)[:, :3, 3]
    moved = []
    for k in np.unique(ep[a]):
        idx = np.flatnonzero(a & (ep == k))
        t0 = idx[0]
        R0, p0 = A[t0][:3, :3], A[t0][:3, 3]
        # the grip's axis in the base frame: the fixed line about which the arm turns (found from the
        # two poses furthest apart in angle: every pose is R0 turned about one line)
        axis_pts = []
        for t in idx[1:]:
            dR = A[t][:3, :3] @ R0.T
            # a fixed point x of the motion x -> dR (x - p0) + p_t, on the axis: least squares
            M = np.eye(3) - dR
            b = A[t][:3, 3] - dR @ p0
            if np.linalg.norm(M) > 0.05:
                axis_pts.append(np.linalg.lstsq(M, b, rcond=None)[0])
        if len(axis_pts) >= 2:
            P = np.array(axis_pts)
            d = P - P.mean(axis=0)
            u = np.linalg.svd(d)[2][0]  # the axis direction; spread across it is the drag
            across = d - np.outer(d @ u, u)
            assert np.abs(across).max() < 5e-4, np.abs(across).max()
        moved.append(np.linalg.norm(wrist[idx] - wrist[t0], axis=1).max())
    assert len(moved) >= 2 and max(moved) > 2e-3, moved  # the operator's wrist did drift


def test_world_fixed_cap_is_not_moved_between_grips():
    """The same world_cap session in PyBullet (ratchet): the cap turns with each grip as intended
    (within 10 % and 5°), the tips do not travel along it (< 2 mm per grip), no grip is lost, and the
    cap moves less than 3° in all while no grip is on
    (release, return, re-grasp and the wrist's departure)."""
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import grips, sim_metrics
    from dextwist.synth.families import FAMILIES

    rec = FAMILIES["world_cap"].make(0)
    r = run_sim(_ratchet(), rec, SimConfig(), progress=False)
    gs = grips(r)
    assert len(gs) >= 3 and not any(g.lost for g in gs)
    for g in gs:
        assert abs(g.d_object - g.d_task) < max(0.1 * abs(g.d_task), 5 * DEG), (
            np.degrees(g.d_object),
            np.degrees(g.d_task),
        )
    m = sim_metrics([r])
    assert m.idle_max_deg < 3.0, m.idle_max_deg
    assert m.tip_travel_max_mm < 3.0 and m.tip_travel_mm < 2.0, (m.tip_travel_mm, m.tip_travel_max_mm)
    # issue 15's 30 N (24.3 N here; 41 N in the first grip's closing before round 10's placement and
    # arm-ramp fixes of the simulator)
    assert m.peak_force_n < 30.0, m.peak_force_n
    assert m.rmse_deg < 8.0 and m.truth_rmse_deg < 10.0, (m.rmse_deg, m.truth_rmse_deg)


def test_a_lowered_cap_is_sized_for_its_edge():
    """A cap whose face is below the tip-sphere centres (``top_margin`` < 0) meets the spheres at its
    edge: the radius is sized so that each sphere still reaches ``interference`` into that edge."""
    from dextwist.sim.objects import place_at_tripod

    a = np.array([0.0, 0.0, 1.0])
    ang = np.array([0.0, 2.1, 4.2])
    S = np.c_[0.03 * np.cos(ang), 0.03 * np.sin(ang), np.zeros(3)]
    rs = np.full(3, 0.012)
    for margin in (0.0, -0.002, -0.004):
        cfg = ObjectConfig(top_margin=margin)
        pl = place_at_tripod(cfg, a, S, S, rs)
        np.testing.assert_allclose(pl.tip_gaps, -cfg.interference, atol=1e-9)
        edge_depth = -margin
        d_edge = np.hypot(0.03 - pl.radius, edge_depth)  # sphere centre to the face's edge circle
        np.testing.assert_allclose(d_edge, 0.012 - cfg.interference, atol=1e-9)


def test_link_clearance_lowers_the_cap_off_the_distal_boxes():
    """``object.link_clearance``: a cap placed where a tripod finger's distal box (wider than its tip
    sphere on the Allegro) comes within the clearance is lowered until it clears."""
    from dextwist.sim.objects import link_clearance, place_clear_of_links

    cfg = sim_config("cap", object={"link_clearance": 0.001, "top_margin": 0.004}, hand={"fingertip": "urdf"})
    with SimScene("allegro_right", cfg) as scene:
        q = pinch_pose(scene.hand, side=0.04)
        scene.reset(q, np.eye(4))
        scene.step(24, q)
        obj = add_object(scene, cfg.object)  # the face 4 mm above the spheres: the boxes reach into it
        before, _ = link_clearance(scene, obj)
        obj = place_clear_of_links(scene, cfg.object, obj, obj.placement.T_world_object[:3, 2])
        after, _ = link_clearance(scene, obj)
        assert before < 0.001 <= after + 1e-4, (before, after)
        assert len(scene.objects) == 1
        np.testing.assert_allclose(obj.placement.tip_gaps, -cfg.object.interference, atol=2e-4)
    with pytest.raises(ConfigError, match="link_clearance"):
        ObjectConfig(link_clearance=0.05)


def test_a_noisy_recording_does_not_move_the_cap_between_grips():
    """tracking_noise, tuning seed 0 (244 frames: 1–4 mm keypoint noise, NaN bursts, glitches) in
    PyBullet with the ratchet: no grip is lost and the cap moves less than 3° in all while no grip is
    on. (Before the ratchet waited ``UNDOCK_TIME`` for the operator to leave the dock, one noisy frame
    let the first grip go: the arm followed the noisy wrist, the cap turned 150° in that pause and
    the next two grips missed it.)"""
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import grips, sim_metrics
    from dextwist.synth.families import FAMILIES

    r = run_sim(_ratchet(), FAMILIES["tracking_noise"].make(0), SimConfig(), progress=False)
    gs = grips(r)
    assert len(gs) >= 3 and not any(g.lost for g in gs)
    m = sim_metrics([r])
    assert m.idle_max_deg < 3.0, m.idle_max_deg
    assert m.rmse_deg < 8.0, m.rmse_deg


def test_a_hover_before_the_first_grip_does_not_place_the_cap():
    """regrasp_quick tuning seed 1 (left hand, 30 Hz): the operator's tripod pauses at 57 mm above
    the cap, which opens the gate, then closes onto a 30 mm grip while turning (the closing, not
    twist). That episode ends as a hover (restarted); the cap is placed by the grip after it, sized
    for the real grip (before: placed at the hover, 31 mm, pressed at 55 N, 27° of false turn), and
    the recording's turns follow the operator's within 10°."""
    from dextwist.sim.episode import run_sim
    from dextwist.sim.evaluation import grips, sim_metrics
    from dextwist.synth.families import FAMILIES

    rec = FAMILIES["regrasp_quick"].make(1)
    r = run_sim(_ratchet("allegro_left"), rec, SimConfig(), progress=False)
    restarted = np.flatnonzero(r["active"][:-1] & ~r["active"][1:])[0] + 1  # the hover's end
    assert r["object_frame"] > restarted and r["episode"][r["object_frame"]] == 2
    assert r["object_radius"] < 0.025, r["object_radius"]
    m = sim_metrics([r])
    assert m.peak_force_n < 30.0 and m.truth_rmse_deg < 10.0 and m.rmse_deg < 8.0, m
    assert len(grips(r)) == 5 and not any(g.lost for g in grips(r))


def test_the_gui_without_a_display_is_a_clear_error(monkeypatch):
    """Bullet's GUI ends the process when it finds no X server; asked for it without a display, the
    simulator says so instead."""
    import sys

    from dextwist.errors import SimError

    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is Linux's")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(SimError, match="needs a display"):
        connect(gui=True)
