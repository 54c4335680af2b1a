"""The pipeline, for every registered backend: robust on any input, and it tracks the twist."""

import numpy as np
import pytest
from _helpers import REAL_RECORDING, shared_data
from conftest import SOLVERS

import dextwist
from dextwist.evaluation.runner import run_recording
from dextwist.human import HandFrame
from dextwist.pipeline.config import SolverConfig
from dextwist.recording import load_recording


def _rt(solver, mode="dextwist", refine="warm", robot="allegro_right"):
    from dextwist.evaluation import apply_changes

    cfg = apply_changes(
        dextwist.load_config(robot),
        {"mode": mode, "solver": SolverConfig(solver), "twist": {"refine": refine}},
    )
    return dextwist.Retargeter(cfg)


def _garbage_frames(rng, n=60):
    rec = load_recording(shared_data(REAL_RECORDING))
    frames = []
    for k in range(n):
        kp = rec.keypoints[100 + k].copy()
        kind = k % 6
        if kind == 1:
            kp[:] = np.nan
        elif kind == 2:
            kp[[4, 8, 12]] = kp[0]  # tips on the wrist: degenerate everything
        elif kind == 3:
            kp += rng.normal(scale=0.2, size=kp.shape)  # wild glitch
        elif kind == 4:
            kp[:] = 0.0  # all keypoints coincide
        elif kind == 5:
            kp *= 1e3  # absurd scale
        frames.append(HandFrame(kp, "mano21", k / 30.0, hand="right", frame="wrist"))
    return frames


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("mode", ["vector", "dextwist"])
def test_any_input_gives_finite_commands_within_limits(solver, mode):
    rt = _rt(solver, mode)
    rng = np.random.default_rng(0)
    for f in _garbage_frames(rng):
        out = rt.step(f)
        assert np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.arm_cmd))
        assert np.all(out.q >= rt.hand.q_lower) and np.all(out.q <= rt.hand.q_upper)
        if not np.all(np.isfinite(f.keypoints)):
            assert out.held


def test_missing_frames_hold_the_last_command():
    rt = _rt("gn_qp")
    rec = load_recording(shared_data(REAL_RECORDING))
    out = rt.step(rec[10])
    kp = rec.keypoints[11].copy()
    kp[8] = np.nan  # index tip lost
    held = rt.step(HandFrame(kp, "mano21", rec.timestamps[11], frame="wrist"))
    assert held.held and np.array_equal(held.q, out.q)
    conf = np.ones(21)
    conf[4] = 0.0  # thumb tip not seen (a tracker's 0)
    held2 = rt.step(
        HandFrame(rec.keypoints[12], "mano21", rec.timestamps[12], frame="wrist", confidence=conf)
    )
    assert held2.held
    conf[4] = 0.05  # a low confidence is still a measurement (docs/intent.md): not held
    assert not rt.step(
        HandFrame(rec.keypoints[13], "mano21", rec.timestamps[13], frame="wrist", confidence=conf)
    ).held


def test_a_frame_whose_time_does_not_advance_is_held():
    """A live stream that repeats a sample, or sends one out of order, holds the last command and says
    so (it used to run the frame with dt = 0: q frozen, but ``held`` false)."""
    rt = _rt("gn_qp")
    rec = load_recording(shared_data(REAL_RECORDING))
    out = rt.step(rec[10])
    for t in (rec.timestamps[10], rec.timestamps[9]):  # repeated, earlier
        again = rt.step(HandFrame(rec.keypoints[11], "mano21", t, frame="wrist"))
        assert again.held and np.array_equal(again.q, out.q)
    assert not rt.step(rec[11]).held  # the stream goes on


@pytest.mark.parametrize("solver", SOLVERS)
def test_real_recording_runs_for_every_backend(solver):
    rec = load_recording(shared_data(REAL_RECORDING))
    res = run_recording(_rt(solver), rec)
    assert np.all(np.isfinite(res["q"]))
    assert res["q"].shape == (621, 16) and len(res["joint_names"]) == 16


