"""Arm command (design §3.10): T_cmd = T_headset_to_base · T_scale · T_palm_to_headset · T_palm_to_mount.

Translation is scaled relative to the palm position latched at the first frame, so the robot moves by
scaled increments; an optional extra rotation about a world axis through a point (the arm-assisted
twist) is applied on top.
"""

from __future__ import annotations

import numpy as np

from dextwist.arm_math import (
    rigid_or_none,
    rotation_about,  # noqa: F401 - re-exported
)
from dextwist.geometry.elementwise import all_finite
from dextwist.pipeline.config import ArmConfig


class ArmCommander:
    """Turns palm poses in the headset frame into robot-base poses of the hand's mounting frame."""

    def __init__(self, config: ArmConfig) -> None:
        self.config = config
        eye = np.eye(4)
        # identity transforms (the defaults) are skipped: the command is the same, bit for bit
        self._base = None if np.array_equal(config.T_headset_to_base, eye) else config.T_headset_to_base
        self._mount = None if np.array_equal(config.T_palm_to_mount, eye) else config.T_palm_to_mount
        self.reset()

    def reset(self) -> None:
        self._p0: np.ndarray | None = None
        self.last = np.array(self.config.T_headset_to_base @ self.config.T_palm_to_mount)

    def command(self, T_palm_to_headset: np.ndarray | None) -> np.ndarray:
        """(4, 4) command for this frame; ``None`` (palm unknown) or a pose that is not rigid holds the
        last command (a nearly rigid one is re-orthonormalised): the command is always rigid."""
        if T_palm_to_headset is None or not all_finite(T_palm_to_headset):
            return self.last.copy()
        T_palm_to_headset = rigid_or_none(T_palm_to_headset)
        if T_palm_to_headset is None:
            return self.last.copy()
        c = self.config
        if self._p0 is None:
            self._p0 = T_palm_to_headset[:3, 3].copy()
        T = T_palm_to_headset.copy()
        if c.translation_scale != 1.0:
            T[:3, 3] = self._p0 + c.translation_scale * (T[:3, 3] - self._p0)
        if self._base is not None:
            T = self._base @ T
        if self._mount is not None:
            T = T @ self._mount
        T = rigid_or_none(T)  # (a huge translation_scale or translation can still break it)
        if T is None:
            return self.last.copy()
        self.last = T
        return T.copy()
