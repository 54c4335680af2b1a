"""Numerics safe by construction (issue 19, part 2): the per-frame float helpers never raise on
degenerate or overflowing input (it is treated as missing), and the arm command is always rigid."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from dextwist import synth
from dextwist.arm_math import is_rigid, rotation_rows
from dextwist.geometry.elementwise import circumcentre_offset_one
from dextwist.geometry.tripod import tripod_shape
from dextwist.human.frame import HandFrame
from dextwist.intent.estimator import IntentEstimator
from dextwist.pipeline.arm import ArmCommander
from dextwist.pipeline.config import ArmConfig, load_config
from dextwist.pipeline.grip import rotate_pair_vectors
from dextwist.pipeline.retargeter import Retargeter

HUGE = (1e300, -1e300, 1e200, 1e155, 1e20, 5e-324)
TIPS = np.array([[0.02, 0.0, 0.05], [0.07, 0.01, 0.06], [0.07, -0.02, 0.06]])


@pytest.mark.parametrize(
    "axis", [(0, 0, 0), (np.nan, 0, 1), (np.inf, 0, 0), (1e300, 1e300, 0), (5e-324, 0, 0)]
)
@pytest.mark.parametrize("angle", [0.3, np.inf, np.nan])
def test_rotation_rows_never_raises_and_is_a_rotation(axis, angle):
    R = np.array(rotation_rows(axis, angle))
    assert np.isfinite(R).all()
    assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)


def test_rotation_rows_of_a_huge_axis_is_the_rotation_about_its_direction():
    R = np.array(rotation_rows((1e300, 0.0, 0.0), 0.5))
    assert np.allclose(R, rotation_rows((1.0, 0.0, 0.0), 0.5))
    assert rotation_rows(np.array([0.0, 0.0, 1.0]), 0.2) == rotation_rows((0.0, 0.0, 1.0), 0.2)


def test_rotate_pair_vectors_about_a_null_axis_keeps_them():
    u = np.array([[0.01, 0.02, 0.0], [0.0, 0.01, 0.03]])
    np.testing.assert_array_equal(rotate_pair_vectors(u, np.zeros(3), 0.3), u)


@pytest.mark.parametrize("big", HUGE)
def test_tripod_shape_of_absurd_tips_is_degenerate_not_an_error(big):
    for i in range(3):
        for c in range(3):
            rows = TIPS.tolist()
            rows[i][c] = big
            s = tripod_shape(rows)
            assert all(math.isfinite(x) for x in (*s.normal, *s.x_axis, *s.closure, s.area))
            assert math.isclose(math.hypot(*s.normal), 1.0) and (
                s.degenerate or math.isclose(math.hypot(*s.x_axis), 1.0)
            )
            if abs(big) > 1e100:  # its squares overflow
                assert s.degenerate


def test_circumcentre_of_overflowing_edges_is_none():
    assert circumcentre_offset_one((1e300, 0.0, 0.0), (0.0, 1e300, 0.0)) is None
    assert circumcentre_offset_one((np.nan, 0.0, 0.0), (0.0, 1.0, 0.0)) is None
    o = circumcentre_offset_one((0.02, 0.0, 0.0), (0.0, 0.02, 0.0))
    assert np.allclose(o, (0.01, 0.01, 0.0))


@pytest.mark.parametrize("big", HUGE)
def test_estimator_treats_overflowing_tips_as_missing(big):
    est = IntentEstimator()
    est.update(TIPS, 0.0)
    for i in range(3):
        P = TIPS.copy()
        P[i, 1] = big
        s = est.update(P, 0.033 * (i + 1))
        assert math.isfinite(s.theta_task)
        if abs(big) > 1e10:
            assert not s.valid


def _T(R, p=(0.1, 0.2, 0.3)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def test_arm_command_is_held_when_the_palm_pose_is_not_rigid():
    arm = ArmCommander(ArmConfig())
    good = _T(np.eye(3))
    np.testing.assert_array_equal(arm.command(good), good)  # a rigid pose passes bit for bit
    for bad in (
        _T(np.zeros((3, 3))),
        _T(np.diag([1.0, 1.0, -1.0])),
        _T(2 * np.eye(3)),
        _T(np.eye(3), (1e300,) * 3),
    ):
        np.testing.assert_array_equal(arm.command(bad), good)
    # a tracker's slightly non-orthonormal rotation is re-orthonormalised, not held
    c, s = math.cos(0.3), math.sin(0.3)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) + 1e-5
    T = arm.command(_T(R, (0.2, 0.2, 0.2)))
    assert is_rigid(T) and np.allclose(T[:3, :3], R, atol=1e-4)


def test_is_rigid():
    assert is_rigid(np.eye(4))
    assert not is_rigid(np.full((4, 4), np.nan))
    assert not is_rigid(_T(np.diag([1.0, 1.0, -1.0])))
    T = np.eye(4)
    T[3, 0] = 1.0
    assert not is_rigid(T)


@pytest.fixture(scope="module")
def twist_rec():
    return synth.make_twist_recording(1, n_grips=2)


def _rigid_in_limits(rt: Retargeter, res) -> None:
    assert np.isfinite(res.q).all() and np.isfinite(res.arm_cmd).all()
    assert (res.q >= rt.hand.q_lower).all() and (res.q <= rt.hand.q_upper).all()
    assert is_rigid(res.arm_cmd)


@pytest.mark.parametrize("config", ["allegro_right", "leap_right"])
def test_step_survives_absurd_keypoints_and_holds(twist_rec, config):
    """A huge, tiny or collapsed keypoint, any keypoint and coordinate, mid-grip: the frame is held
    (never an exception), and every command stays finite, in limits and rigid."""
    rt = Retargeter(load_config(config))
    L = twist_rec.layout
    frames = list(twist_rec)
    rng = np.random.default_rng(7)
    need, _ = rt.human_stage._needed(L)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for i, f in enumerate(frames):
            kp = f.keypoints.copy()
            if i % 3 == 1:
                j, c = rng.integers(L.n), rng.integers(4)
                kp[j, c if c < 3 else slice(None)] = HUGE[rng.integers(len(HUGE))]
            fr = HandFrame(kp, L, f.timestamp, f.hand, f.T_wrist_to_world, f.frame, f.confidence)
            res = rt.step(fr)
            _rigid_in_limits(rt, res)
            if i % 3 == 1 and np.abs(kp[need]).max() > 1e10:  # a keypoint the pipeline uses
                assert res.held


def test_a_batch_and_its_frames_agree_on_absurd_keypoints(twist_rec):
    rt = Retargeter(load_config("allegro_right"))
    kp = twist_rec.keypoints[:6].copy()
    L = twist_rec.layout
    kp[0, L.middle_knuckle, 0] = 1e300
    kp[1, L.tips["thumb"], 2] = 1e155
    kp[2] *= 1e5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        batch = rt.human_stage.convert(kp, L, "right")
        for k in range(len(kp)):
            one = rt.human_stage.convert_one(kp[k], L, "right")
            assert bool(one.usable[0]) == bool(batch.usable[k])
    assert not batch.usable[:3].any() and batch.usable[3:].all()


def test_a_fuzzed_stream_gives_typed_errors_or_safe_commands(twist_rec):
    """400 frames of :func:`dextwist.synth.fuzz.fuzz_frames` (what benchmarks/fuzz_frames.py runs 10^4
    of per backend): every frame is refused with a typed error or gives a finite, in-limit, rigid
    command, and the stream still grips."""
    from dextwist.errors import DexTwistError
    from dextwist.synth.fuzz import FAULTS, fuzz_frames

    rt = Retargeter(load_config("allegro_right"))
    seen, active = set(), 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for fault, args in fuzz_frames(twist_rec, 400, seed=3):
            seen.add(fault)
            try:
                res = rt.step(HandFrame(**args))
            except DexTwistError:
                continue
            _rigid_in_limits(rt, res)
            active += bool(res.intent.active)
    assert active > 50 and len(seen & set(FAULTS)) >= 8