def test_restart_and_warm_modes_both_run():
    rec = load_recording(shared_data(REAL_RECORDING))
    for refine in ("restart", "warm"):
        res = run_recording(_rt("gn_qp", refine=refine), rec)
        assert str(res["refine"]) == refine and np.all(np.isfinite(res["q"]))


def test_arm_command_scales_translation_from_the_first_frame():
    from dextwist.evaluation import apply_changes

    cfg = apply_changes(dextwist.load_config("default"), {"arm": {"translation_scale": 2.0}})
    rt = dextwist.Retargeter(cfg)
    rec = load_recording(shared_data(REAL_RECORDING))
    T = np.eye(4)
    f0 = HandFrame(rec.keypoints[0], "mano21", 0.0, T_wrist_to_world=T, frame="wrist")
    T1 = np.eye(4)
    T1[:3, 3] = [0.1, 0.0, 0.0]
    f1 = HandFrame(rec.keypoints[0], "mano21", 1.0, T_wrist_to_world=T1, frame="wrist")  # (within arm_speed)
    a0 = rt.step(f0).arm_cmd
    a1 = rt.step(f1).arm_cmd
    assert np.allclose(a1[:3, 3] - a0[:3, 3], [0.2, 0.0, 0.0])
    assert np.allclose(a1[:3, :3], a0[:3, :3])


def test_a_hand_from_outside_the_package_runs_the_pipeline(tmp_path):
    import shutil

    from dextwist import synth
    from dextwist.robots import robot_dir

    shutil.copytree(robot_dir("leap_right"), tmp_path / "myhand")
    toml = tmp_path / "myhand" / "hand.toml"
    toml.write_text(toml.read_text().replace('name = "leap_right"', 'name = "myhand"'))
    rt = dextwist.Retargeter.from_config("default", robot=str(toml))
    res = run_recording(rt, synth.make_twist_recording(1, n_grips=2))
    assert str(res["robot"]) == "myhand" and res["active"].any()
    assert np.all(np.isfinite(res["q"]))


def test_release_fades_the_correction_instead_of_dropping_it():
    from dextwist import synth
    from dextwist.evaluation import apply_changes

    rt = dextwist.Retargeter(apply_changes(_rt("gn_qp").config, {"twist": {"grip": {"retreat": 0.0}}}))
    res = run_recording(rt, synth.make_twist_recording(2, n_grips=2))
    a = res["active"]
    ends = np.flatnonzero(a[:-1] & ~a[1:])
    idx = rt.tripod_idx
    corr = res["q"][:, idx] - res["q_vector"][:, idx]  # the refinement's correction
    jumps = [np.abs(corr[t + 1] - corr[t]).max() for t in ends]
    assert np.abs(corr[ends[0] + 1]).max() > 1e-3  # still partly applied right after the release
    assert max(jumps) < 0.5 * max(np.abs(corr[t]).max() for t in ends)  # and it does not vanish at once


def test_circumcentre_is_equidistant():
    from dextwist.pipeline.grip import circumcentre

    P = np.random.default_rng(3).normal(size=(3, 3))
    c = circumcentre(P)
    d = np.linalg.norm(P - c, axis=1)
    assert np.allclose(d, d[0])
    assert abs((c - P[0]) @ np.cross(P[1] - P[0], P[2] - P[0])) < 1e-12  # in the plane


