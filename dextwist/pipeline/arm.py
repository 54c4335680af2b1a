"""Arm command (design §3.10): T_cmd = T_headset_to_base · T_scale · T_palm_to_headset · T_palm_to_mount.

Translation is scaled relative to the palm position latched at the first frame, so the robot moves by
scaled increments; an optional extra rotation about a world axis through a point (the arm-assisted
twist) is applied on top.
"""

from __future__ import annotations

import numpy as np

from dextwist.arm_math import rotation_about  # noqa: F401 - re-exported
from dextwist.pipeline.config import ArmConfig


class ArmCommander:
    """Turns palm poses in the headset frame into robot-base poses of the hand's mounting frame."""

    def __init__(self, config: ArmConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._p0: np.ndarray | None = None
        self.last = np.array(self.config.T_headset_to_base @ self.config.T_palm_to_mount)

    def command(self, T_palm_to_headset: np.ndarray | None) -> np.ndarray:
        """(4, 4) command for this frame; ``None`` (palm unknown) holds the last command."""
        if T_palm_to_headset is None or not np.isfinite(T_palm_to_headset).all():
            return self.last.copy()
        c = self.config
        if self._p0 is None:
            self._p0 = T_palm_to_headset[:3, 3].copy()
        T = T_palm_to_headset.copy()
        T[:3, 3] = self._p0 + c.translation_scale * (T[:3, 3] - self._p0)
        self.last = c.T_headset_to_base @ T @ c.T_palm_to_mount
        return self.last.copy()
