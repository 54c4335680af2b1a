"""The ``ratchet`` strategy (``twist.grip.strategy = "ratchet"``): the arm turns the grip, the fingers
hold it, and the robot re-grasps where its last grip was; the phases of one grip are
:class:`~dextwist.pipeline.strategies.ratchet_grip.RatchetGrip`'s.

Frame by frame: which pose to latch at activation (:meth:`RatchetStrategy.latch_pose`), the held
tripod joints while the gate is on (:meth:`RatchetStrategy.hold`), the turned arm command, and the
joint and arm commands between grips (:meth:`RatchetStrategy.pause`). Frames: the robot base frame
for arm commands (4, 4), the palm frame for tips (m); joints in rad, times in s.
"""

from __future__ import annotations

import numpy as np

from dextwist.geometry.se3 import radial_offsets
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.pipeline.grip import GripConfig, RatchetConfig
from dextwist.pipeline.regrasp import RegraspLevers, Retreat
from dextwist.pipeline.strategies.base import (
    ArmTurn,
    EpisodeEnd,
    FreeFingers,
    JointCommand,
    LatchedGrip,
    StrategyFrame,
    TurnFollower,
)
from dextwist.pipeline.strategies.ratchet_grip import RatchetGrip, grip_in_base
from dextwist.robot.model import RobotHand
from dextwist.robot.tip_ik import solve_tips

REGRASP_TOL = 2e-5  # m: a stood-off re-grasp and the relief place the tips to within this
REGRASP_RETRY = 1e-4  # m: a re-grasp IK this far off starts again from the held pose


