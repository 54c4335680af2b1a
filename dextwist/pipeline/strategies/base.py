"""What a grip strategy is: who turns the object once the tripod gate has latched a grip.

The retargeter runs the same straight line every frame (human stage → vector stage → gate and intent
→ strategy → safety → result) and hands the strategy one :class:`StrategyFrame`. A strategy keeps its
own state between frames and is called at four moments of a grip:

- :meth:`GripStrategy.begin` when the gate latches a grip (after :meth:`GripStrategy.latch_pose`
  chose the pose to latch);
- :meth:`GripStrategy.during` and :meth:`GripStrategy.turn` on every frame of the grip (joints, then
  the arm once the retargeter has measured the robot tripod's turn);
- :meth:`GripStrategy.end` when the grip ends;
- :meth:`GripStrategy.between` on every frame outside a grip.

A new strategy is one module implementing this protocol and one name in
:data:`dextwist.pipeline.strategies.STRATEGIES`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from dextwist.objectives.twist import TwistReference
from dextwist.robot.model import RobotHand


class StrategyFrame(NamedTuple):
    """What a strategy sees of one usable frame.

    Attributes:
        q_vector: (n,) the vector stage's (nominal) pose of this frame (rad).
        q_last: (n,) the last joint command sent (rad).
        dt: time since the previous usable frame (s).
        dt_sent: time since the last command sent (s; a held frame sends one too): what a rate limit
            on the commands is over (None: ``dt``).
        theta_target: the intent's target angle of the grip (rad).
        T_live: (4, 4) the operator's arm command of this frame (robot base frame).
        T_sent: (4, 4) the last arm command sent.
        T_base_palm: (4, 4) the commanded palm pose of the previous frame (robot base frame).
        pinch_engaged: the operator's thumb–index–middle pinch is closed (hysteresis switch).
        theta_carry: what the grips that ended left the robot short of the operator's twist (rad):
            θ_task at this grip's activation − θ_robot carried. A strategy that adds it to its target
            carries the target rather than the deficit, so |θ_robot − θ_task| stays bounded over any
            number of grips instead of summing each grip's shortfall.
    """

    q_vector: np.ndarray
    q_last: np.ndarray
    dt: float
    theta_target: float
    T_live: np.ndarray
    T_sent: np.ndarray
    T_base_palm: np.ndarray
    pinch_engaged: bool
    theta_carry: float = 0.0
    dt_sent: float | None = None


@dataclass(frozen=True)
class LatchedGrip:
    """The grip the gate latched (robot palm frame at activation, metres).

    Attributes:
        axis: (3,) unit screw axis a_ref (the tripod's oriented normal at activation).
        centre: (3,) where the axis passes: the circumcentre of the tripod tips.
        reference: the twist objective's latched reference (R_ref, a_ref, e_ref, c_ref, sign).
        tips: (3, 3) thumb, index, middle tips at activation.
        q: (n,) the latched joint configuration (rad).
        T_base_palm: (4, 4) the commanded palm pose in the robot base frame at activation.
    """

    axis: np.ndarray
    centre: np.ndarray
    reference: TwistReference
    tips: np.ndarray
    q: np.ndarray
    T_base_palm: np.ndarray


class FreeFingers:
    """The joints that do not grip (the ring finger): while a strategy turns the whole hand with the
    arm, they are moved toward the hand's neutral (open, straight) pose at ``rate`` (rad/s), so they do
    not sweep the object (a ring finger left where the vector stage put it lies on a large cap's rim:
    6–9 N on a 23 mm cap, dragging it 44° in one pause); otherwise they are the vector stage's."""

    def __init__(self, hand: RobotHand, tripod_idx: np.ndarray, rate: float) -> None:
        self.hand, self.rate = hand, rate
        self.idx = np.setdiff1d(np.arange(hand.n), tripod_idx)
        self.q: np.ndarray | None = None  # (m,) their last command while clearing (rad)

    def reset(self) -> None:
        self.q = None

    def __call__(self, q: np.ndarray, dt: float, clearing: bool) -> np.ndarray:
        """``q`` (n,) with the free joints moved by ``dt`` (s) toward neutral when ``clearing``."""
        idx = self.idx
        if not len(idx):
            return q
        if not clearing:
            self.q = None
            return q
        q = q.copy()
        start = q[idx] if self.q is None else self.q
        step = self.rate * dt
        self.q = start + np.clip(self.hand.neutral()[idx] - start, -step, step)
        q[idx] = self.q
        return self.hand.clip(q)


class TurnFollower:
    """An angle (rad) that follows a goal at most ``rate`` fast (rad/s) and changes its speed by at most
    ``accel`` (rad/s²), slowing in time to stop at a goal that stands still (0: that limit off).

    The arm's turn of a grip follows the intent through it: the intent steps by up to 16° in one
    30 Hz frame after a repeated tracking frame (the operator turning at 160°/s), and an arm command
    that jumps with it moves the mount 20–40 mm in one frame and presses the held thumb at 60–105 N.
    """

    def __init__(self, rate: float, accel: float) -> None:
        self.rate, self.accel = rate, accel
        self.reset()

    def reset(self, theta: float = 0.0) -> None:
        self.theta, self.speed = theta, 0.0

    def __call__(self, goal: float, dt: float) -> float:
        """The angle after ``dt`` (s) of following ``goal`` (rad)."""
        if dt <= 0.0 or (self.rate <= 0.0 and self.accel <= 0.0):
            self.theta, self.speed = goal, 0.0
            return goal
        e = goal - self.theta
        v = e / dt
        if self.rate > 0.0:
            v = float(np.clip(v, -self.rate, self.rate))
        if self.accel > 0.0:
            # the speed it can still stop from on the goal, slowing by accel·dt per step:
            # v²/(2a) + v·dt/2 ≤ |e|
            h = 0.5 * self.accel * dt
            v_stop = float(np.sqrt(h * h + 2.0 * self.accel * abs(e)) - h)
            v = float(np.clip(v, -v_stop, v_stop))
            dv = self.accel * dt
            v = float(np.clip(v, self.speed - dv, self.speed + dv))
            if e == 0.0 or (e - v * dt) * e < 0.0:
                v = e / dt  # stop on the goal, not past it
        self.theta += v * dt
        self.speed = v
        return self.theta


class JointCommand(NamedTuple):
    """A strategy's joint command (n,) (rad, before the safety stage) and the refinement's final cost
    (NaN when it did not refine)."""

    q: np.ndarray
    twist_cost: float = float("nan")


class ArmTurn(NamedTuple):
    """The arm's part of a grip's turn (rad, accumulated over the grip) and the arm command (4, 4)."""

    theta_arm: float
    arm_cmd: np.ndarray


class EpisodeEnd(NamedTuple):
    """How a grip ended: the turn of the fingers and of the arm over it (rad); ``hover``: it was a
    hover, not a grip (``IntentState.restarted``: the operator's tripod then closed further), so its
    tips never held anything. (The grip's last joint command and palm pose are the frame's ``q_last``
    and ``T_base_palm``.)"""

    theta_fingers: float
    theta_arm: float
    hover: bool = False


class GripStrategy(Protocol):
    """Who turns a latched grip; see the module docstring for when each method is called."""

    name: str

    def reset(self) -> None:
        """Forget everything (a new stream)."""

    def latch_pose(self, f: StrategyFrame) -> np.ndarray:
        """The pose (n,) the gate latches when it opens in this frame."""

    def begin(self, f: StrategyFrame, grip: LatchedGrip) -> None:
        """A grip was latched."""

    def during(self, f: StrategyFrame, grip: LatchedGrip) -> JointCommand:
        """The joint command of a frame of the grip."""

    def turn(self, f: StrategyFrame, grip: LatchedGrip, theta_fingers: float) -> ArmTurn:
        """The arm's part of the turn, given the robot tripod's measured turn ``theta_fingers`` (rad)
        of the safe joint command."""

    def end(self, f: StrategyFrame, episode: EpisodeEnd) -> None:
        """The grip ended (also called when the gate closes on a grip that failed to latch)."""

    def between(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        """Joint (n,) and arm (4, 4) commands of a frame outside a grip."""

    def arm_command(self, T_live: np.ndarray) -> np.ndarray:
        """The arm command (4, 4) for the operator's ``T_live`` when nothing else decides it (a held
        frame)."""
