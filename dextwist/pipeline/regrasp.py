"""The grip levers that act on the vector stage, whatever the strategy (design §3.11, levers 2–4):

- the **pre-rotation** of the pinch targets against the expected turning direction (that of the
  previous grip), applied once the operator's pinch has let go;
- the **grip memory**: the last grip's screw axis (robot base frame), from which the vector stage's
  re-grasp terms are set: the *place* term while the operator pinches (the next grip closes about the
  last one's axis), the *clearance* after a grip while they do not (released tips keep clear of it);
- the **release retreat** target: tripod joints whose tips are moved radially away from that axis.

Frames: the robot palm frame for tips and axes, the robot base frame for ``T_base_palm`` (4, 4).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from dextwist.geometry.se3 import radial_offsets, rotate_pair_vectors
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.vector import VectorObjective
from dextwist.pipeline.grip import GripConfig, GripMemory, centroid_offset
from dextwist.pipeline.pinch import PinchConfig
from dextwist.pipeline.strategies.base import LatchedGrip
from dextwist.robot.model import RobotHand
from dextwist.robot.tip_ik import solve_tips


class Retreat(NamedTuple):
    """Tripod joints (k,) where a grip left them and where they retreat to (rad), and the time (s)
    since the retreat started (or since the fingers were let go, for the ratchet)."""

    q_from: np.ndarray
    q_to: np.ndarray
    t: float = 0.0


def _ramp(w: float, goal: float, full: float, dt: float, t_ramp: float) -> float:
    step = full * dt / t_ramp
    return w + max(-step, min(step, goal - w))


class RegraspLevers:
    """Pre-rotation and grip memory between frames.

    Attributes:
        memory: the last grip's axis (None before the first grip and ``memory_time`` after one).
        w_place, w_clear: the ramped weights (per m²) of the place and clearance terms in force.
        prerotation: the pre-rotation (rad) of the pinch targets in force.
    """

    def __init__(self, grip: GripConfig, pinch: PinchConfig) -> None:
        self.g, self.pinch = grip, pinch
        self.reset()

    def reset(self) -> None:
        self.direction = 0.0  # expected turning direction for the next grip (+1, −1, 0)
        self.prerotation = 0.0
        self._prerotation_next = 0.0  # ... for the next grip, applied once the pinch let go
        self.memory: GripMemory | None = None
        self._memory_before: GripMemory | None = None  # the memory before the grip last latched
        self.w_place = 0.0
        self.w_clear = 0.0

    def pinch_target(self, pinch_target: np.ndarray, n_tripod: np.ndarray, engaged: bool) -> np.ndarray:
        """The pinch targets (K, 3) of a frame, turned by the pre-rotation in force about the human
        tripod's normal ``n_tripod`` (3,) (robot palm axes). Once the fingers have let go
        (``engaged`` false) the next grip's pre-rotation comes into force."""
        if not engaged:
            self.prerotation = self._prerotation_next
        if self.prerotation != 0.0 and math.isfinite(n_tripod[0]):
            return rotate_pair_vectors(pinch_target, n_tripod, self.prerotation)
        return pinch_target

    def set_terms(
        self,
        obj: VectorObjective,
        pinch_target: np.ndarray,
        pinch_fraction: float,
        dt: float,
        t: float,
        latched: bool,
        T_base_palm: np.ndarray,
    ) -> None:
        """Set the vector objective's re-grasp terms for a frame at time ``t`` (s): the place term
        while the operator pinches, the clearance after a grip while they do not; both ramp with
        ``pinch_fraction`` ∈ [0, 1] (the pinch weight's share of its full value), and at most at
        ``weight / pinch.t_ramp`` per second."""
        g = self.g
        mem = self.memory
        if mem is not None and t - mem.t_end > g.memory_time:
            mem = self.memory = None
        if not obj.has_grip_rows:
            return
        frac = pinch_fraction
        place_goal = g.place_weight * frac if mem is not None else 0.0
        released = mem is not None and not latched and math.isfinite(mem.t_end)
        # the clearance fades as the operator closes, or (clear_hold) only once the pinch weight is full
        fade = (0.0 if frac < 1.0 else 1.0) if g.clear_hold else frac
        clear_goal = g.clear_weight * (1.0 - fade) if released and g.clear_margin > 0 else 0.0
        t_ramp = max(self.pinch.t_ramp, 1e-3)
        self.w_place = _ramp(self.w_place, place_goal, g.place_weight, dt, t_ramp)
        self.w_clear = _ramp(self.w_clear, clear_goal, g.clear_weight, dt, t_ramp)
        if mem is None:
            self.w_place = self.w_clear = 0.0
            obj.set_grip_terms(None, None)
            return
        a, o = mem.in_palm(T_base_palm)
        place = (a, o + centroid_offset(pinch_target), self.w_place) if self.w_place > 0 else None
        clear = (a, o, mem.radius + g.clear_margin, self.w_clear) if self.w_clear > 0 else None
        obj.set_grip_terms(place, clear)

    def remember(self, grip: LatchedGrip) -> None:
        """A grip was latched: its axis becomes the memory."""
        self._memory_before = self.memory
        _, rho = radial_offsets(grip.tips, grip.axis, grip.centre)
        self.memory = GripMemory(
            grip.axis.copy(),
            grip.centre.copy(),
            float(np.mean(rho)),
            grip.T_base_palm.copy(),
            radius_max=float(np.max(rho)),
        )

    def forget(self) -> None:
        """The grip just latched was a hover, not a grip: the memory is the one before it."""
        self.memory = self._memory_before

    def grip_ended(self, theta: float, t_end: float) -> None:
        """A grip that turned by ``theta`` (rad, fingers and arm) ended at ``t_end`` (s)."""
        g = self.g
        if g.direction == "previous" and abs(theta) > np.radians(5.0):
            self.direction = float(np.sign(theta))
        self._prerotation_next = -self.direction * g.prerotate
        if self.memory is not None:
            self.memory.t_end = t_end

    def retreat(
        self,
        hand: RobotHand,
        idx: np.ndarray,
        q_end: np.ndarray,
        T_base_palm: np.ndarray,
        adaptive: bool = False,
    ) -> Retreat:
        """The release retreat from the grip's last command ``q_end`` (n,): tips (palm frame now at
        ``T_base_palm``) moved radially away from the remembered axis, first out to the grip's largest
        tip radius, then by ``retreat``, and along −a by ``retreat_lift`` (m); found by the tip IK (to
        within ``tip_ik.IK_TOL``, or the closest the joint limits let them come)."""
        g, mem = self.g, self.memory
        a, o = mem.in_palm(T_base_palm)
        tips = hand.tips_in_palm(q_end, TRIPOD_ROLES)
        radial, rho = radial_offsets(tips, a, o)
        u = radial / np.maximum(rho, 1e-9)[:, None]
        goal = tips + (np.maximum(rho, mem.radius_max) - rho + g.retreat)[:, None] * u - g.retreat_lift * a
        q = solve_tips(hand, q_end, goal, TRIPOD_ROLES, idx, 20 if adaptive else 8, adaptive=adaptive)
        return Retreat(q_end[idx].copy(), q[idx].copy(), 0.0)
