"""The safety stage: the last word on every joint command before it leaves the retargeter.

Today it guarantees what the library promises: never a NaN, never outside the joint limits; a command
that is not finite is replaced by the last one sent (the stream holds). The arm command is never
non-rigid, non-finite or absurdly far: such a pose is replaced by the last one sent. This is the one
place where glitch rejection and joint-velocity limits belong (issue 14).
"""

from __future__ import annotations

import numpy as np

from dextwist.geometry.elementwise import all_finite
from dextwist.geometry.se3 import is_rigid
from dextwist.robot.model import RobotHand


class CommandSafety:
    """Filters joint commands (n,) (rad) and remembers the last one sent (:attr:`last`)."""

    def __init__(self, hand: RobotHand) -> None:
        self.hand = hand
        self.reset()

    def reset(self) -> None:
        self.last = self.hand.neutral()

    def filter(self, q: np.ndarray) -> np.ndarray:
        """The command to send for the proposed ``q`` (n,); it becomes :attr:`last`."""
        q = self.last.copy() if not all_finite(q) else self.hand.clip(q)
        self.last = q
        return q

    @staticmethod
    def arm(T: np.ndarray, T_last: np.ndarray) -> np.ndarray:
        """The arm command (4, 4) to send for the proposed ``T``: ``T`` when it is a rigid pose (to 1e-9,
        within ``geometry.se3.MAX_TRANSLATION``), else ``T_last`` (the arm twist or the ratchet turning
        a pose built from extreme keypoints)."""
        return T if is_rigid(T, 1e-9) else T_last.copy()
