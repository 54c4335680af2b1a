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

from dextwist.arm_math import rotation_rows
from dextwist.errors import ConfigError
from dextwist.geometry.elementwise import circumcentre_offset, circumcentre_offset_one

CLOSURE_REFS = ("robot", "human")
STRATEGIES = ("fingers", "ratchet")
DIRECTIONS = ("previous", "none")


@dataclass(frozen=True)
class GripConfig:
    """Levers 2–4. Angles in radians, times in seconds.

    Attributes:
        closure_ref: ``robot`` (the robot tripod's closure at activation, the paper) or ``human``
            (the operator's tripod at activation, times ``vector.pinch.scaling``: a pinch sized for
            the object).
        prerotate: pre-rotation of the grip against the expected direction (0 = off).
        direction: how the expected direction is predicted: ``previous`` (sign of the previous grip's
            twist) or ``none``.
        arm_assist: hand the twist the tripod cannot make to the arm.
        arm_deadband: shortfall (rad) the fingers may leave before the arm takes over.
        arm_return_time: after a grip the arm's extra rotation returns to zero over this time.
        release_time: after a grip the refinement's correction of the tripod joints fades out over
            this time instead of vanishing in one frame (which would flick the object back).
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
            again. It replaces the ``release_time`` fade.
        retreat_lift: the retreat's part along the screw axis, toward the palm (m).
        retreat_time: the retreat's duration (s).
        resume_from_retreat: with a retreat, the vector stage's solves after the grip start (warm start
            and smoothing anchor) from the retreat pose (the tripod joints where the retreat goes, the
            other joints where the command was) instead of its own pose beside the grip. Mostly it is
            back there within a frame or two; where the operator's open hand fits two poses (the
            Allegro thumb beyond the object or on the hand's side of it) it settles in the one on the
            hand's side, which the clearance keeps off the object, and the straight joint path of the
            blend no longer runs the thumb into the object.
        strategy: who turns the grip: ``fingers`` (the refinement turns the tripod joints, the arm
            takes what they cannot reach) or ``ratchet`` (:mod:`dextwist.pipeline.ratchet`: the
            tripod joints hold, the arm turns the whole grip about its screw axis, and the robot
            re-grasps where its last grip was).
        ratchet_lift: the ratchet's release lifts the hand this far (m) along −a_ref, off the object's
            palm-side face, while the arm returns; the re-grasp lowers it again as the tips close.
        ratchet_dock: after a ratchet grip the arm returns to the grip's own pose (where the fingers
            re-grasp exactly as they held), not to the operator's, while the operator's live command
            would carry the grip's centre less than this far (m) from it; beyond that, or
            ``memory_time`` after the grip, the ratchet lets go and the arm follows the operator (0:
            never docked).
        ratchet_relief: the ratchet's held grip eases every tip this far (m) radially out of the
            latched contact circle over the grip's first ``retreat_time``: a position-servoed tip
            pressed into a rigid object presses with the hand's stiffness, not a chosen force (the
            Allegro thumb, pressing along its own length in some grips, at 40–110 N in simulation);
            the re-grasp still closes onto the latched contact points.
    """

    closure_ref: str = "robot"
    prerotate: float = 0.35
    direction: str = "previous"
    arm_assist: bool = True
    arm_deadband: float = 0.02
    arm_return_time: float = 0.4
    release_time: float = 0.3
    place_weight: float = 30.0
    clear_margin: float = 0.01
    clear_weight: float = 300.0
    clear_hold: bool = False
    memory_time: float = 2.0
    retreat: float = 0.02
    retreat_lift: float = 0.0
    retreat_time: float = 0.15
    resume_from_retreat: bool = True
    strategy: str = "fingers"
    ratchet_lift: float = 0.01
    ratchet_dock: float = 0.03
    ratchet_relief: float = 0.0004

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGIES:
            raise ConfigError(f"grip.strategy must be one of {STRATEGIES}, got {self.strategy!r}")
        if self.closure_ref not in CLOSURE_REFS:
            raise ConfigError(f"grip.closure_ref must be one of {CLOSURE_REFS}, got {self.closure_ref!r}")
        if self.direction not in DIRECTIONS:
            raise ConfigError(f"grip.direction must be one of {DIRECTIONS}, got {self.direction!r}")
        if (
            self.arm_deadband < 0
            or self.arm_return_time < 0
            or self.release_time < 0
            or abs(self.prerotate) > np.pi / 2
        ):
            raise ConfigError(
                "grip: need arm_deadband, arm_return_time, release_time ≥ 0 and |prerotate| ≤ π/2"
            )
        nonneg = (
            "place_weight",
            "clear_margin",
            "clear_weight",
            "memory_time",
            "retreat_lift",
            "retreat_time",
        )
        for k in nonneg:
            if not getattr(self, k) >= 0:
                raise ConfigError(f"grip.{k} must be ≥ 0, got {getattr(self, k)!r}")
        for k in ("resume_from_retreat", "clear_hold"):
            if not isinstance(getattr(self, k), bool):
                raise ConfigError(f"grip.{k} must be true or false, got {getattr(self, k)!r}")
        if not 0.0 <= self.ratchet_relief <= 0.005:
            raise ConfigError(f"grip.ratchet_relief must be in [0, 0.005] m, got {self.ratchet_relief!r}")
        if not 0.0 <= self.ratchet_dock <= 0.2:
            raise ConfigError(f"grip.ratchet_dock must be in [0, 0.2] m, got {self.ratchet_dock!r}")
        for k in ("clear_margin", "retreat", "retreat_lift", "ratchet_lift"):
            if not 0.0 <= getattr(self, k) <= 0.05:
                raise ConfigError(f"grip.{k} must be in [0, 0.05] m, got {getattr(self, k)!r}")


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