class RatchetStrategy:
    """The ratchet's state between the retargeter's frames.

    Args:
        hand: the robot hand.
        tripod_idx: (k,) columns of q of the tripod joints.
        grip: the grip configuration (``retreat``, ``retreat_time``, ``arm_return_time``, ``memory_time``).
        ratchet: the ratchet's own settings (``lift``, ``dock``, ``relief``, ``standoff``).
        t_ramp: the pinch ramp time (s): the re-grasp closes over it.
        T_mount_palm: (4, 4) the palm in the mount frame (the arm commands the mount).
        levers: the grip memory (the release retreat moves away from its axis); None: no retreat.
    """

    name = "ratchet"

    def __init__(
        self,
        hand: RobotHand,
        tripod_idx: np.ndarray,
        grip: GripConfig,
        ratchet: RatchetConfig,
        t_ramp: float,
        T_mount_palm: np.ndarray,
        levers: RegraspLevers | None = None,
    ) -> None:
        self.hand, self.tripod_idx, self.g, self.r, self.t_ramp = hand, tripod_idx, grip, ratchet, t_ramp
        self.free = FreeFingers(hand, tripod_idx, self.CLEAR_RATE)  # the joints that do not grip
        self.arm = TurnFollower(ratchet.arm_rate, ratchet.arm_accel)  # the arm's turn of a grip
        self.levers = levers
        self._T_mount_palm = T_mount_palm
        self._mount_is_palm = bool(np.array_equal(T_mount_palm, np.eye(4)))
        # a docked re-grasp stops at the standoff, the hold closes onto the remembered points
        self._stand_off = ratchet.hold_axis and ratchet.standoff > 0.0
        self.reset()

    #: rad/s: a grip latched after the operator's began (the robot was still coming back) catches up
    #: the twist it missed at this rate on top of the operator's
    CATCH_UP_RATE = 3.0
    #: rad/s: how fast the fingers that do not grip are moved out of the way
    CLEAR_RATE = 3.0
    #: s: the operator's live command must stay beyond ``ratchet.dock`` this long, in a row, before the
    #: ratchet lets the grip go (one frame of 1–4 mm keypoint noise moves the live command's grip centre
    #: by 10–31 mm: on ``tracking_noise`` tuning seeds 0–1, 5 of the 9 pauses between grips undocked
    #: within their first two frames and the arm followed the noisy wrist: 150–360° of cap motion)
    UNDOCK_TIME = 0.15

    def reset(self) -> None:
        self.grip: RatchetGrip | None = None  # the grip being held or returned to
        self.closing = 0.0  # the re-grasp's closing fraction
        self.phase = ""  # the pause's phase (retreat, return, regrasp, undocked)
        self.deficit = 0.0  # rad: twist the grip has still to catch up
        self.free.reset()
        self.last_arm: np.ndarray | None = None  # the last arm command this strategy gave
        # tripod joints (k,) at the grip's end, where they retreat to, time since letting go (s)
        self.retreat: Retreat | None = None

    @property
    def engaged(self) -> bool:
        """A grip is held, or the hand is between it and the next (the pause)."""
        return self.grip is not None

    @property
    def ready(self) -> bool:
        """The robot can latch a grip now: no grip engaged, or the pause is over — docked with the tips
        closed on the remembered contact points and the hand lowered (``closing`` 1), or let go and
        following the operator. An activation before that waits (the release, the lift and the
        return are not cut short: the hand would sweep its closing tips over the object)."""
        if self.grip is None:
            return True
        if self.grip.docked:
            return self.phase == "regrasp" and self.closing >= 1.0
        return self.phase == "undocked"

    def regrasp_pose(self, q0: np.ndarray, T_base_palm: np.ndarray, closing: float) -> np.ndarray:
        """Joints (n,) from ``q0`` (n,) whose tripod tips are at the re-grasp goals for the palm at
        ``T_base_palm``, ``closing`` ∈ [0, 1] of the way in from the open ring. When the IK from
        ``q0`` leaves a tip more than :data:`REGRASP_RETRY` off, it starts again from the grip's held
        pose and keeps the closer (a start from the last command can stay caught on the joint limits:
        the LEAP's middle tip 10 mm off, tuning seeds). No standoff: from ``q0`` to ``IK_TOL``."""
        idx, hand = self.tripod_idx, self.hand
        if not self._stand_off:
            goal = self.grip.regrasp_tips(T_base_palm, closing, self.g.retreat)
            return solve_tips(hand, q0, goal, TRIPOD_ROLES, idx, 20, adaptive=True)
        goal = self.grip.regrasp_tips(T_base_palm, closing, self.g.retreat, self.r.standoff)
        q = solve_tips(hand, q0, goal, TRIPOD_ROLES, idx, 20, adaptive=True, tol=REGRASP_TOL)
        err = float(np.abs(hand.tips_in_palm(q, TRIPOD_ROLES) - goal).max())
        if err > REGRASP_RETRY:
            q1 = q0.copy()
            q1[idx] = self.grip.q_held
            q1 = solve_tips(hand, q1, goal, TRIPOD_ROLES, idx, 20, adaptive=True, tol=REGRASP_TOL)
            if float(np.abs(hand.tips_in_palm(q1, TRIPOD_ROLES) - goal).max()) < err:
                q = q1
        return q

    # ---- the GripStrategy protocol -----------------------------------------------------------
    def latch_pose(self, f: StrategyFrame) -> np.ndarray:
        """The pose (n,) an activation latches: the vector stage's, or while a re-grasp is under way
        its closed pose (the remembered contact points; IK from the last command)."""
        if self.grip is None or not self.grip.docked:
            return f.q_vector
        q = f.q_vector.copy()
        q[self.tripod_idx] = self.regrasp_pose(f.q_last, f.T_base_palm, 1.0)[self.tripod_idx]
        return q

    def begin(self, f: StrategyFrame, grip: LatchedGrip) -> None:
        """Latch the grip; ``f.theta_target`` is the operator's twist since their grip began, when the
        robot latches later (:attr:`ready`): the arm catches it up at :attr:`CATCH_UP_RATE`."""
        self.grip_latched(f.T_sent, grip.T_base_palm, grip.axis, grip.centre, grip.q, grip.tips)
        self.deficit = f.theta_target

    def during(self, f: StrategyFrame, grip: LatchedGrip) -> JointCommand:
        q = f.q_vector.copy()
        q[self.tripod_idx] = self.hold(f.dt)
        return JointCommand(self.free(q, f.dt, self.engaged))

    def turn(self, f: StrategyFrame, grip: LatchedGrip, theta_fingers: float) -> ArmTurn:
        d = self.deficit
        self.deficit = float(np.sign(d)) * max(0.0, abs(d) - self.CATCH_UP_RATE * f.dt)
        # the arm turns what the held fingers do not, less what a late latch has not caught up yet
        # rate-limited over the time since the last command sent: after a held frame (which sent the
        # last command again) the arm has one frame's time to move, not two
        dt = f.dt_sent if f.dt_sent is not None else f.dt
        theta_arm = self.arm(f.theta_target - theta_fingers - self.deficit, dt)
        self.last_arm = self.grip.arm_turned(theta_arm)
        return ArmTurn(theta_arm, self.last_arm)

    def end(self, f: StrategyFrame, episode: EpisodeEnd) -> None:
        if not self.engaged:
            return
        idx = self.tripod_idx
        if episode.hover:
            # nothing was held: no retreat, no lift and no re-grasp here; the arm blends from where it
            # is back to the operator (an undocked grip's return) and the tripod into the vector stage
            self.grip.end_hover(episode.theta_arm, self.g.retreat_time)
            self.retreat = Retreat(f.q_last[idx].copy(), f.q_last[idx].copy())
            return
        if self.levers is not None and self.levers.memory is not None:
            retreat = self.levers.retreat(self.hand, idx, f.q_last, f.T_base_palm, adaptive=True)
        else:
            retreat = Retreat(f.q_last[idx].copy(), f.q_last[idx].copy())
        self.grip.end(episode.theta_arm, docked=self.r.dock > 0.0)
        self.retreat = retreat

    def between(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        if not self.engaged:
            self.last_arm = None
            return self.free(f.q_vector, f.dt, self.engaged), f.T_live
        q, arm = self.pause(f.q_vector, f.q_last, f.dt, f.T_live, f.T_sent, f.pinch_engaged)
        self.last_arm = arm if self.engaged else None
        return self.free(q, f.dt, self.engaged), arm

    def arm_command(self, T_live: np.ndarray) -> np.ndarray:
        """A frame without usable input: the ratchet's last arm command while it is engaged (a grip
        or its pause), not the operator's wrist (which every dropout would otherwise jump the arm to
        and back, up to 10 cm: measured on ``tracking_noise``, the cap spun 200–800°)."""
        return T_live if self.last_arm is None else self.last_arm.copy()

    # ---- the phases ----------------------------------------------------------------------------
    def grip_latched(
        self,
        T_arm: np.ndarray,
        T_base_palm: np.ndarray,
        axis: np.ndarray,
        point: np.ndarray,
        q_latch: np.ndarray,
        tips: np.ndarray,
    ) -> None:
        """A grip activated with the arm at ``T_arm`` and the palm at ``T_base_palm`` (4, 4), about the
        screw ``axis`` (3,) through ``point`` (3,), latched at ``q_latch`` (n,) with ``tips`` (3, 3)
        (palm frame); the held pose is relieved by ``ratchet.relief``."""
        prev = self.grip if self.grip is not None and self.grip.docked and self.r.hold_axis else None
        self.grip = grip_in_base(T_arm, T_base_palm, axis, point, q_latch[self.tripod_idx], tips)
        if prev is not None:
            # a docked re-grasp closed on the last grip's contact points: they, its axis and its
            # centre stay the memory (re-latching them from the re-grasp's own tips would add each
            # re-grasp's IK error to it: the thumb's point walked 0.35 mm out of the rim per grip)
            g = self.grip
            g.axis, g.point, g.tips = prev.axis.copy(), prev.point.copy(), prev.tips.copy()
            g.__post_init__()
            if self._stand_off:  # the relief eases the remembered points, not the stood-off tips
                R, p = T_base_palm[:3, :3], T_base_palm[:3, 3]
                tips, axis, point = (g.tips - p) @ R, g.axis @ R, (g.point - p) @ R
        held = prev is not None and self._stand_off
        self.closing = 0.0
        self.retreat = None
        self.phase = ""
        self.arm.reset()
        relief = self.r.relief
        if relief > 0.0 or held:  # the held grip: every tip eased out radially by the relief
            radial, rho = radial_offsets(tips, axis, point)
            goal = tips + (relief / np.maximum(rho, 1e-9))[:, None] * radial
            idx = self.tripod_idx
            q_rel = solve_tips(self.hand, q_latch, goal, TRIPOD_ROLES, idx, 20, True, REGRASP_TOL)
            self.grip.q_relieved = q_rel[idx]

    def hold(self, dt: float) -> np.ndarray:
        """Tripod joints (k,) while the gate is on: the latched pose, eased into the relieved one over
        ``retreat_time``."""
        rg = self.grip
        rg.t_held += dt
        if rg.q_relieved is None:
            return rg.q_tripod
        T = self.g.retreat_time
        s = min(1.0, rg.t_held / T) if T > 0 else 1.0
        return rg.q_tripod + s * (rg.q_relieved - rg.q_tripod)

    def pause(
        self,
        q: np.ndarray,
        q_cmd: np.ndarray,
        dt: float,
        T_live: np.ndarray,
        T_sent: np.ndarray,
        pinch_engaged: bool,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Joint (n,) and arm (4, 4) commands between grips, from the vector stage's ``q`` (n,), the
        last command ``q_cmd`` (n,), the operator's live arm command ``T_live`` and the last arm command
        sent ``T_sent``.

        The tips retreat (``retreat_time``) while the hand lifts off, the arm blends back about the
        grip's centre (``arm_return_time``) into the dock, then the tips wait open at the remembered
        contact points and close onto them while the operator pinches (over the pinch ramp) as the
        hand lowers. The dock is the grip's own arm pose while the operator's live command stays within
        ``ratchet.dock`` of it; once the operator moves further (or ``memory_time`` after the grip) the
        ratchet lets go (beyond it for :attr:`UNDOCK_TIME` in a row: a single noisy frame does not): the
        arm blends into the live command and the fingers into ``q``, after which :attr:`engaged` is
        false.
        """
        g, r, rg = self.g, self.r, self.grip
        T = g.retreat_time
        rg.t_since_end += dt
        rg.t_beyond = rg.t_beyond + dt if rg.offset_from_dock(T_live) > r.dock else 0.0
        if rg.docked and (rg.t_beyond >= self.UNDOCK_TIME or rg.t_since_end > g.memory_time):
            rg.undock(T_sent, T)
        if r.dock <= 0.0 and rg.docked:
            rg.docked = False  # (no docking: the arm returns to the operator)
        if not pinch_engaged:
            self.closing = max(0.0, self.closing - dt / max(self.t_ramp, 1e-3))
        arm_cmd, phase = rg.arm_after(T_live, T, g.arm_return_time, r.lift, self.closing)
        self.phase = phase
        q_end, q_ret, t_off = self.retreat
        q = q.copy()
        idx = self.tripod_idx
        if phase == "retreat" or (phase == "return" and rg.docked):
            s = min(1.0, rg.t_since_end / T) if T > 0 else 1.0
            q_tri = q_end + s * (q_ret - q_end)
            self.retreat = Retreat(q_end, q_ret, 0.0)
        elif rg.docked:  # the re-grasp
            step = dt / self.t_ramp if self.t_ramp > 0 else 1.0
            self.closing = min(1.0, self.closing + step) if pinch_engaged else self.closing
            arm_cmd = rg.lifted(rg.T_arm, (1.0 - self.closing) * r.lift)
            T_palm = arm_cmd if self._mount_is_palm else arm_cmd @ self._T_mount_palm
            q_tri = self.regrasp_pose(q_cmd, T_palm, self.closing)[idx]
            self.retreat = Retreat(q_end, q_tri, 0.0)
        else:  # let go: the tripod joints blend from where they were into the vector stage's pose
            t_off += dt
            b = min(1.0, t_off / T) if T > 0 else 1.0
            q_tri = (1.0 - b) * q_ret + b * q[idx]
            self.retreat = Retreat(q_end, q_ret, t_off)
            if b >= 1.0 and phase == "undocked":
                self.reset()
        q[idx] = q_tri
        return self.hand.clip(q), arm_cmd
