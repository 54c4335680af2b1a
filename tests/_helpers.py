"""Helpers shared by the tests (import as ``from _helpers import ...``)."""

from __future__ import annotations

import numpy as np

from dextwist.robot import RobotHand


def random_q(hand: RobotHand, rng: np.random.Generator, margin: float = 0.1) -> np.ndarray:
    """A random configuration inside the joint limits (away from them by ``margin`` of the range)."""
    lo, hi = hand.q_lower, hand.q_upper
    span = hi - lo
    return lo + span * (margin + (1 - 2 * margin) * rng.random(hand.n))


def grip_q(hand: RobotHand) -> np.ndarray:
    """A configuration with a closed, non-degenerate tripod on the Allegro-like hands."""
    q = hand.neutral()
    for role, vals in {
        "thumb": (1.2, 0.6, 0.5, 0.5),
        "index": (0.0, 0.9, 0.6, 0.4),
        "middle": (0.0, 0.9, 0.6, 0.4),
    }.items():
        idx = hand.finger_joints([role])
        q[idx] = np.clip(vals, hand.q_lower[idx], hand.q_upper[idx])
    return q


def twist_problem(hand: RobotHand, rng: np.random.Generator, bound: float, step: float, key: str):
    """A tripod twist problem on ``hand``: latched at :func:`grip_q`, a random target in ±0.3 rad, the
    tripod joints' steps within ±``bound`` (rad) and their joint limits, ``step_max`` = ``step``."""
    from dextwist.objectives import TwistObjective
    from dextwist.objectives.base import build_problem

    idx = hand.finger_joints(["thumb", "index", "middle"])
    obj = TwistObjective(hand, idx)
    q0 = grip_q(hand)
    obj.latch(q0)
    obj.set_target(rng.uniform(-0.3, 0.3), q0)
    lo = np.maximum(hand.q_lower[idx] - q0[idx], -bound)
    hi = np.minimum(hand.q_upper[idx] - q0[idx], bound)
    return build_problem(obj, x0=np.zeros(len(idx)), lower=lo, upper=hi, step_max=step, key=key)


def fd_jacobian(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of f at x."""
    f0 = np.asarray(f(x))
    J = np.empty((f0.size, x.size))
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = eps
        J[:, i] = (np.asarray(f(x + e)).ravel() - np.asarray(f(x - e)).ravel()) / (2 * eps)
    return J


def shared_data(name: str):
    """Path of a file in ../shared/data beside the repository (or $DEXTWIST_SHARED/data)."""
    import os
    from pathlib import Path

    root = Path(os.environ.get("DEXTWIST_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    return root / "data" / name


REAL_RECORDING = "mediapipe_right_hand_621.npz"