def radial_offsets(P: np.ndarray, axis: np.ndarray, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (k, 3) of points P (k, 3) from the line through ``point`` along unit ``axis``, taken
    across the axis, and their lengths (k,) (m)."""
    d = P - point
    radial = d - np.outer(d @ axis, axis)
    return radial, np.linalg.norm(radial, axis=1)


def T_rotation_about_line(axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """(4, 4) rotation by ``angle`` about the line through ``point`` along unit ``axis``."""
    return then_rotate_about_line(_EYE4, axis, point, angle)


def then_rotate_about_line(T: np.ndarray, axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """``T @ T_rotation_about_line(axis, point, angle)`` (4, 4) for ``T`` (4, 4) with last row
    (0, 0, 0, 1): the rotation about the line (given in T's moving frame) applied after T. On Python
    floats (it runs every frame of a grip, where numpy's per-call overhead would dominate)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_rows(axis, angle)
    px, py, pz = point.tolist()
    tx = px - (r00 * px + r01 * py + r02 * pz)  # the rotation's translation p − R p
    ty = py - (r10 * px + r11 * py + r12 * pz)
    tz = pz - (r20 * px + r21 * py + r22 * pz)
    out = []
    for a0, a1, a2, a3 in T.tolist()[:3]:
        out.append(
            (
                a0 * r00 + a1 * r10 + a2 * r20,
                a0 * r01 + a1 * r11 + a2 * r21,
                a0 * r02 + a1 * r12 + a2 * r22,
                a0 * tx + a1 * ty + a2 * tz + a3,
            )
        )
    out.append((0.0, 0.0, 0.0, 1.0))
    return np.array(out)


def rotate_pair_vectors(u: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Tip-to-tip vectors (k, 3) turned by ``angle`` about ``axis`` (the grip's pre-rotation)."""
    if angle == 0.0:
        return u
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_rows(axis, angle)
    return np.array(
        [
            (r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z, r20 * x + r21 * y + r22 * z)
            for x, y, z in u.tolist()
        ]
    ).reshape(u.shape)


_EYE4 = np.eye(4)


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
