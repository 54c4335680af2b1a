"""The ``key`` strategy (``twist.grip.strategy = "key"``, issue 16): a face pinch on a key's bow,
turned by the arm within the lock's range.

A tripod closing on a thin plate as on a cap's rim does not hold it; what a person does is pinch the
bow on its faces and turn the wrist. So:

- **latch** (the gate opens): from the vector stage's tripod the plate's frame is estimated
  (:func:`dextwist.intent.face_pinch.face_pinch`: its mid-plane between the thumb and the fingers,
  the turning axis the tripod's normal) and the tips are placed by IK (:func:`~dextwist.robot.tip_ik.
  solve_tips`) on its two faces: the thumb's sphere ``pinch_gap`` / 2 beyond one face, index and
  middle side by side ``spread`` apart beyond the other;
- **grip**: the tripod joints hold that pose, eased off the faces by ``relief``; the arm turns the
  whole hand about the key's axis (the line through the plate's centre, fixed in the robot base frame)
  by the operator's twist since the key was first gripped, θ_task, clipped to ±``turn_range`` (the
  lock's range: the hand never leans on the stop) and followed at up to ``turn_rate`` after
  ``close_time``;
- **release**: the tips open across the bow by ``open`` (palm frame: the hand turned with the key, so
  its faces are where they were in the palm), the arm stays where the grip left it;
- **re-grasp**: while the operator pinches again the tips close back onto the faces over the pinch
  ramp, index and middle first, then the thumb, and the next grip latches that pose, the arm turning
  on from where it is;
- **leave**: once the operator's hand is ``dock`` away from where it let go (or ``memory_time``
  after the grip), the hand lifts off the bow by ``lift`` and blends back into the operator's command
  about the key's centre, the fingers into the vector stage's pose; the key is forgotten.

Nothing here reads the object: only the retargeter's own commands and the operator's pinch.
Frames: arm commands (4, 4) in the robot base frame, tips in the palm frame (m); rad, s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import DegenerateTripodError
from dextwist.geometry.se3 import T_rotation_about_line, blend_about_point
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.intent.face_pinch import FacePinch, face_pinch, face_pinch_goals
from dextwist.pipeline.grip import GripConfig
from dextwist.pipeline.grip_tasks import KeyConfig
from dextwist.pipeline.strategies.base import (
    ArmTurn,
    EpisodeEnd,
    FreeFingers,
    JointCommand,
    LatchedGrip,
    StrategyFrame,
)
from dextwist.robot.model import RobotHand
from dextwist.robot.tip_ik import solve_tips


@dataclass
class KeyHold:
    """The key as the strategy holds it (latched at its first grip).

    Attributes:
        pinch: the plate's frame in the palm frame.
        q_closed: (k,) tripod joints of the face pinch (rad); q_held: (k,) the same eased off the faces
            by the relief; q_open: (k,) opened.
        axis, point: (3,) the key's axis and centre in the robot base frame.
        turned: the arm's turn of the key over the grips that ended (rad).
    """

    pinch: FacePinch
    q_closed: np.ndarray
    q_held: np.ndarray
    q_open: np.ndarray
    axis: np.ndarray
    point: np.ndarray
    turned: float = 0.0


class KeyStrategy:
    """Face pinch on a plate, turned by the arm (module docstring).

    Args:
        hand: the robot hand; tripod_idx: (k,) columns of q of the tripod joints.
        grip: the grip settings (``retreat_time``, ``arm_return_time``, ``memory_time``).
        key: the key strategy's own settings.
        t_ramp: the pinch ramp time (s): a re-grasp closes over it.
        T_mount_palm: (4, 4) the palm in the mount frame (the arm commands the mount).
    """

    name = "key"
    #: rad/s: how fast the fingers that do not grip move out of the way while a key is held
    CLEAR_RATE = 3.0
    #: IK passes of the face pinch (the plate moved toward the thumb by what it fell short)
    PLACE_PASSES = 4

    def __init__(
        self,
        hand: RobotHand,
        tripod_idx: np.ndarray,
        grip: GripConfig,
        key: KeyConfig,
        t_ramp: float,
        T_mount_palm: np.ndarray,
    ) -> None:
        self.hand, self.idx, self.g, self.k, self.t_ramp = hand, tripod_idx, grip, key, t_ramp
        self.free = FreeFingers(hand, tripod_idx, self.CLEAR_RATE)  # out of the lock's way
        self._thumb_cols = np.isin(tripod_idx, hand.finger_joints(("thumb",)))  # (k,) thumb's columns
        self._T_mount_palm = T_mount_palm
        self.reset()

    def reset(self) -> None:
        self.key: KeyHold | None = None
        self.phase = ""  # "grip", "open", "leave" ("" with no key)
        self.t = 0.0  # time in the phase (s)
        self.closing = 0.0  # the re-grasp's closing fraction
        self.theta_arm = 0.0  # the arm's turn in the grip under way (rad)
        self.T_start: np.ndarray | None = None  # arm command when the grip under way began
        self.T_end: np.ndarray | None = None  # arm command when the last grip ended
        self.T_live_end: np.ndarray | None = None  # the operator's command then
        self.q_from: np.ndarray | None = None  # tripod joints when the phase began
        self.free.reset()
        self.q_grip: np.ndarray | None = None  # (k,) the pose the grip under way latched
        self.last_arm: np.ndarray | None = None

    # ---- the face pinch ------------------------------------------------------------------------
    def form_pinch(
        self, q0: np.ndarray, axis_in_palm: np.ndarray
    ) -> tuple[FacePinch, np.ndarray, np.ndarray, np.ndarray]:
        """The plate's frame from the tripod of ``q0`` (n,) about ``axis_in_palm`` and the joints (n,)
        of the face pinch closed on it, eased off it by ``relief`` and opened by ``open``."""
        tips = self.hand.tips_in_palm(q0, TRIPOD_ROLES)
        fp = face_pinch(tips, axis_in_palm)
        half = 0.5 * self.k.pinch_gap + self.k.pad_radius
        q_closed = q0
        for _ in range(self.PLACE_PASSES):
            goal = face_pinch_goals(fp, half, self.k.spread)
            q_closed = solve_tips(self.hand, q0, goal, TRIPOD_ROLES, self.idx, 30, adaptive=True, tol=2e-4)
            P = self.hand.tips_in_palm(q_closed, TRIPOD_ROLES)
            # the thumb (the shortest reach) falls short across the plate: the plate moves toward it
            # and the fingers, which reach further, follow
            short = float((P[0] - goal[0]) @ fp.normal)
            if abs(short) < 5e-4:
                break
            fp = fp._replace(centre=fp.centre + short * fp.normal)
        fp = face_pinch(self.hand.tips_in_palm(q_closed, TRIPOD_ROLES), axis_in_palm)
        q_held = q_closed
        if self.k.relief > 0:
            goal = self._eased(fp, q_closed, self.k.relief)
            q_held = solve_tips(
                self.hand, q_closed, goal, TRIPOD_ROLES, self.idx, 20, adaptive=True, tol=5e-5
            )
        goal = self._eased(fp, q_closed, self.k.open)
        q_open = solve_tips(self.hand, q_closed, goal, TRIPOD_ROLES, self.idx, 30, adaptive=True, tol=5e-4)
        return fp, q_closed, q_held, q_open

    def _eased(self, fp: FacePinch, q_closed: np.ndarray, by: float) -> np.ndarray:
        """(3, 3) the closed pinch's tips (palm frame) moved ``by`` (m) off their faces, across the plate."""
        P = self.hand.tips_in_palm(q_closed, TRIPOD_ROLES)
        return P + by * np.array([fp.normal, -fp.normal, -fp.normal])

    # ---- the GripStrategy protocol -----------------------------------------------------------
    @property
    def engaged(self) -> bool:
        """A key is held, or the hand is between its grips (``phase``: ``open`` or ``leave``)."""
        return self.key is not None

    @property
    def ready(self) -> bool:
        """A grip may be latched: no key held, or the re-grasp has closed on it."""
        return self.key is None or (self.phase == "open" and self.closing >= 1.0)

    def latch_pose(self, f: StrategyFrame) -> np.ndarray:
        q = f.q_vector.copy()
        if self.key is None:
            tips = self.hand.tips_in_palm(q, TRIPOD_ROLES)
            n = np.cross(tips[1] - tips[0], tips[2] - tips[0])
            pn = np.asarray(self.hand.desc.palm_normal, dtype=float)
            axis = n if n @ pn >= 0 else -n
            try:
                self._formed = self.form_pinch(q, axis)
            except DegenerateTripodError:
                return q
            q[self.idx] = self._formed[1][self.idx]
            return q
        q[self.idx] = self.key.q_held  # (a re-grasp closes to the eased pinch)
        return q

    def begin(self, f: StrategyFrame, grip: LatchedGrip) -> None:
        if self.key is None:
            fp, q_closed, q_held, q_open = self._formed
            R, p = f.T_base_palm[:3, :3], f.T_base_palm[:3, 3]
            i = self.idx
            self.key = KeyHold(fp, q_closed[i], q_held[i], q_open[i], R @ fp.axis, R @ fp.centre + p)
            self.q_grip = self.key.q_closed
        else:
            self.q_grip = self.key.q_held
        self.phase, self.t, self.theta_arm = "grip", 0.0, 0.0
        self.T_start = np.array(f.T_sent, dtype=float)

    def during(self, f: StrategyFrame, grip: LatchedGrip) -> JointCommand:
        q = f.q_vector.copy()
        T = self.g.retreat_time
        s = min(1.0, (self.t + f.dt) / T) if T > 0 else 1.0  # eased off the faces by the relief
        q[self.idx] = self.q_grip + s * (self.key.q_held - self.q_grip)
        return JointCommand(self.free(q, f.dt, self.key is not None))

    def turn(self, f: StrategyFrame, grip: LatchedGrip, theta_fingers: float) -> ArmTurn:
        key, k = self.key, self.k
        self.t += f.dt
        # the operator's twist since the key was first gripped (what earlier grips turned included)
        total = f.theta_target + f.theta_carry + key.turned
        goal = float(np.clip(total, -k.turn_range, k.turn_range)) - key.turned - theta_fingers
        if self.t > k.close_time:
            step = k.turn_rate * f.dt
            self.theta_arm += float(np.clip(goal - self.theta_arm, -step, step))
        self.last_arm = T_rotation_about_line(key.axis, key.point, self.theta_arm) @ self.T_start
        return ArmTurn(self.theta_arm, self.last_arm)

    def end(self, f: StrategyFrame, episode: EpisodeEnd) -> None:
        if self.key is None or self.phase != "grip":
            return
        self.key.turned += self.theta_arm
        self.theta_arm = 0.0
        self.T_end = self.last_arm.copy() if self.last_arm is not None else np.array(f.T_sent, dtype=float)
        self.T_live_end = np.array(f.T_live, dtype=float)
        self.phase, self.t, self.closing = "open", 0.0, 0.0
        self.q_from = f.q_last[self.idx].copy()

    def between(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        if self.key is None:
            self.last_arm = None
            return self.free(f.q_vector, f.dt, self.key is not None), f.T_live
        self.t += f.dt
        if self.phase == "open":
            q, arm = self._opened(f)
        else:
            q, arm = self._leave(f)
        self.last_arm = arm if self.key is not None else None
        return self.free(q, f.dt, self.key is not None), arm

    def arm_command(self, T_live: np.ndarray) -> np.ndarray:
        """A frame without usable input: the last arm command while a key is held, else the operator's."""
        return T_live if self.last_arm is None else self.last_arm.copy()

    # ---- the phases between grips ------------------------------------------------------------
    def _opened(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        """Open across the bow, wait at the key, close again while the operator pinches."""
        key, g = self.key, self.g
        T = g.retreat_time
        s = min(1.0, self.t / T) if T > 0 else 1.0
        if f.pinch_engaged and s >= 1.0:
            self.closing = min(1.0, self.closing + (f.dt / self.t_ramp if self.t_ramp > 0 else 1.0))
        elif not f.pinch_engaged:
            self.closing = max(0.0, self.closing - (f.dt / self.t_ramp if self.t_ramp > 0 else 1.0))
        q_open = self.q_from + s * (key.q_open - self.q_from)
        q = f.q_vector.copy()
        # index and middle close over the first half of the ramp, onto the face they left (pressing
        # it on either side of the axis alike), the thumb over the second: a thumb arriving first
        # pushes the plate alone, turns it by 2-3° and the fingers then close on a turned plate
        # (measured: the thumb squeezing 80 N through the next grip)
        c = np.where(
            self._thumb_cols, np.clip(2.0 * self.closing - 1.0, 0.0, 1.0), min(1.0, 2.0 * self.closing)
        )
        q[self.idx] = q_open + c * (key.q_held - q_open)
        away = float(np.linalg.norm(f.T_live[:3, 3] - self.T_live_end[:3, 3]))
        if not f.pinch_engaged and (away > self.k.dock or self.t > g.memory_time):
            self.phase, self.t = "leave", 0.0
            self.q_from = q[self.idx].copy()
        return self.hand.clip(q), self.T_end.copy()

    def _leave(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        """Lift off the bow, then blend into the operator's command and the vector stage's pose."""
        key, g = self.key, self.g
        T = g.retreat_time
        lift = min(1.0, self.t / T) if T > 0 else 1.0
        T_lift = self.T_end.copy()
        T_lift[:3, 3] -= lift * self.k.lift * key.axis
        q = f.q_vector.copy()
        if lift < 1.0:
            q[self.idx] = self.q_from
            return self.hand.clip(q), T_lift
        tr = g.arm_return_time
        b = min(1.0, (self.t - T) / tr) if tr > 0 else 1.0
        q[self.idx] = (1.0 - b) * self.q_from + b * f.q_vector[self.idx]
        arm = blend_about_point(T_lift, f.T_live, key.point, b)
        if b >= 1.0:
            self.reset()
        return self.hand.clip(q), arm
