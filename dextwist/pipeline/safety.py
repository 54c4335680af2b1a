"""The safety stage: the last word on every joint command before it leaves the retargeter.

It guarantees what the library promises: never a NaN, never outside the joint limits (a command that
is not finite is replaced by the last one sent: the stream holds), never a joint faster than its
velocity limit (:class:`dextwist.intent.filters.CommandFilter`: a per-joint rate limit at
``RobotHand.v_max``, optional smoothing, mimic relations kept). The arm command is never non-rigid,
non-finite or absurdly far: such a pose is replaced by the last one sent. Every figure of a frame's
result (θ_robot, axis deviation, closure, drift) is measured on the command this stage returns.
"""

from __future__ import annotations

import numpy as np

from dextwist.geometry.elementwise import all_finite
from dextwist.geometry.se3 import is_rigid
from dextwist.intent.filters import CommandConfig, CommandFilter
from dextwist.robot.model import RobotHand


class CommandSafety:
    """Filters joint commands (n,) (rad) and remembers the last one sent (:attr:`last`)."""

    def __init__(self, hand: RobotHand, config: CommandConfig | None = None) -> None:
        self.hand = hand
        v_max = hand.v_max.copy()  # a primary moves no faster than its mimic joints allow
        for m in hand.mimic:
            if m.multiplier != 0.0:
                v_max[m.primary] = min(v_max[m.primary], v_max[m.index] / abs(m.multiplier))
        self.rate = CommandFilter(config or CommandConfig(), v_max, hand.q_lower, hand.q_upper)
        self.reset()

    def reset(self) -> None:
        self.last = self.hand.neutral()
        self.rate.reset()  # the first command of a stream is where it starts

    def hold(self, t: float) -> None:
        """A frame at ``t`` (s) sends no new command (held input): :attr:`last` is sent again and the
        rate limit's clock goes on. A stream whose first frames are held has sent :attr:`last` (the
        neutral pose), so its first real command is rate-limited from there, not a jump."""
        if self.rate.last is None:
            self.rate.reset(self.last)
        self.rate.hold(t)

    def filter(self, q: np.ndarray, t: float) -> np.ndarray:
        """The command to send at ``t`` (s) for the proposed ``q`` (n,); it becomes :attr:`last`."""
        q = self.last.copy() if not all_finite(q) else self.hand.clip(q)
        q = self.hand.complete(self.rate(q, t))
        self.last = q
        return q

    @staticmethod
    def arm(T: np.ndarray, T_last: np.ndarray) -> np.ndarray:
        """The arm command (4, 4) to send for the proposed ``T``: ``T`` when it is a rigid pose (to 1e-9,
        within ``geometry.se3.MAX_TRANSLATION``), else ``T_last`` (the arm twist or the ratchet turning
        a pose built from extreme keypoints)."""
        return T if is_rigid(T, 1e-9) else T_last.copy()
