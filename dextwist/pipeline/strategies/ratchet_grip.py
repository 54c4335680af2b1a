"""Wrist ratchet (design §3.11, ``twist.grip.strategy = "ratchet"``): the arm turns the grip, the
fingers hold it, and the robot re-grasps where its last grip was.

On a hand whose fingertips are spheres, a tripod turned by its finger joints rolls its spheres on the
object and turns it by up to (R + r)/R times the tripod's turn; a tripod turned rigidly does not roll.
The ratchet turns it rigidly:

- **grip** (gate on): the tripod joints hold their pose at activation and the arm command is held at
  its pose at activation, turned by θ_target about the grip's screw axis (the line through the tripod
  tips' circumcentre along a_ref, fixed in the robot base frame, where a round object's axis is);
- **release**: the tips first retreat radially (the retargeter's release retreat); then the arm goes
  back to following the operator, turning about the object's centre so that the open tips keep their
  distance from its axis;
- **re-grasp**: the tips wait open, radially outside the remembered grip's contact points (kept in the
  robot base frame), and close onto them as the operator pinches again; the next activation latches
  that pose. The re-grasp forgets the grip ``memory_time`` after it ended (the fingers then follow the
  vector stage again).

Everything here reads the retargeter's own commands and the operator's pinch; nothing reads an object.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dextwist.geometry.se3 import (
    T_rotation_about_line,
    blend_about_point,
    radial_offsets,
)


@dataclass
class RatchetGrip:
    """One grip of the ratchet, latched at activation (robot base frame unless said).

    Attributes:
        T_arm: (4, 4) arm command at activation.
        axis, point: (3,) the grip's screw axis and a point of it (the tips' circumcentre).
        q_tripod: (k,) tripod joints at activation (rad).
        tips: (3, 3) tripod tips at activation (m).
    """

    T_arm: np.ndarray
    axis: np.ndarray
    point: np.ndarray
    q_tripod: np.ndarray
    tips: np.ndarray
    T_end: np.ndarray | None = None  # arm command when the grip ended (or when it undocked)
    t_since_end: float = 0.0
    docked: bool = True  # the arm returns to the grip's pose (T_arm), not to the operator's
    q_relieved: np.ndarray | None = None  # (k,) the held pose with the tips eased out (ratchet.relief)
    t_held: float = 0.0  # time since activation (s)
    t_beyond: float = 0.0  # how long (s) the operator's live command has been beyond the dock, in a row
    lift_end: float | None = None  # the lift of T_end (None: it is lifted by the release)
    _open: np.ndarray = field(default=None, repr=False)  # (3, 3) unit radial directions of the tips

    def __post_init__(self) -> None:
        radial, rho = radial_offsets(self.tips, self.axis, self.point)
        self._open = radial / np.maximum(rho, 1e-9)[:, None]

    @property
    def q_held(self) -> np.ndarray:
        """(k,) the tripod joints the grip holds once eased in (rad): relieved, else latched."""
        return self.q_tripod if self.q_relieved is None else self.q_relieved

    def arm_turned(self, theta: float) -> np.ndarray:
        """(4, 4) arm command of the grip turned by ``theta`` (rad) about its screw axis."""
        return T_rotation_about_line(self.axis, self.point, theta) @ self.T_arm

    def end(self, theta: float, docked: bool) -> None:
        """The grip ended with the arm turned by ``theta`` (rad); ``docked``: come back to it."""
        self.T_end = self.arm_turned(theta)
        self.t_since_end = 0.0
        self.docked = docked
        self.lift_end = None

    def end_hover(self, theta: float, hold: float) -> None:
        """The grip held nothing (a hover, ``EpisodeEnd.hover``): it ends with the arm turned by
        ``theta`` (rad) and without a release (no retreat of ``hold`` s, no lift): the return to the
        operator's live command starts at once, as after an undock."""
        self.end(theta, docked=False)
        self.t_since_end, self.lift_end = 2.0 * hold, 0.0

    def lifted(self, T: np.ndarray, lift: float) -> np.ndarray:
        """(4, 4) ``T`` moved by ``lift`` (m) along −axis."""
        T = T.copy()
        T[:3, 3] -= lift * self.axis
        return T

    def offset_from_dock(self, T_live: np.ndarray) -> float:
        """How far (m) the operator's live arm command ``T_live`` would carry the grip's centre from
        where it is: the hand point at ``point`` under ``T_arm``, seen under ``T_live``."""
        R, p = self.T_arm[:3, :3], self.T_arm[:3, 3]
        x_hand = R.T @ (self.point - p)
        return float(np.linalg.norm(T_live[:3, :3] @ x_hand + T_live[:3, 3] - self.point))

    def undock(self, T_now: np.ndarray, hold: float) -> None:
        """Stop holding the arm at the grip and give the re-grasp up: the arm blends from the command
        ``T_now`` into the operator's live one (the return phase starts again). During the release
        (the first ``2 · hold`` s: the tips open, then the hand lifts) the release goes on as it was:
        the hand leaves the object only once the tips are open and it is lifted."""
        self.docked = False
        if self.t_since_end < 2.0 * hold:
            return
        self.T_end = np.array(T_now, dtype=float)
        self.t_since_end = 2.0 * hold
        self.lift_end = 0.0

    def arm_after(
        self, T_live: np.ndarray, hold: float, return_time: float, lift: float, closing: float
    ) -> tuple[np.ndarray, str]:
        """Arm command after the grip and the phase: ``retreat`` (held while the tips retreat,
        ``hold`` s, then lifted by ``lift`` m along −axis over as long again), ``return`` (blended
        about the grip's centre over ``return_time`` s into the dock: the grip's own arm pose while
        docked, else the operator's live ``T_live``), then ``regrasp`` (at the dock, lowered as the
        tips close: ``closing`` ∈ [0, 1])."""
        target = self.T_arm if self.docked else T_live
        lift_end = lift if self.lift_end is None else self.lift_end
        t = self.t_since_end
        if t < hold:  # the tips open radially first (a lift would drag a pressed tip along the object)
            return self.T_end.copy(), "retreat"
        if t < 2.0 * hold:
            return self.lifted(self.T_end, lift_end * (t / hold - 1.0)), "retreat"
        s = (t - 2.0 * hold) / return_time if return_time > 0 else 1.0
        if s < 1.0:
            T_lift = self.lifted(target, lift if self.docked else 0.0)
            return blend_about_point(self.lifted(self.T_end, lift_end), T_lift, self.point, s), "return"
        if not self.docked:
            return T_live, "undocked"
        return self.lifted(target, (1.0 - closing) * lift), "regrasp"

    def regrasp_tips(
        self, T_base_palm: np.ndarray, closing: float, open_by: float, standoff: float = 0.0
    ) -> np.ndarray:
        """(3, 3) tip goals in the palm now at ``T_base_palm``: the grip's contact points, moved
        radially outward by ``(1 − closing) · open_by + standoff`` (m)."""
        goal = self.tips + ((1.0 - closing) * open_by + standoff) * self._open
        R, p = T_base_palm[:3, :3], T_base_palm[:3, 3]
        return (goal - p) @ R


def grip_in_base(
    T_arm: np.ndarray,
    T_base_palm: np.ndarray,
    axis_in_palm: np.ndarray,
    point_in_palm: np.ndarray,
    q_tripod: np.ndarray,
    tips_in_palm: np.ndarray,
) -> RatchetGrip:
    """A :class:`RatchetGrip` from the palm-frame quantities of an activation and the palm's pose."""
    R, p = T_base_palm[:3, :3], T_base_palm[:3, 3]
    return RatchetGrip(
        T_arm=np.array(T_arm, dtype=float),
        axis=R @ axis_in_palm,
        point=R @ point_in_palm + p,
        q_tripod=np.array(q_tripod, dtype=float),
        tips=tips_in_palm @ R.T + p,
    )