def test_circumcentre_about_an_axis_is_equidistant_from_the_line():
    """The grip's screw line: along the latched axis, at the same distance from all three tips, even
    when the tips' own plane is tilted to the axis (their 3D circumcentre is then off that line)."""
    from dextwist.pipeline.grip import circumcentre, circumcentre_about

    rng = np.random.default_rng(4)
    P = rng.normal(size=(3, 3)) * 0.02
    a = np.array([0.3, -0.2, 0.93])
    a /= np.linalg.norm(a)
    c = circumcentre_about(P, a)
    rel = P - c
    d = np.linalg.norm(rel - np.outer(rel @ a, a), axis=1)
    assert np.allclose(d, d[0], atol=1e-12)
    c3 = circumcentre(P)  # in the tips' plane: its line along a is not equidistant
    rel3 = P - c3
    d3 = np.linalg.norm(rel3 - np.outer(rel3 @ a, a), axis=1)
    assert np.ptp(d3) > 1e-4
    n = np.cross(P[1] - P[0], P[2] - P[0])  # about the plane's own normal the two agree
    assert np.allclose(circumcentre_about(P, n), c3, atol=1e-12)


def test_centroid_offset_is_the_float_twin_of_the_circumcentre():
    from dextwist.geometry.elementwise import circumradius
    from dextwist.pipeline.grip import centroid_offset, circumcentre

    P = np.random.default_rng(5).normal(size=(3, 3)) * 0.02
    pairs = np.array([P[1] - P[0], P[2] - P[0], P[2] - P[1]])
    assert np.allclose(centroid_offset(pairs), P.mean(axis=0) - circumcentre(P), atol=1e-15)
    assert np.isclose(circumradius(P), np.linalg.norm(P[0] - circumcentre(P)))
    flat = np.array([[0.0, 0, 0], [0.01, 0, 0], [0.02, 0, 0]])
    assert np.array_equal(centroid_offset(flat[1:] - flat[0]), np.zeros(3))
    assert np.isnan(circumradius(flat)) and np.isnan(circumcentre(flat)).all()


def test_rotations_about_a_line_and_of_pair_vectors():
    from dextwist.geometry.se3 import (
        T_rotation_about_line,
        rotate_pair_vectors,
        rotation_about,
        then_rotate_about_line,
    )
    from dextwist.pipeline.grip import GripMemory

    rng = np.random.default_rng(4)
    a = rng.normal(size=3)
    a /= np.linalg.norm(a)
    o, angle = rng.normal(size=3) * 0.1, 0.7
    M = T_rotation_about_line(a, o, angle)
    R = rotation_about(a, angle)
    assert np.allclose(M[:3, :3], R) and np.array_equal(M[3], [0, 0, 0, 1])
    assert np.allclose(M[:3, :3] @ (o + 0.3 * a) + M[:3, 3], o + 0.3 * a)  # the line stays put
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotation_about(rng.normal(size=3), 1.1), rng.normal(size=3)
    assert np.allclose(then_rotate_about_line(T, a, o, angle), T @ M, atol=1e-15)
    u = rng.normal(size=(3, 3))
    assert np.allclose(rotate_pair_vectors(u, a, angle), u @ R.T, atol=1e-15)
    assert rotate_pair_vectors(u, a, 0.0) is u
    # the grip memory's axis and point seen from a moved palm: the same line in the base frame
    mem = GripMemory(a, o, 0.02, T)
    T2 = then_rotate_about_line(T, rng.normal(size=3), rng.normal(size=3) * 0.1, -0.4)
    a2, o2 = mem.in_palm(T2)
    assert np.allclose(T2[:3, :3] @ a2, T[:3, :3] @ a)
    assert np.allclose(T2[:3, :3] @ o2 + T2[:3, 3], T[:3, :3] @ o + T[:3, 3])


def _grip_axis_distance(rt, q, mem):
    """Distance (m) of each commanded tripod tip from the remembered grip axis (robot palm frame)."""
    from dextwist.geometry.tripod import TRIPOD_ROLES

    a, o = mem.in_palm(rt.T_base_palm)
    v = rt.hand.tips_in_palm(q, TRIPOD_ROLES) - o
    return np.linalg.norm(v - np.outer(v @ a, a), axis=1)


