"""The safety stage's arm limits (dextwist.pipeline.safety, command.arm_speed / arm_rate)."""

import numpy as np
import pytest
from _helpers import REAL_RECORDING, shared_data

import dextwist
from dextwist.evaluation import apply_changes
from dextwist.geometry.se3 import limited_step
from dextwist.geometry.so3 import exp3, log3
from dextwist.human import HandFrame
from dextwist.recording import load_recording


def _angle(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.linalg.norm(log3(A[:3, :3].T @ B[:3, :3])))


def test_a_limited_step_goes_along_the_way_by_at_most_its_limits():
    A = np.eye(4)
    B = np.eye(4)
    B[:3, :3] = exp3(np.array([0.0, 0.0, 1.2]))
    B[:3, 3] = [0.3, 0.4, 0.0]
    T = limited_step(A, B, 0.1, 0.3)
    assert np.allclose(T[:3, 3], [0.06, 0.08, 0.0]) and _angle(A, T) == pytest.approx(0.3)
    assert np.allclose(log3(T[:3, :3]), [0.0, 0.0, 0.3])  # about the geodesic's axis
    assert limited_step(A, B, 1.0, 2.0) is B  # within both
    assert limited_step(A, B, 0.0, 0.0) is B  # 0: off
    T = limited_step(A, B, 0.0, 0.3)
    assert np.allclose(T[:3, 3], B[:3, 3]) and _angle(A, T) == pytest.approx(0.3)


def _stream(cfg, jump: np.ndarray, n: int = 40, rate: float = 30.0) -> np.ndarray:
    """Arm commands (n, 4, 4) of a still hand whose wrist pose jumps by ``jump`` (4, 4) at frame 10."""
    rt = dextwist.Retargeter(cfg)
    kp = load_recording(shared_data(REAL_RECORDING)).keypoints[0]
    out = []
    for k in range(n):
        T = jump if k >= 10 else np.eye(4)
        out.append(rt.step(HandFrame(kp, "mano21", k / rate, T_wrist_to_world=T, frame="wrist")).arm_cmd)
    return np.array(out)


@pytest.mark.parametrize("rate", [30.0, 90.0])
def test_the_arm_command_moves_no_faster_than_its_limits_and_catches_up(rate):
    """A wrist pose that jumps 30 cm and 90° in one frame (a glitch that stays, a pose estimate that
    flips, a foreign hand's grip onset: the Inspire's arm jumped 118 mm and 56°) reaches the arm
    spread over frames at ``command.arm_speed`` and ``arm_rate``, then exactly."""
    cfg = dextwist.load_config("default")
    c = cfg.command
    jump = np.eye(4)
    jump[:3, :3] = exp3(np.array([0.0, np.pi / 2, 0.0]))
    jump[:3, 3] = [0.3, 0.0, 0.0]
    A = _stream(cfg, jump, rate=rate)
    dt = 1.0 / rate
    steps = np.linalg.norm(np.diff(A[:, :3, 3], axis=0), axis=1)
    turns = np.array([_angle(A[k], A[k + 1]) for k in range(len(A) - 1)])
    assert steps.max() <= c.arm_speed * dt + 1e-9 and turns.max() <= c.arm_rate * dt + 1e-9
    assert steps.max() > 0.9 * c.arm_speed * dt  # it did bind
    free = _stream(apply_changes(cfg, {"command": {"arm_speed": 0.0, "arm_rate": 0.0}}), jump, rate=rate)
    assert np.allclose(A[-1], free[-1], atol=1e-9)  # caught up with where it goes unlimited
    f_steps = np.linalg.norm(np.diff(free[:, :3, 3], axis=0), axis=1)
    assert f_steps.max() > 0.2  # (and unlimited it jumps in one frame)
