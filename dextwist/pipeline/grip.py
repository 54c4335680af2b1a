"""Grip levers of the twist refinement (design §3.11, levers 2–4).

- closed-pinch latch: the closure reference comes from the operator's pinch (the object's size), not
  from whatever triangle the robot happens to have at activation;
- range-centred grip: before the gate opens, the pinch targets are turned against the expected
  turning direction (that of the previous grip), so the robot tripod starts where its turning range
  is centred on the turn to come;
- arm-assisted twist: what the tripod cannot turn (beyond a dead band) is turned by the arm, about the
  screw axis through the tripod centroid, while the fingers hold their grip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.arm_math import rotation_about
from dextwist.errors import ConfigError

CLOSURE_REFS = ("robot", "human")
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
    """

    closure_ref: str = "robot"
    prerotate: float = 0.35
    direction: str = "previous"
    arm_assist: bool = True
    arm_deadband: float = 0.02
    arm_return_time: float = 0.4
    release_time: float = 0.3

    def __post_init__(self) -> None:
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


def arm_share(shortfall: float, deadband: float) -> float:
    """The part (rad) of the fingers' shortfall that the arm turns: what exceeds the dead band."""
    if shortfall > deadband:
        return shortfall - deadband
    if shortfall < -deadband:
        return shortfall + deadband
    return 0.0


def circumcentre(P: np.ndarray) -> np.ndarray:
    """Centre (3,) of the circle through three points P (3, 3): where the screw axis of a round object
    held by the three tips passes (the centroid only coincides with it for an equilateral grip)."""
    a, b, c = P
    u, v = b - a, c - a
    w = np.cross(u, v)
    return a + (np.cross(w, u) * (v @ v) + np.cross(v, w) * (u @ u)) / (2.0 * (w @ w))


def T_rotation_about_line(axis: np.ndarray, point: np.ndarray, angle: float) -> np.ndarray:
    """(4, 4) rotation by ``angle`` about the line through ``point`` along unit ``axis``."""
    T = np.eye(4)
    R = rotation_about(axis, angle)
    T[:3, :3] = R
    T[:3, 3] = point - R @ point
    return T


def rotate_pair_vectors(u: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Tip-to-tip vectors (k, 3) turned by ``angle`` about ``axis`` (the grip's pre-rotation)."""
    if angle == 0.0:
        return u
    return u @ rotation_about(axis, angle).T
