"""The gate stage of the pipeline: a grip ends when the intent's tripod gate closes and is latched when
it opens (or, for a strategy that waits, such as the ratchet, once the strategy is ready)."""

from __future__ import annotations

import numpy as np

from dextwist.errors import DegenerateTripodError
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.intent.estimator import IntentState
from dextwist.objectives.twist import TwistObjective
from dextwist.pipeline.grip import circumcentre_about
from dextwist.pipeline.pinch import PinchConfig
from dextwist.pipeline.regrasp import RegraspLevers
from dextwist.pipeline.result import EpisodeMeter
from dextwist.pipeline.strategies import EpisodeEnd, GripStrategy, LatchedGrip, StrategyFrame
from dextwist.robot.model import RobotHand


class GripGate:
    """Begins and ends grips on the intent's gate, and tells the meter, the grip levers and the strategy.

    Args:
        hand: the robot hand (its tripod tips are latched).
        twist_objective: latched at each grip's activation (its reference is the grip's).
        meter, levers, strategy: the retargeter's episode meter, grip levers and grip strategy.
        closure_ref: ``"human"`` to latch the operator's tip distances (scaled like the pinch targets)
            as the closure reference, else the robot's own at activation.
        pinch: the pinch terms' configuration (its size factor scales the human tip distances).
    """

    def __init__(
        self,
        hand: RobotHand,
        twist_objective: TwistObjective,
        meter: EpisodeMeter,
        levers: RegraspLevers,
        strategy: GripStrategy,
        closure_ref: str,
        pinch: PinchConfig,
    ) -> None:
        self.hand, self.twist_objective = hand, twist_objective
        self.meter, self.levers, self.strategy = meter, levers, strategy
        self.closure_ref, self.pinch = closure_ref, pinch
        self.reset()

    def reset(self) -> None:
        self.pending = False  # the gate is on and the grip not latched yet (the ratchet waits)

    def update(self, intent: IntentState, f: StrategyFrame, t_prev: float | None) -> None:
        """End the grip when the gate closes, latch one when it opens; ``t_prev`` (s) is the time of
        the frame (None before the first)."""
        self.meter.tri = None
        waits = hasattr(self.strategy, "ready")  # a strategy that may latch after the gate opens
        ending = intent.deactivated or (not intent.active and self.meter.grip is not None)
        if ending and (self.meter.grip is not None or not waits):  # (a grip never latched has no end)
            m = self.meter
            self.strategy.end(f, EpisodeEnd(m.theta_episode, m.theta_arm, hover=intent.restarted))
            if intent.restarted:  # a hover: its turn is not carried and the re-grasp learns nothing
                m.end(carry=False)
                self.levers.forget()
            else:
                self.levers.grip_ended(m.end(), t_prev if t_prev is not None else 0.0)
        # the ratchet latches once the robot is back (the operator may pinch again sooner)
        self.pending = intent.active and (self.pending or intent.activated)
        if self.pending and (not waits or self.strategy.ready):
            self.pending = False
            self._latch(intent, f)

    def _latch(self, intent: IntentState, f: StrategyFrame) -> None:
        q_latch = self.strategy.latch_pose(f)
        try:
            ref = self.twist_objective.latch(q_latch)
        except DegenerateTripodError:
            return
        tips = self.hand.tips_in_palm(q_latch, TRIPOD_ROLES)
        grip = LatchedGrip(
            ref.a_ref, circumcentre_about(tips, ref.a_ref), ref, tips, q_latch, f.T_base_palm.copy()
        )
        self.meter.begin(grip)
        self.levers.remember(grip)
        self.strategy.begin(f, grip)
        if self.closure_ref == "human" and intent.tips_in_palm is not None:
            P = intent.tips_in_palm
            e_h = np.linalg.norm(P[[0, 0, 1]] - P[[1, 2, 2]], axis=1)
            ref.e_ref = self.pinch.size_factor(P) * e_h
