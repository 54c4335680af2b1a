"""End-to-end behaviour on generated twist recordings with known truth: DexTwist turns the robot tripod
by the operator's twist with the grip held, for every backend and both bundled hand types."""

import numpy as np
import pytest
from conftest import SOLVERS

from dextwist import synth
from dextwist.evaluation import Method, evaluate, standard_methods
from dextwist.pipeline.config import SolverConfig


@pytest.fixture(scope="module")
def recordings():
    return synth.standard_suite("twist", n=3, seed=11)


@pytest.fixture(scope="module")
def gestures():
    return synth.standard_suite("gesture", n=2, seed=11)


@pytest.mark.parametrize("solver", SOLVERS)
def test_dextwist_tracks_the_twist_with_the_grip_held(recordings, solver):
    (_, vec, _), (_, dt, _) = evaluate(standard_methods("default", (solver,)), recordings)
    assert dt.active_frames > 200 and dt.episodes >= 9
    assert dt.rmse_deg < 6.0 and dt.axis_dev_deg < 2.0, dt
    # no sliding: the grip holds within 3 mm; the paper's gradient descent (fd, five iterations of a
    # badly conditioned problem) holds it less tightly, but still far better than the baseline
    hold = 5.0 if solver == "fd" else 3.0
    assert dt.closure_mm < hold and dt.drift_mm < hold, dt
    assert dt.closure_mm < vec.closure_mm and dt.drift_mm < vec.drift_mm
    assert dt.rmse_deg < vec.rmse_deg and dt.axis_dev_deg < vec.axis_dev_deg
    assert dt.rho > 0.99


def test_intent_recovers_the_object_angle(recordings):
    ((_, m, _),) = evaluate([Method("v", "default", {"mode": "vector"})], recordings)
    assert m.intent_rmse_deg < 4.0


def test_gestures_never_activate(gestures):
    ((_, _, false_frames),) = evaluate([Method("v", "default", {"mode": "vector"})], gestures)
    assert false_frames == 0


def test_leap_hand_meets_the_same_targets(recordings):
    methods = [
        Method("vector", "leap_right", {"mode": "vector"}),
        Method("dextwist", "leap_right", {"solver": SolverConfig("gn_qp")}),
    ]
    (_, vec, _), (_, dt, _) = evaluate(methods, recordings)
    assert dt.rmse_deg < 6.0 and dt.axis_dev_deg < 2.0, dt
    assert dt.closure_mm < 3.0 and dt.drift_mm < 3.0
    assert dt.rmse_deg < vec.rmse_deg


def test_paper_mode_is_worse_than_the_levers(recordings):
    """The paper's configuration (no pinch terms, no grip levers) cannot hold a closed grip and turn:
    the design's §3.11 measurement, reproduced."""
    (_, paper, _), (_, best, _) = evaluate([Method("paper", "paper"), Method("best", "default")], recordings)
    assert best.rmse_deg < 0.5 * paper.rmse_deg
    assert np.isfinite(paper.rmse_deg)
