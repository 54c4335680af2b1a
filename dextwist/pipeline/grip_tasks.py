"""Settings of the task grip strategies: the key's face pinch (``[twist.key]``,
:mod:`dextwist.pipeline.strategies.key_grip`) and the bolt's screw-following ratchet (``[twist.bolt]``,
:mod:`dextwist.pipeline.strategies.bolt_grip`). Metres, radians, seconds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import ConfigError
from dextwist.pipeline.sections import check_choice, check_range


@dataclass(frozen=True)
class KeyConfig:
    """The ``key`` strategy's own settings (``[twist.key]``, :mod:`dextwist.pipeline.strategies.key_grip`):
    the face pinch on a key's bow, turned by the arm. Metres, radians, seconds.

    Attributes:
        pinch_gap: the gap the pinch closes to between the thumb's tip sphere and the fingers' (the
            bow's thickness less the press).
        spread: the index and middle sphere centres this far apart along the bow's width.
        open: the release opens the pinch this far from the faces (each side), across the bow.
        turn_range: the largest turn of the key from where the first grip found it (its lock range,
            less a margin): the arm never turns the key beyond it, so the hand does not lean on the
            lock's stop.
        turn_rate: the arm's turn follows the operator's at up to this rate (rad/s; a grip latched
            late catches up at it).
        close_time: after a grip is latched the arm waits this long before it turns (the fingers
            close on the faces).
        dock: after a grip the arm stays where the grip left it (turned with the key) while the
            operator's hand stays within this distance of where it let go; beyond it, or
            ``grip.memory_time`` after the grip, the hand lifts off and follows the operator.
        lift: the hand lifts this far along −axis, off the bow, before it follows the operator.
        pad_radius: the radius of the fingertip pads (the role tips are their centres; the Allegro's
            and the LEAP hand's tip spheres: 12 mm).
        relief: the held pinch eases this far off each face over ``grip.retreat_time`` after it
            closed, and a re-grasp closes only to it: a position-servoed pinch a fraction of a
            millimetre off the key's own axis squeezes it at the hand's stiffness (measured: 80–200 N
            on the Allegro's thumb in a re-grasp).
    """

    pinch_gap: float = 0.001
    spread: float = 0.025
    open: float = 0.015
    turn_range: float = 1.536
    turn_rate: float = 6.0
    close_time: float = 0.05
    dock: float = 0.03
    lift: float = 0.012
    pad_radius: float = 0.012
    relief: float = 0.0004

    def __post_init__(self) -> None:
        check_range("twist.key", "pad_radius", self.pad_radius, 0.0, 0.05)
        check_range("twist.key", "relief", self.relief, 0.0, 0.005)
        check_range("twist.key", "pinch_gap", self.pinch_gap, 0.0, 0.02)
        check_range("twist.key", "spread", self.spread, 0.0, 0.06)
        check_range("twist.key", "open", self.open, 0.0, 0.05)
        check_range("twist.key", "turn_range", self.turn_range, 0.0, np.pi, lo_open=True)
        check_range("twist.key", "turn_rate", self.turn_rate, 0.0, lo_open=True)
        check_range("twist.key", "close_time", self.close_time, 0.0, 1.0)
        check_range("twist.key", "dock", self.dock, 0.0, 0.2)
        check_range("twist.key", "lift", self.lift, 0.0, 0.05)


@dataclass(frozen=True)
class BoltConfig:
    """The ``bolt`` strategy's own settings (``[twist.bolt]``): the ratchet whose grip follows a
    bolt's head along its axis as it turns (:mod:`dextwist.pipeline.strategies.bolt_grip`).

    Attributes:
        pitch: the thread's pitch (m per turn; M8 coarse 1.25 mm).
        thread: ``right`` (a turn counter-clockwise about the grip's screw axis, which points away
            from the palm, drives the head away from the palm) or ``left``.
        hold_axis: a docked re-grasp keeps the last grip's screw axis, centre and contact points
            (moved by its advance) instead of re-latching them from the re-grasp's own tips: a bolt's
            axis does not move, and re-latching adds each re-grasp's IK error to the memory.
        arm_rate: the arm's turn of a grip follows the intent at most this fast (rad/s; 0: off), the
            rest carried to the next frames: above the operators' 70–140°/s, below the frame-to-frame
            jitter of θ_task (up to 11° in a 30 Hz frame at 1 mm of tracking noise), whose jerks
            slipped the grip by 1–1.5° each (measured on ``bolt_drive`` tuning seeds 0–3: carried
            RMSE 10.6 / 16.0 / 3.3 / 7.0° without, 4.8 / 14.0 / 3.3 / 4.2° with 3 rad/s).
        relief: the held grip's relief (m) on a bolt, in place of ``[twist.ratchet] relief`` (None:
            that one).
        standoff: the re-grasp's standoff (m) on a bolt, in place of ``[twist.ratchet] standoff``;
            0: the re-grasp closes onto the remembered contact points (to ``tip_ik.IK_TOL``) and
            the relief eases its own tips, as before round 12. Measured on ``bolt_drive`` tuning
            seeds 4–7: RMSE 4.9° at 0, 8.4° with the ratchet's 0.5 mm (true 27.7 → 36.2°).
    """

    pitch: float = 0.00125
    thread: str = "right"
    hold_axis: bool = True
    arm_rate: float = 3.0
    relief: float | None = None
    standoff: float = 0.0

    def __post_init__(self) -> None:
        check_range("twist.bolt", "pitch", self.pitch, 0.0, 0.01, lo_open=True)
        check_choice("twist.bolt", "thread", self.thread, ("right", "left"))
        check_range("twist.bolt", "arm_rate", self.arm_rate, 0.0)
        if self.relief is not None:
            check_range("twist.bolt", "relief", self.relief, 0.0, 0.005)
        check_range("twist.bolt", "standoff", self.standoff, 0.0, 0.005)
        if not isinstance(self.hold_axis, bool):
            raise ConfigError(f"twist.bolt.hold_axis must be true or false, got {self.hold_axis!r}")

    @property
    def lead(self) -> float:
        """Signed advance (m) along the screw axis per radian turned about it."""
        return (1.0 if self.thread == "right" else -1.0) * self.pitch / (2.0 * np.pi)
