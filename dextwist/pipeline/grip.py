"""Grip levers of the twist refinement (design §3.11, levers 2–4).

- closed-pinch latch: the closure reference comes from the operator's pinch (the object's size), not
  from whatever triangle the robot happens to have at activation;
- range-centred grip: before the gate opens, the pinch targets are turned against the expected
  turning direction (that of the previous grip), so the robot tripod starts where its turning range
  is centred on the turn to come;
- arm-assisted twist: what the tripod cannot turn (beyond a dead band) is turned by the arm, about the
  screw axis through the tripod centroid, while the fingers hold their grip;
- re-grasp: the last grip's screw axis is remembered (robot palm frame, moved with the arm command);
  released tips keep clear of it and the next pinch closes about it (:class:`GripMemory`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import ConfigError
from dextwist.geometry.elementwise import circumcentre_offset, circumcentre_offset_one
from dextwist.geometry.se3 import (  # noqa: F401 - re-exported: the rigid motions live in geometry.se3
    T_rotation_about_line,
    radial_offsets,
    rotate_pair_vectors,
    then_rotate_about_line,
)
from dextwist.pipeline.sections import check_choice, check_range

CLOSURE_REFS = ("robot", "human")
STRATEGIES = ("fingers", "ratchet", "key", "bolt")
DIRECTIONS = ("previous", "none")


@dataclass(frozen=True)
class GripConfig:
    """Levers 2–4, for every strategy (``[twist.grip]``). Angles in radians, times in seconds.

    Attributes:
        strategy: who turns the grip: ``fingers`` (the refinement turns the tripod joints, the arm
            takes what they cannot reach; settings in ``[twist.fingers]``) or ``ratchet``
            (:mod:`dextwist.pipeline.strategies.ratchet`: the tripod joints hold, the arm turns the
            whole grip about its screw axis, and the robot re-grasps where its last grip was;
            settings in ``[twist.ratchet]``) or ``key`` (:mod:`dextwist.pipeline.strategies.key_grip`:
            a face pinch on a plate, turned by the arm within the lock's range; ``[twist.key]``).
        closure_ref: ``robot`` (the robot tripod's closure at activation, the paper) or ``human``
            (the operator's tripod at activation, times ``vector.pinch.scaling``: a pinch sized for
            the object).
        prerotate: pre-rotation of the grip against the expected direction (0 = off).
        direction: how the expected direction is predicted: ``previous`` (sign of the previous grip's
            twist) or ``none``.
        arm_return_time: after a grip the arm's extra rotation returns to zero over this time.
        place_weight: re-grasp place (per m²; 0 = off): while the operator pinches, the vector stage
            closes the tripod about the screw axis of the last grip (latched at its activation, robot
            palm frame, carried through the arm command's motion since), so a re-grasp meets the
            object where it was left instead of pushing it round.
        clear_margin: release clearance (m; 0 = off): after a grip, while the operator is not pinching,
            the tripod tips keep at least this far outside the last grip's circle of tips (the
            cylinder about its screw axis), so released fingers do not drag the object back.
        clear_weight: weight of that clearance (per m²).
        clear_hold: the clearance keeps its full weight while the pinch weight ramps up and fades (at
            the same rate) only once it is full, so the tripod closes onto the last grip's axis from
            outside the clearance circle instead of fading it while it crosses in.
        memory_time: the last grip's axis is forgotten this long (s) after the grip ended.
        retreat: release retreat (m; 0 = off). When a grip ends, the tripod tips move from where the
            grip left them radially away from the grip's screw axis (first out to the grip's largest
            tip radius, then by this distance, and ``retreat_lift`` toward the palm, along −a_ref) over
            ``retreat_time``, then the tripod joints blend into the vector stage's pose over as long
            again. It replaces the ``fingers.release_time`` fade.
        retreat_lift: the retreat's part along the screw axis, toward the palm (m).
        retreat_time: the retreat's duration (s).
    """

    closure_ref: str = "robot"
    prerotate: float = 0.35
    direction: str = "previous"
    arm_return_time: float = 0.4
    place_weight: float = 30.0
    clear_margin: float = 0.01
    clear_weight: float = 300.0
    clear_hold: bool = False
    memory_time: float = 2.0
    retreat: float = 0.02
    retreat_lift: float = 0.0
    retreat_time: float = 0.15
    strategy: str = "fingers"

    def __post_init__(self) -> None:
        check_choice("twist.grip", "strategy", self.strategy, STRATEGIES)
        check_choice("twist.grip", "closure_ref", self.closure_ref, CLOSURE_REFS)
        check_choice("twist.grip", "direction", self.direction, DIRECTIONS)
        check_range("twist.grip", "prerotate", self.prerotate, -np.pi / 2, np.pi / 2)
        for k in ("arm_return_time", "place_weight", "clear_weight", "memory_time", "retreat_time"):
            check_range("twist.grip", k, getattr(self, k), 0.0)
        if not isinstance(self.clear_hold, bool):
            raise ConfigError(f"twist.grip.clear_hold must be true or false, got {self.clear_hold!r}")
        for k in ("clear_margin", "retreat", "retreat_lift"):
            check_range("twist.grip", k, getattr(self, k), 0.0, 0.05)


@dataclass(frozen=True)
class FingersConfig:
    """The ``fingers`` strategy's own settings (``[twist.fingers]``). Angles in rad, times in s.

    Attributes:
        arm_assist: hand the twist the tripod cannot make to the arm.
        arm_deadband: shortfall (rad) the fingers may leave before the arm takes over.
        release_time: without a retreat, the refinement's correction of the tripod joints fades out
            over this time after a grip instead of vanishing in one frame (which would flick the
            object back).
        resume_from_retreat: with a retreat, the vector stage's solves after the grip start (warm start
            and smoothing anchor) from the retreat pose (the tripod joints where the retreat goes, the
            other joints where the command was) instead of its own pose beside the grip. Mostly it is
            back there within a frame or two; where the operator's open hand fits two poses (the
            Allegro thumb beyond the object or on the hand's side of it) it settles in the one on the
            hand's side, which the clearance keeps off the object, and the straight joint path of the
            blend does not run the thumb into the object.
    """

    arm_assist: bool = True
    arm_deadband: float = 0.02
    release_time: float = 0.3
    resume_from_retreat: bool = True

    def __post_init__(self) -> None:
        for k in ("arm_assist", "resume_from_retreat"):
            if not isinstance(getattr(self, k), bool):
                raise ConfigError(f"twist.fingers.{k} must be true or false, got {getattr(self, k)!r}")
        check_range("twist.fingers", "arm_deadband", self.arm_deadband, 0.0)
        check_range("twist.fingers", "release_time", self.release_time, 0.0)


@dataclass(frozen=True)
class RatchetConfig:
    """The ``ratchet`` strategy's own settings (``[twist.ratchet]``), in metres.

    Attributes:
        lift: the release lifts the hand this far along −a_ref, off the object's palm-side face, while
            the arm returns; the re-grasp lowers it again as the tips close.
        dock: after a grip the arm returns to the grip's own pose (where the fingers re-grasp exactly
            as they held), not to the operator's, while the operator's live command would carry the
            grip's centre less than this far from it; beyond that, or ``grip.memory_time`` after the
            grip, the ratchet lets go and the arm follows the operator (0: never docked).
        relief: the held grip eases every tip this far radially out of the latched contact circle over
            the grip's first ``grip.retreat_time``: a position-servoed tip pressed into a rigid object
            presses with the hand's stiffness, not a chosen force (the Allegro thumb, pressing along
            its own length in some grips, at 40–110 N in simulation); the re-grasp still closes onto
            the latched contact points.
        arm_rate: the arm's turn of a grip follows the intent at most this fast (rad/s; 0: off), the
            rest carried to the next frames (the operators turn at up to 160°/s, 2.8 rad/s).
        arm_accel: and changes its speed at most this fast (rad/s²; 0: off): the intent steps by up
            to 16° in one frame after a repeated tracking frame, and the arm, carried with it, moved
            the mount 20–40 mm in one 30 Hz frame (:class:`~dextwist.pipeline.strategies.base.TurnFollower`).
        hold_axis: a docked re-grasp keeps the last grip's screw axis, centre and contact points as
            the memory instead of re-latching them from the re-grasp's own tips. Re-latched, the
            hold walked out of the rim by up to 0.25 mm per re-grasp (the relief and the re-grasp
            IK's error added up), and by the fourth grip a tip no longer touched: 6 mm of travel on
            the knob's tuning seeds.
        standoff: with ``hold_axis``, a docked re-grasp closes to this far radially outside the held
            contact points, and the grip, once on, closes the rest into the held (relieved) pose over
            ``grip.retreat_time``. A re-grasp that closes fully presses before the operator's grip is
            on and drags the object (Allegro cap, tuning seeds: worst idle 5.0° at 0.3 mm, 3.0° at
            0.4 mm, 2.1° at 0.5 mm). 0: the re-grasp closes onto them to ``tip_ik.IK_TOL`` and the
            relief eases its own tips (before round 12).
    """

    lift: float = 0.01
    dock: float = 0.03
    relief: float = 0.0002
    arm_rate: float = 6.0
    arm_accel: float = 80.0
    hold_axis: bool = True
    standoff: float = 0.0005

    def __post_init__(self) -> None:
        check_range("twist.ratchet", "lift", self.lift, 0.0, 0.05)
        check_range("twist.ratchet", "dock", self.dock, 0.0, 0.2)
        check_range("twist.ratchet", "relief", self.relief, 0.0, 0.005)
        check_range("twist.ratchet", "standoff", self.standoff, 0.0, 0.005)
        check_range("twist.ratchet", "arm_rate", self.arm_rate, 0.0)
        check_range("twist.ratchet", "arm_accel", self.arm_accel, 0.0)


def arm_share(shortfall: float, deadband: float) -> float:
    """The part (rad) of the fingers' shortfall that the arm turns: what exceeds the dead band."""
    if shortfall > deadband:
        return shortfall - deadband
    if shortfall < -deadband:
        return shortfall + deadband
    return 0.0


def circumcentre(P: np.ndarray) -> np.ndarray:
    """Centre (3,) of the circle through three points P (3, 3): where the screw axis of a round object
    held by the three tips passes (the centroid only coincides with it for an equilateral grip); NaN
    for collinear points."""
    P = np.asarray(P, dtype=float)
    return P[0] + circumcentre_offset(P)


def circumcentre_about(P: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """A point (3,) of the line along ``axis`` (3,) equidistant from the three points P (3, 3): the
    circumcentre of P projected on a plane ⊥ ``axis`` (through their mean), i.e. the axis of the one
    cylinder about ``axis`` that all three lie on. (The circumcentre of P itself lies in their own
    plane; with that plane tilted to the axis, a line along the axis through it passes 5–10 mm from
    the cylinder's on the LEAP hand, whose tips sit at different heights.)"""
    P = np.asarray(P, dtype=float)
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    return circumcentre(P - np.outer((P - P.mean(axis=0)) @ a, a))


@dataclass
class GripMemory:
    """The last grip's screw axis: where the object was left.

    Attributes:
        axis: (3,) unit screw axis a_ref in the robot palm frame at the grip's activation.
        point: (3,) a point of the axis (the tripod's circumcentre, m) in that palm frame.
        radius: mean distance (m) of the tripod tips from the axis at activation.
        T_base_palm: (4, 4) the commanded palm pose in the robot base frame at activation.
        t_end: timestamp (s) at which the grip ended (inf while it lasts).
        radius_max: the largest of those distances (m).

    ``axis``, ``point`` and ``T_base_palm`` are read once (the axis is kept in the base frame).
    """

    axis: np.ndarray
    point: np.ndarray
    radius: float
    T_base_palm: np.ndarray
    t_end: float = float("inf")
    radius_max: float = 0.0

    def __post_init__(self) -> None:
        R, p = self.T_base_palm[:3, :3], self.T_base_palm[:3, 3]
        self._axis_base = R @ self.axis  # the axis and its point in the robot base frame
        self._point_base = R @ self.point + p
        self._axis_base_list, self._point_base_list = self._axis_base.tolist(), self._point_base.tolist()

    def in_palm(self, T_base_palm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axis and point (robot palm frame) for the palm now at ``T_base_palm`` (4, 4, rigid): the
        object is assumed to stay where it was in the robot base frame."""
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), _ = T_base_palm.tolist()
        a0, a1, a2 = self._axis_base_list
        o0, o1, o2 = self._point_base_list
        o0, o1, o2 = o0 - px, o1 - py, o2 - pz
        # row vectors times R, summed in numpy's order (the same bits as ``v @ R``), on floats
        return (
            np.array(
                [
                    a0 * r00 + a1 * r10 + a2 * r20,
                    a0 * r01 + a1 * r11 + a2 * r21,
                    a0 * r02 + a1 * r12 + a2 * r22,
                ]
            ),
            np.array(
                [
                    o0 * r00 + o1 * r10 + o2 * r20,
                    o0 * r01 + o1 * r11 + o2 * r21,
                    o0 * r02 + o1 * r12 + o2 * r22,
                ]
            ),
        )


def centroid_offset(pair_vectors: np.ndarray) -> np.ndarray:
    """Centroid minus circumcentre (3,) of the tripod whose thumb→index and thumb→middle vectors are
    the first two rows of ``pair_vectors`` (m); zeros for a degenerate triangle. (On Python floats: it
    runs every frame on two 3-vectors.)"""
    u, v = pair_vectors[0].tolist(), pair_vectors[1].tolist()
    o = circumcentre_offset_one(u, v)
    if o is None:
        return np.zeros(3)
    return np.array([(u[0] + v[0]) / 3.0 - o[0], (u[1] + v[1]) / 3.0 - o[1], (u[2] + v[2]) / 3.0 - o[2]])
