"""The two solving stages of the pipeline: the vector stage (§3.8, every frame) and the twist
refinement (§3.9, the fingers strategy's grips). Each owns its objective, its solver backend and its
warm start; joints in rad, in the hand's ``joint_names`` order."""

from __future__ import annotations

import numpy as np

from dextwist.objectives.base import build_problem
from dextwist.objectives.twist import TwistObjective
from dextwist.objectives.vector import VectorObjective
from dextwist.pipeline.config import SolverConfig, TwistConfig, VectorConfig
from dextwist.pipeline.pinch import TRIPOD_PAIRS
from dextwist.robot.model import RobotHand
from dextwist.solvers import make_solver


class VectorStage:
    """The nominal configuration from the operator's tip vectors (and pinch, re-grasp terms).

    Attributes:
        objective: the vector objective (targets set per frame).
        q_start: (n,) the last solution: the next solve's warm start and smoothing anchor.
        q: (n,) the low-passed configuration handed on (``q_start`` when the filter is off).
    """

    def __init__(self, hand: RobotHand, config: VectorConfig, key: str) -> None:
        self.hand, self.config, self._key = hand, config, key + "vector"
        fingers = hand.desc.vector_fingers
        pairs = TRIPOD_PAIRS if config.pinch.enabled else ()
        pairs = tuple(p for p in pairs if p[0] in fingers and p[1] in fingers)
        self.objective = VectorObjective(hand, fingers, config.huber_delta, config.beta, pinch_pairs=pairs)
        self.solver = make_solver(config.solver.name, **config.solver.options)
        self.reset()

    def reset(self) -> None:
        self.solver.reset()
        self.q_start = self.hand.neutral()
        self.q = self.hand.neutral()

    def solve(self, v_target: np.ndarray, pinch_target: np.ndarray, pinch_weight: float) -> float:
        """Solve one frame: targets (V, 3) and pinch targets (K, 3) in the robot palm frame (m), the
        pinch weight (per m²). Returns the final cost."""
        cfg, obj = self.config, self.objective
        obj.set_target(v_target, self.q_start, pinch_target, pinch_weight)
        prob = build_problem(obj, self.q_start, self.hand.q_lower, self.hand.q_upper, cfg.step_max, self._key)
        res = self.solver.solve(prob)
        if res.usable:  # (a FAILED status or a non-finite x: the last solution stays)
            self.q_start = self.hand.clip(res.x)
        a = cfg.low_pass_alpha
        self.q = self.q_start if a >= 1.0 else a * self.q_start + (1 - a) * self.q
        return res.cost

    def restart_from(self, q: np.ndarray) -> None:
        """Go on from ``q`` (n,): warm start and smoothing anchor."""
        self.q_start = q
        self.q = q.copy()


class TwistStage:
    """The residual refinement δ of the tripod joints about the nominal configuration.

    Attributes:
        objective: the twist objective (latched at each grip's activation).
        delta: (k,) the last refinement (the warm start with ``refine = "warm"``).
    """

    def __init__(
        self, hand: RobotHand, tripod_idx: np.ndarray, config: TwistConfig, solver: SolverConfig, key: str
    ) -> None:
        self.hand, self.idx, self.config, self._key = hand, tripod_idx, config, key + "twist"
        self.objective = TwistObjective(hand, tripod_idx, config.weights)
        self.solver = make_solver(solver.name, **solver.options)
        self.reset()

    def reset(self) -> None:
        self.solver.reset()
        self.delta = np.zeros(len(self.idx))

    def refine(self, q_nominal: np.ndarray, theta_target: float) -> tuple[np.ndarray, float]:
        """The refined joints (n,) for the nominal ``q_nominal`` (n,) and the target angle (rad), and
        the final cost."""
        cfg, obj, hand, idx = self.config, self.objective, self.hand, self.idx
        obj.set_target(theta_target, q_nominal)
        base = q_nominal[idx]
        lower = np.maximum(hand.q_lower[idx] - base, -cfg.delta_max)
        upper = np.minimum(hand.q_upper[idx] - base, cfg.delta_max)
        x0 = np.zeros_like(base) if cfg.refine == "restart" else self.delta
        x0 = np.minimum(np.maximum(x0, lower), upper)
        prob = build_problem(obj, x0, lower, upper, cfg.step_max, self._key)
        res = self.solver.solve(prob)
        delta = res.x if res.usable else np.zeros_like(base)
        self.delta = np.minimum(np.maximum(delta, lower), upper)
        return hand.clip(obj.q_of(self.delta)), res.cost
