"""`HandFrame`: one tracked human hand at one instant, the pipeline's input."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import InputError, LayoutError
from dextwist.human.layouts import Layout, get_layout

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
        kp = np.asarray(self.keypoints, dtype=float)
        if kp.shape != (layout.n, 3):
            raise LayoutError(
                f"keypoints of layout {layout.name!r} must have shape ({layout.n}, 3), got {kp.shape}"
            )
        object.__setattr__(self, "keypoints", kp)
        if self.hand not in HANDS:
            raise InputError(f"hand must be one of {HANDS}, got {self.hand!r}")
        if self.frame not in FRAMES:
            raise InputError(f"frame must be one of {FRAMES}, got {self.frame!r}")
        if not np.isfinite(self.timestamp):
            raise InputError(f"timestamp must be finite, got {self.timestamp!r}")
        object.__setattr__(self, "timestamp", float(self.timestamp))
        if self.T_wrist_to_world is not None:
            T = np.asarray(self.T_wrist_to_world, dtype=float)
            if T.shape != (4, 4):
                raise InputError(f"T_wrist_to_world must have shape (4, 4), got {T.shape}")
            object.__setattr__(self, "T_wrist_to_world", T)
        elif self.frame == "wrist":
            pass  # wrist-frame keypoints without a wrist pose: usable for the hand, not for the arm
        if self.confidence is not None:
            c = np.asarray(self.confidence, dtype=float)
            if c.shape != (layout.n,):
                raise LayoutError(f"confidence must have shape ({layout.n},), got {c.shape}")
            object.__setattr__(self, "confidence", c)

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
