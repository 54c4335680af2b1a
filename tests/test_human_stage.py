"""The human stage: one frame alone (live) and inside its recording (offline) give the same inputs, bit
for bit, and those inputs are the palm-frame quantities the pipeline defines."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist import synth
from dextwist.evaluation.runner import run_recording
from dextwist.geometry.elementwise import matmul
from dextwist.human.layouts import get_layout
from dextwist.human.palm import operator_frame, palm_frame
from dextwist.pipeline.config import load_config
from dextwist.pipeline.retargeter import Retargeter


@pytest.fixture(scope="module")
def rt() -> Retargeter:
    return Retargeter(load_config("allegro_right"))


@pytest.fixture(scope="module")
def rec():
    return synth.make_twist_recording(3, n_grips=1)


def _frames(rng: np.random.Generator, rec, n: int = 40) -> np.ndarray:
    """Frames of a recording, perturbed, with broken ones: NaN keypoints, a collapsed palm, huge values."""
    kp = rec.keypoints[rng.integers(0, len(rec), n)].copy()
    kp += rng.normal(0.0, 0.01, kp.shape)
    L = rec.layout
    kp[0, L.tips["thumb"]] = np.nan  # a missing tip
    kp[1, [L.index_knuckle, L.little_knuckle]] = kp[1, L.wrist]  # a collapsed palm
    kp[2] *= 1e150  # absurd scale
    kp[3, L.middle_knuckle] = kp[3, L.wrist] + 1e-12  # a nearly degenerate operator frame
    return kp


def _same(a, b) -> bool:
    return all(np.array_equal(x, y, equal_nan=True) and x.shape == y.shape for x, y in zip(a, b))


@pytest.mark.parametrize("hand", ["right", "left"])
@pytest.mark.parametrize("frame", ["world", "wrist"])
def test_one_frame_alone_equals_it_inside_a_batch(rt, rec, rng, hand, frame):
    kp = _frames(rng, rec)
    T = len(kp)
    wrist = np.tile(np.eye(4), (T, 1, 1))
    wrist[:, :3, 3] = rng.normal(0.0, 0.3, (T, 3))
    wrist[:, :3, :3] = np.linalg.qr(rng.normal(size=(T, 3, 3)))[0]
    conf = rng.uniform(0.0, 1.0, kp.shape[:2])
    for c in (None, conf):
        for Tw in (None, wrist) if frame == "wrist" else (None,):
            batch = rt.human_stage.convert(
                kp, rec.layout, hand, frame=frame, T_wrist_to_world=Tw, confidence=c
            )
            for k in range(T):
                one = rt.human_stage.convert_one(
                    kp[k],
                    rec.layout,
                    hand,
                    frame=frame,
                    T_wrist_to_world=None if Tw is None else Tw[k],
                    confidence=None if c is None else c[k],
                )
                row = type(batch)(*(x[k : k + 1] for x in batch))
                assert _same(one, row), f"frame {k} ({hand}, {frame}, confidence {c is not None})"
    assert not batch.usable[0] and not batch.usable[1]


def test_inputs_are_the_pipeline_quantities(rt, rec):
    inp = rt.prepare(rec)
    L, d = rec.layout, rt.desc
    for k in (0, len(rec) // 2, len(rec) - 1):
        kp = rec.keypoints[k]
        T_P = palm_frame(kp, L, rec.hand)
        T_O = operator_frame(kp, L, rec.hand)
        tips = np.array([kp[L.tips[r]] for r in ("thumb", "index", "middle")])
        np.testing.assert_allclose(inp.tips_in_palm[k], (tips - T_P[:3, 3]) @ T_P[:3, :3], atol=1e-15)
        R_o2p = T_O[:3, :3] @ d.R_operator_to_palm.T
        P_vec = np.array([kp[L.tips[r]] for r in d.vector_fingers])
        np.testing.assert_allclose(
            inp.v_target[k], d.vector_scaling * (P_vec - kp[L.wrist]) @ R_o2p, atol=1e-15
        )
        e = inp.tips_in_palm[k]
        np.testing.assert_allclose(
            inp.tip_distances[k], np.linalg.norm(e[[0, 0, 1]] - e[[1, 2, 2]], axis=1), atol=1e-15
        )
        n = inp.n_tripod_in_robot[k]
        assert abs(np.linalg.norm(n) - 1.0) < 1e-12 and n @ d.palm_normal >= 0
        np.testing.assert_allclose(inp.palm_length[k], np.linalg.norm(kp[L.middle_knuckle] - kp[L.wrist]))
    assert inp.usable.all()


def test_matmul_sums_in_index_order():
    rng = np.random.default_rng(0)
    A, B = rng.normal(size=(5, 3, 3)), rng.normal(size=(5, 3, 4))
    np.testing.assert_allclose(matmul(A, B), A @ B, atol=1e-14)
    # the batch size does not change a single bit
    assert np.array_equal(matmul(A, B)[2:3], matmul(A[2:3], B[2:3]))


def test_live_steps_equal_the_offline_run(rt, rec):
    offline = run_recording(rt, rec)
    rt.reset()
    live = np.array([rt.step(f).q for f in rec])
    assert np.array_equal(live, offline["q"])


def test_layouts_without_a_needed_keypoint_are_unusable(rt):
    L = get_layout("mano21")
    kp = np.full((1, L.n, 3), np.nan)
    inp = rt.human_stage.convert(kp, L, "right")
    assert not inp.usable[0]