def test_release_retreat_moves_the_tips_away_from_the_grip_axis():
    from dextwist import synth
    from dextwist.evaluation import apply_changes

    rec = synth.make_twist_recording(2, n_grips=2)
    frames = list(rec)
    for retreat in (0.02, 0.0):
        cfg = apply_changes(
            _rt("gn_qp").config,
            {"twist": {"grip": {"retreat": retreat, "clear_margin": 0.0, "place_weight": 0.0}}},
        )
        rt = dextwist.Retargeter(cfg)
        rs = [rt.step(f) for f in frames]
        active = np.array([r.intent.active for r in rs])
        end = int(np.flatnonzero(active[:-1] & ~active[1:])[0])  # the first grip's last frame
        n = round(cfg.twist.grip.retreat_time * rec.rate)
        rt2 = dextwist.Retargeter(cfg)  # replay up to the retreat's end, to read the grip memory
        for f in frames[: end + 1 + n]:
            r = rt2.step(f)
        mem = rt2.levers.memory
        rise = _grip_axis_distance(rt2, r.q, mem) - _grip_axis_distance(rt2, rs[end].q, mem)
        if retreat > 0:
            # every tip has moved out of the grip's circle by about the retreat (the IK reaches it)
            assert np.all(rise > 0.6 * retreat), rise
        else:
            assert not np.all(rise > 0.6 * 0.02)


def test_vector_stage_resumes_from_the_retreat_pose():
    """With ``resume_from_retreat`` the vector stage's next solve after a grip starts (warm start and
    smoothing anchor) from the retreat pose on the tripod joints and from the grip's last command
    elsewhere;
    without it, from its own pose beside the grip."""
    from dextwist import synth
    from dextwist.evaluation import apply_changes

    rec = synth.make_twist_recording(2, n_grips=2)
    for resume in (True, False):
        cfg = apply_changes(_rt("gn_qp").config, {"twist": {"fingers": {"resume_from_retreat": resume}}})
        rt = dextwist.Retargeter(cfg)
        for f in rec:
            was_latched, q_grip = rt.grip is not None, rt.safety.last.copy()
            r = rt.step(f)
            if was_latched and rt.grip is None:  # the grip ended in this frame
                break
        start = rt.vector.q_start
        if resume:
            assert np.array_equal(start[rt.tripod_idx], rt.strategy.retreat.q_to)
            others = np.setdiff1d(np.arange(rt.hand.n), rt.tripod_idx)
            assert np.array_equal(start[others], q_grip[others])  # the grip's last command
        else:
            assert np.array_equal(start, r.q_vector)
            assert not np.allclose(start[rt.tripod_idx], rt.strategy.retreat.q_to, atol=1e-3)


@pytest.mark.parametrize("key", ["fingers.resume_from_retreat", "fingers.arm_assist", "grip.clear_hold"])
def test_grip_switches_must_be_bools(key):
    from dextwist.errors import ConfigError
    from dextwist.pipeline.grip import FingersConfig, GripConfig

    section, name = key.split(".")
    cls = FingersConfig if section == "fingers" else GripConfig
    with pytest.raises(ConfigError, match=key):
        cls(**{name: 1})


def test_clear_hold_keeps_the_clearance_until_the_pinch_is_full():
    """With ``clear_hold`` the clearance weight stays full while the pinch weight ramps up on the
    re-approach and fades only once it is full; without it, it fades as the pinch weight grows."""
    from dextwist import synth
    from dextwist.evaluation import apply_changes

    rec = synth.make_twist_recording(2, n_grips=2)
    for hold in (True, False):
        cfg = apply_changes(_rt("gn_qp").config, {"twist": {"grip": {"clear_hold": hold}}})
        rt = dextwist.Retargeter(cfg)
        full = cfg.twist.grip.clear_weight
        seen_ramp = False
        ended = False
        for f in rec:
            was_latched = rt.grip is not None
            rt.step(f)
            ended = ended or (was_latched and rt.grip is None)
            w_pinch = rt.pinch.weight
            if ended and rt.pinch.engaged and 0.0 < w_pinch < cfg.vector.pinch.weight:
                seen_ramp = True  # the operator closes again, the pinch weight is ramping up
                if hold:
                    assert rt.levers.w_clear == pytest.approx(full)
                else:
                    assert rt.levers.w_clear < full
            if ended and rt.grip is not None:
                break
        assert seen_ramp


