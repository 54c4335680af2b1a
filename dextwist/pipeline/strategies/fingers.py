"""The ``fingers`` strategy (the paper's): the twist refinement turns the tripod joints; what they
cannot reach (beyond a dead band) the arm turns about the screw axis (arm-assisted twist). After a
grip the tips retreat from the object (or the refinement's correction fades out) and the arm's extra
rotation returns to zero.
"""

from __future__ import annotations

import numpy as np

from dextwist.geometry.se3 import line_in_frame, then_rotate_about_line
from dextwist.pipeline.config import TwistConfig
from dextwist.pipeline.grip import arm_share
from dextwist.pipeline.regrasp import RegraspLevers, Retreat
from dextwist.pipeline.stages import TwistStage, VectorStage
from dextwist.pipeline.strategies.base import ArmTurn, EpisodeEnd, JointCommand, LatchedGrip, StrategyFrame
from dextwist.robot.model import RobotHand


class ArmOffset:
    """The arm-assisted twist in force: a rotation by ``angle`` (rad) about the line along ``axis``
    through ``point`` (robot palm frame), and that line in the mount frame (``T_mount_palm`` is rigid:
    the rotation about the line, seen from the mount, is the rotation about the moved line)."""

    def __init__(self, axis: np.ndarray, point: np.ndarray, angle: float, T_mount_palm: np.ndarray) -> None:
        self.axis, self.point, self.angle = axis, point, angle
        self.axis_in_mount, self.point_in_mount = line_in_frame(T_mount_palm, axis, point)

    def apply(self, T: np.ndarray) -> np.ndarray:
        """(4, 4) the arm command ``T`` turned by the offset."""
        if self.angle == 0.0:
            return T
        return then_rotate_about_line(T, self.axis_in_mount, self.point_in_mount, self.angle)


class FingersStrategy:
    """Refine the tripod joints; the arm takes the rest. Settings: ``twist``, ``twist.grip`` and
    ``twist.fingers``."""

    name = "fingers"

    def __init__(
        self,
        hand: RobotHand,
        tripod_idx: np.ndarray,
        config: TwistConfig,
        twist: TwistStage,
        vector: VectorStage,
        levers: RegraspLevers,
        T_mount_palm: np.ndarray,
    ) -> None:
        self.hand, self.idx, self.g, self.cfg = hand, tripod_idx, config.grip, config.fingers
        self.twist, self.vector, self.levers = twist, vector, levers
        self._T_mount_palm = T_mount_palm
        self.reset()

    def reset(self) -> None:
        self.arm_offset: ArmOffset | None = None
        self.retreat: Retreat | None = None  # release retreat under way
        self.release: tuple[np.ndarray, float] | None = None  # fading correction (δ, time left)

    def latch_pose(self, f: StrategyFrame) -> np.ndarray:
        return f.q_vector

    def begin(self, f: StrategyFrame, grip: LatchedGrip) -> None:
        self.twist.delta = np.zeros(len(self.idx))
        self.release = self.retreat = None

    def during(self, f: StrategyFrame, grip: LatchedGrip) -> JointCommand:
        q, cost = self.twist.refine(f.q_vector, f.theta_target)
        return JointCommand(q, cost)

    def turn(self, f: StrategyFrame, grip: LatchedGrip, theta_fingers: float) -> ArmTurn:
        theta_arm = 0.0
        if self.cfg.arm_assist:
            # the arm makes up the earlier grips' shortfall too (theta_carry): what the dead band left
            # behind in one grip is turned in the next, instead of adding up grip after grip
            goal = f.theta_target + f.theta_carry
            theta_arm = arm_share(goal - theta_fingers, self.cfg.arm_deadband)
            off = self.arm_offset
            if off is not None and off.axis is grip.axis and off.point is grip.centre:
                off.angle = theta_arm  # the same line: its mount-frame form is kept
            else:
                self.arm_offset = ArmOffset(grip.axis, grip.centre, theta_arm, self._T_mount_palm)
        return ArmTurn(theta_arm, self.arm_command(f.T_live))

    def end(self, f: StrategyFrame, episode: EpisodeEnd) -> None:
        g = self.g
        if g.retreat > 0 and self.levers.memory is not None:
            self.retreat = self.levers.retreat(self.hand, self.idx, f.q_last, f.T_base_palm)
            if self.cfg.resume_from_retreat:
                # the vector stage goes on from where the hand goes (its warm start and smoothing
                # anchor): its pose moves out of the grip continuously, kept off the object by the
                # clearance, instead of being the pose it had beside the grip all along
                q_res = f.q_last.copy()
                q_res[self.idx] = self.retreat.q_to
                self.vector.restart_from(q_res)
        elif self.cfg.release_time > 0:
            self.release = (self.twist.delta.copy(), self.cfg.release_time)

    def between(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        q = f.q_vector
        if self.arm_offset is not None and not f.pinch_engaged:
            self._return_arm(f.dt)  # only once the fingers have let go of the object
        if self.retreat is not None:
            q = self._retreat_pose(q, f.dt)
        elif self.release is not None:
            q = self._fade_release(q, f.dt)
        return q, self.arm_command(f.T_live)

    def arm_command(self, T_live: np.ndarray) -> np.ndarray:
        return T_live if self.arm_offset is None else self.arm_offset.apply(T_live)

    def _retreat_pose(self, q: np.ndarray, dt: float) -> np.ndarray:
        """After a grip: the tripod joints move to the retreat over ``retreat_time``, then blend into the
        vector stage's pose ``q`` over as long again."""
        q_end, q_ret, t = self.retreat
        t += dt
        self.retreat = Retreat(q_end, q_ret, t)
        T = self.g.retreat_time
        s = min(1.0, t / T) if T > 0 else 1.0
        q_hold = q_end + s * (q_ret - q_end)
        # then, over as long again, into the vector stage's pose (which the clearance keeps off the
        # object while the operator's hand is open)
        b = min(1.0, max(0.0, t / T - 1.0)) if T > 0 else 1.0
        if b >= 1.0:
            self.retreat = None
            return q
        q = q.copy()
        q[self.idx] = (1.0 - b) * q_hold + b * q[self.idx]
        return self.hand.clip(q)

    def _fade_release(self, q: np.ndarray, dt: float) -> np.ndarray:
        """After a grip, the last correction of the tripod joints fades out linearly."""
        delta, left = self.release
        left -= dt
        if left <= 0:
            self.release = None
            return q
        self.release = (delta, left)
        q = q.copy()
        q[self.idx] += delta * (left / self.cfg.release_time)
        return self.hand.clip(q)

    def _return_arm(self, dt: float) -> None:
        """After a grip, the arm's extra rotation returns to zero at a constant rate."""
        off = self.arm_offset
        T = self.g.arm_return_time
        step = abs(off.angle) * dt / T if T > 0 else abs(off.angle)
        off.angle = off.angle - np.sign(off.angle) * min(step, abs(off.angle))
        if off.angle == 0.0:
            self.arm_offset = None
