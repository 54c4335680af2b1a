"""What one :meth:`~dextwist.pipeline.retargeter.Retargeter.step` returns, and the bookkeeping of the
turning angles and grip diagnostics across grips that fills it."""

from __future__ import annotations

import math
import operator
from typing import NamedTuple

import numpy as np

from dextwist.intent.estimator import IntentState
from dextwist.objectives.twist import TwistObjective
from dextwist.pipeline.strategies.base import LatchedGrip


class RetargetResult(NamedTuple):
    """Output of one :meth:`Retargeter.step`.

    Attributes:
        q: (n,) joint command (rad), in ``joint_names`` order; always finite and within limits.
        q_vector: (n,) the vector stage's (nominal) configuration.
        intent: the operator's intent state for this frame.
        theta_robot: robot tripod's accumulated turning (rad), comparable with intent.theta_task.
        theta_episode: θ_r(q) of this episode (rad), 0 when inactive.
        axis_dev: arccos|aᵀ a_ref| of the robot tripod (rad), NaN when inactive.
        arm_cmd: (4, 4) pose command of the hand's mounting frame in the robot base frame.
        held: the input was unusable; the last command is held.
        solve_time: wall time of this step (s).
        vector_cost, twist_cost: final objective values (twist_cost NaN when not refined).
        theta_arm: the part of theta_robot turned by the arm (rad), accumulated like it.
        closure_change: largest change of a pairwise robot tip distance since activation (m), NaN
            when inactive.
        centroid_drift: distance of the robot tripod's centroid from where it was at activation (m),
            NaN when inactive.
        at_limit: a tripod joint is within 1e-3 rad of a limit.
        grip: the latched grip (screw axis, centre, twist reference) while one is held, else None.
    """

    q: np.ndarray
    q_vector: np.ndarray
    joint_names: tuple[str, ...]
    intent: IntentState
    theta_robot: float
    theta_episode: float
    axis_dev: float
    arm_cmd: np.ndarray
    held: bool
    solve_time: float
    vector_cost: float
    twist_cost: float
    theta_arm: float = 0.0
    closure_change: float = float("nan")
    centroid_drift: float = float("nan")
    at_limit: bool = False
    grip: LatchedGrip | None = None


class GripDiagnostics(NamedTuple):
    """Of the robot tripod against the latched grip (NaN outside a grip): axis deviation (rad),
    largest closure change (m), centroid drift (m)."""

    axis_dev: float = float("nan")
    closure_change: float = float("nan")
    centroid_drift: float = float("nan")


class EpisodeMeter:
    """Turning angles over grips and the latched grip.

    Attributes:
        grip: the latched grip, None outside one.
        theta_episode: the fingers' turn θ_r of the grip so far (rad).
        theta_arm: the arm's turn of the grip so far (rad).
        theta_carried, theta_arm_carried: the same summed over the grips that ended (rad).
        tri: the robot tripod measured on this frame's command during a grip (None otherwise).
    """

    def __init__(self, objective: TwistObjective, q_lower: np.ndarray, q_upper: np.ndarray) -> None:
        self.objective = objective
        self._lo = (q_lower + 1e-3).tolist()  # "at a joint limit" margins of the tripod joints
        self._hi = (q_upper - 1e-3).tolist()
        self.reset()

    def reset(self) -> None:
        self.grip: LatchedGrip | None = None
        self.theta_episode = 0.0
        self.theta_arm = 0.0
        self.theta_carried = 0.0
        self.theta_arm_carried = 0.0
        self.tri = None
        self._e_act = np.zeros(3)
        self._c_act = np.zeros(3)

    def begin(self, grip: LatchedGrip) -> None:
        self.grip = grip
        self._e_act, self._c_act = grip.reference.e_ref.copy(), grip.reference.c_ref.copy()

    def measure(self, q: np.ndarray) -> float:
        """The fingers' turn θ_r (rad) of the command ``q`` (n,) during the grip (kept)."""
        self.theta_episode, self.tri = self.objective.measure(q)
        return self.theta_episode

    def end(self, carry: bool = True) -> float:
        """The grip ended: its turn (rad, fingers and arm) is carried (unless ``carry`` is false: a
        hover's turn is not the operator's, see ``IntentState.restarted``); returns it."""
        theta = self.theta_episode + self.theta_arm
        if carry:
            self.theta_carried += theta
            self.theta_arm_carried += self.theta_arm
        self.theta_episode = self.theta_arm = 0.0
        self.grip = None
        return theta

    def diagnostics(self) -> GripDiagnostics:
        tri = self.tri
        if tri is None or tri.degenerate:
            return GripDiagnostics()
        ref = self.grip.reference
        axis_dev = math.acos(min(1.0, abs(float(tri.normal @ ref.a_ref))))
        closure = max(abs(a - b) for a, b in zip(tri.closure.tolist(), self._e_act.tolist()))
        dc = tri.centroid - self._c_act
        return GripDiagnostics(axis_dev, closure, math.sqrt(float(dc @ dc)))

    def at_limit(self, q_tripod: np.ndarray) -> bool:
        qt = q_tripod.tolist()
        return any(map(operator.le, qt, self._lo)) or any(map(operator.ge, qt, self._hi))

    def result(
        self, intent: IntentState, q: np.ndarray, q_vector: np.ndarray, idx: np.ndarray, **kw
    ) -> RetargetResult:
        """The result for a frame with command ``q`` (n,); ``kw``: the remaining fields."""
        active = intent.active and self.grip is not None
        d = self.diagnostics() if active else GripDiagnostics()
        return RetargetResult(
            q=q.copy(),
            q_vector=q_vector.copy(),
            intent=intent,
            theta_robot=self.theta_carried + ((self.theta_episode + self.theta_arm) if active else 0.0),
            theta_arm=self.theta_arm_carried + (self.theta_arm if active else 0.0),
            theta_episode=self.theta_episode if active else 0.0,
            axis_dev=d.axis_dev,
            closure_change=d.closure_change,
            centroid_drift=d.centroid_drift,
            at_limit=self.at_limit(q[idx]),
            grip=self.grip if active else None,
            **kw,
        )
