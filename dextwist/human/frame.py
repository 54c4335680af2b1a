"""`HandFrame`: one tracked human hand at one instant, the pipeline's input."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import InputError, LayoutError
from dextwist.human.layouts import Layout, get_layout
from dextwist.human.units import warn_if_implausible
from dextwist.validation import as_array, as_choice, as_number, check_confidence

HANDS = ("right", "left")
FRAMES = ("world", "wrist")


@dataclass(frozen=True)
class HandFrame:
    """Keypoints of one hand at one time.

    Attributes:
        keypoints: (J, 3) metres, in ``frame`` (``world``: the headset/world frame, z up;
            ``wrist``: relative to the wrist pose). NaN rows mark missing keypoints.
        layout: the keypoint layout (see :mod:`dextwist.human.layouts`).
        timestamp: seconds.
        hand: ``right`` or ``left``.
        T_wrist_to_world: optional (4, 4) wrist pose in the world frame.
        frame: ``world`` or ``wrist``: the frame of ``keypoints``.
        confidence: optional (J,) in [0, 1]; keypoints under the pipeline's threshold count as missing.

    Raises :class:`~dextwist.errors.InputError` (wrong type or value) or
    :class:`~dextwist.errors.LayoutError` (wrong shape) naming the field; warns
    (:class:`~dextwist.human.units.UnitWarning`) when the hand is too large for metres.
    """

    keypoints: np.ndarray
    layout: Layout
    timestamp: float
    hand: str = "right"
    T_wrist_to_world: np.ndarray | None = None
    frame: str = "world"
    confidence: np.ndarray | None = None

    def __post_init__(self) -> None:
        layout = get_layout(self.layout)
        object.__setattr__(self, "layout", layout)
        kp = as_array(
            self.keypoints,
            "keypoints",
            (layout.n, 3),
            where="HandFrame",
            shape_error=LayoutError,
            shape_hint=f"({layout.n}, 3) for layout {layout.name!r}",
        )
        object.__setattr__(self, "keypoints", kp)
        as_choice(self.hand, "hand", HANDS, where="HandFrame")
        as_choice(self.frame, "frame", FRAMES, where="HandFrame")
        object.__setattr__(
            self, "timestamp", as_number(self.timestamp, "timestamp", where="HandFrame", unit="s")
        )
        if self.T_wrist_to_world is not None:
            T = as_array(self.T_wrist_to_world, "T_wrist_to_world", (4, 4), where="HandFrame")
            object.__setattr__(self, "T_wrist_to_world", T)
        if self.confidence is not None:
            c = as_array(
                self.confidence, "confidence", (layout.n,), where="HandFrame", shape_error=LayoutError
            )
            object.__setattr__(self, "confidence", check_confidence(c, where="HandFrame"))
        warn_if_implausible(kp, layout, "HandFrame")

    def keypoints_in_world(self) -> np.ndarray:
        """(J, 3) keypoints in the world frame (needs the wrist pose when ``frame == 'wrist'``)."""
        if self.frame == "world":
            return self.keypoints
        if self.T_wrist_to_world is None:
            raise InputError("keypoints are in the wrist frame and the frame has no wrist pose")
        T = self.T_wrist_to_world
        return self.keypoints @ T[:3, :3].T + T[:3, 3]

    def keypoints_in_wrist(self) -> np.ndarray:
        """(J, 3) keypoints relative to the wrist pose (world keypoints need the wrist pose)."""
        if self.frame == "wrist":
            return self.keypoints
        if self.T_wrist_to_world is None:
            raise InputError("keypoints are in the world frame and the frame has no wrist pose")
        T = self.T_wrist_to_world
        return (self.keypoints - T[:3, 3]) @ T[:3, :3]

    def valid_mask(self, min_confidence: float = 0.0) -> np.ndarray:
        """(J,) bool: keypoints that are finite and, if confidence is given, at least ``min_confidence``."""
        ok = np.isfinite(self.keypoints.sum(axis=1))
        if self.confidence is not None:
            ok &= self.confidence >= min_confidence  # NaN confidence compares False
        return ok

    @property
    def world_available(self) -> bool:
        """True when world-frame keypoints can be had (for the arm command)."""
        return self.frame == "world" or self.T_wrist_to_world is not None