def test_regrasp_place_closes_about_the_last_grip_axis():
    """With the place term, the vector stage's tripod at the second grip's activation is closer to the
    first grip's axis than without it."""
    from dextwist import synth
    from dextwist.evaluation import apply_changes
    from dextwist.geometry.tripod import TRIPOD_ROLES
    from dextwist.pipeline.grip import circumcentre

    rec = synth.make_twist_recording(5, n_grips=3, direction="negative")
    frames = list(rec)
    offsets = {}
    for w in (30.0, 0.0):
        cfg = apply_changes(_rt("gn_qp").config, {"twist": {"grip": {"place_weight": w}}})
        rt = dextwist.Retargeter(cfg)
        errs = []
        for k in range(len(rec)):
            mem_before = rt.levers.memory
            r = rt.step(frames[k])
            if r.intent.activated and mem_before is not None:
                a, o = mem_before.in_palm(rt.T_base_palm)
                c = circumcentre(rt.hand.tips_in_palm(r.q_vector, TRIPOD_ROLES))
                v = c - o
                errs.append(float(np.linalg.norm(v - (v @ a) * a)))
        offsets[w] = np.mean(errs)
    assert offsets[30.0] < 0.7 * offsets[0.0], offsets


@pytest.mark.parametrize("solver", SOLVERS)
def test_warm_up_leaves_no_trace(solver):
    """warm_up() solves both stages once (so compiled backends load before a live stream), then resets:
    the next recording gives exactly what a fresh retargeter gives."""
    from dextwist import synth

    rec = synth.make_twist_recording(4, n_grips=1)
    fresh = run_recording(_rt(solver), rec)
    rt = _rt(solver)
    rt.warm_up()
    warmed = run_recording(rt, rec, reset=False)
    assert np.array_equal(warmed["q"], fresh["q"])
    assert np.array_equal(warmed["theta_robot"], fresh["theta_robot"])


def test_step_refuses_what_is_not_a_hand_frame():
    import numpy as np

    from dextwist.errors import InputError
    from dextwist.pipeline.config import load_config
    from dextwist.pipeline.retargeter import Retargeter

    rt = Retargeter(load_config("default"))
    for bad in (np.zeros((21, 3)), None):
        with pytest.raises(InputError, match="HandFrame"):
            rt.step(bad)


@pytest.mark.parametrize("strategy", ["fingers", "ratchet"])
def test_a_hover_before_the_first_grip_adds_no_turn(strategy):
    """regrasp_quick tuning seed 1 (left, 30 Hz): a pre-grasp pause opens the gate, and the tripod
    then closes onto the rim turning by ~23° (not twist). That episode ends as restarted: θ_task goes
    back, the robot's turn of it is not carried, and over the recording θ_task and θ_robot end within
    8° of the operator's true twist (with ``restart_on_close`` off: 14–16° off)."""
    from dextwist.evaluation import apply_changes
    from dextwist.synth.families import FAMILIES

    rec = FAMILIES["regrasp_quick"].make(1)
    truth = np.asarray(rec.truth["truth_theta_world"])
    for restart in (True, False):
        cfg = apply_changes(
            dextwist.load_config("default").replace(robot="allegro_left"),
            {"twist": {"grip": {"strategy": strategy}}, "intent": {"gate": {"restart_on_close": restart}}},
        )
        r = run_recording(dextwist.Retargeter(cfg), rec)
        turned = {k: r[k][-1] - r[k][0] for k in ("theta_task", "theta_robot")}
        err = [abs(np.degrees(v - (truth[-1] - truth[0]))) for v in turned.values()]
        assert int(np.sum(r["restarted"])) == (1 if restart else 0)  # one hover, in the results too
        if restart:
            assert max(err) < 8.0, err
        else:
            assert min(err) > 12.0, err
