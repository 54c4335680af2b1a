"""The ``bolt`` strategy (``twist.grip.strategy = "bolt"``): the wrist ratchet whose grip follows a bolt's
head along its axis as it turns.

A head on a thread of lead λ = ±pitch / 2π (m/rad, ``[twist.bolt]``) advances by λ θ along the screw
axis when it turns by θ. The ratchet (:mod:`.ratchet`) turns its grip by rotating the arm about the
grip's screw axis and docks back at the grip's own pose for the next re-grasp; on a bolt, both would
leave the head: within a grip the fingertips would hold it at a fixed height while it advances (the
contacts slide axially), and every re-grasp would land where the *first* grip was (the dock is the
grip's pose at activation, and each grip latches at the dock), so after two turns of an M8 bolt the
tips would close 2.5 mm off the head's side, on its edge.

The bolt's grip is a **screw motion** instead of a rotation: the arm command of a grip turned by θ
is the rotation by θ about the screw axis followed by the translation λ θ along it
(:meth:`ScrewGrip.arm_turned`); and when the grip ends, its dock, contact points and centre move
along the axis by the grip's advance (:meth:`ScrewGrip.end`), so the retreat, the lift, the return
and the re-grasp all happen about the head where it now is. The axis is the grip's a_ref, oriented
along the robot palm normal (away from the palm), the direction a right-hand thread driven in by a
counter-clockwise turn advances.

What the robot knows of the bolt is its pitch (configured) and the twist its own arm has turned (θ_arm of
each grip): nothing reads the object.

A docked re-grasp keeps the last grip's axis, centre and contact points (``hold_axis``): the wrist ratchet
re-latches them from each re-grasp's tips, and over the 10–13 re-grasps of a bolt session the re-grasp
IK's error accumulated in them (the Allegro thumb's commanded gap to the head drifted outward by 0.1 mm
per grip, 1.2 mm in all, and it let go of the head after the eighth grip; measured on ``bolt_drive``
tuning seeds 0–1). The operator's own fingertips do follow the head, but by 0.2–0.3 mm per grip, well
under their tracking noise, so the advance is not measured from them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from dextwist.pipeline.grip import GripConfig, RatchetConfig
from dextwist.pipeline.grip_tasks import BoltConfig
from dextwist.pipeline.regrasp import RegraspLevers
from dextwist.pipeline.strategies.base import ArmTurn, LatchedGrip, StrategyFrame
from dextwist.pipeline.strategies.ratchet import RatchetStrategy
from dextwist.pipeline.strategies.ratchet_grip import RatchetGrip
from dextwist.robot.model import RobotHand


@dataclass
class ScrewGrip(RatchetGrip):
    """A :class:`RatchetGrip` on a thread of ``lead`` (m/rad, signed): turned by θ, it also advances
    by ``lead`` θ along its screw axis (robot base frame, like every field of the grip)."""

    lead: float = 0.0
    advance: float = 0.0  # m: the advance of the grips before this one (carried for diagnostics)

    @classmethod
    def of(cls, grip: RatchetGrip, lead: float, advance: float = 0.0) -> ScrewGrip:
        """The ratchet's ``grip`` on a thread of ``lead`` (m/rad)."""
        kw = {f.name: getattr(grip, f.name) for f in fields(RatchetGrip) if f.init}
        return cls(**kw, lead=lead, advance=advance)

    def arm_turned(self, theta: float) -> np.ndarray:
        """(4, 4) arm command of the grip screwed by ``theta`` (rad): turned about its axis and moved
        ``lead · theta`` (m) along it."""
        T = super().arm_turned(theta)
        T[:3, 3] += (self.lead * theta) * self.axis
        return T

    def end(self, theta: float, docked: bool) -> None:
        """The grip ended screwed by ``theta`` (rad): the dock (the grip's arm pose), its contact points
        and its centre move along the axis by the grip's advance, so the hand comes back to the head
        where the thread has taken it."""
        super().end(theta, docked)
        d = self.lead * theta
        shift = d * self.axis
        self.T_arm = self.T_arm.copy()
        self.T_arm[:3, 3] += shift
        self.tips = self.tips + shift
        self.point = self.point + shift
        self.advance += d


class BoltStrategy(RatchetStrategy):
    """The ratchet with :class:`ScrewGrip` grips (module docstring). Arguments as
    :class:`RatchetStrategy`'s, plus ``bolt``: the thread (``[twist.bolt]``)."""

    name = "bolt"

    def __init__(
        self,
        hand: RobotHand,
        tripod_idx: np.ndarray,
        grip: GripConfig,
        ratchet: RatchetConfig,
        t_ramp: float,
        T_mount_palm: np.ndarray,
        levers: RegraspLevers | None = None,
        *,
        bolt: BoltConfig,
    ) -> None:
        self.bolt = bolt
        self.lead = bolt.lead
        ratchet = replace(ratchet, hold_axis=bolt.hold_axis, standoff=bolt.standoff)
        if bolt.relief is not None:
            ratchet = replace(ratchet, relief=bolt.relief)
        super().__init__(hand, tripod_idx, grip, ratchet, t_ramp, T_mount_palm, levers)

    def reset(self) -> None:
        super().reset()
        self.advance = 0.0  # m: the advance of the grips so far (along each grip's own axis)
        self.theta_arm = 0.0  # rad: the arm's turn of the grip under way

    def grip_latched(
        self,
        T_arm: np.ndarray,
        T_base_palm: np.ndarray,
        axis: np.ndarray,
        point: np.ndarray,
        q_latch: np.ndarray,
        tips: np.ndarray,
    ) -> None:
        # (with ``bolt.hold_axis`` the ratchet keeps a docked re-grasp's last axis, centre and tips)
        super().grip_latched(T_arm, T_base_palm, axis, point, q_latch, tips)
        self.grip = ScrewGrip.of(self.grip, self.lead, self.advance)
        self.theta_arm = 0.0

    def turn(self, f: StrategyFrame, grip: LatchedGrip, theta_fingers: float) -> ArmTurn:
        """The ratchet's arm turn, slew-limited to ``bolt.arm_rate`` (rad/s) when it is set."""
        t = super().turn(f, grip, theta_fingers)
        rate = self.bolt.arm_rate
        if rate <= 0.0:
            return t
        step = rate * (f.dt_sent if f.dt_sent is not None else f.dt)
        self.theta_arm += float(np.clip(t.theta_arm - self.theta_arm, -step, step))
        self.last_arm = self.grip.arm_turned(self.theta_arm)
        return ArmTurn(self.theta_arm, self.last_arm)

    def end(self, f, episode) -> None:
        engaged = self.engaged
        super().end(f, episode)
        if engaged:
            self.advance = self.grip.advance
