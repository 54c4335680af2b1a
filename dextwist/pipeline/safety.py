"""The safety stage: the last word on every joint command before it leaves the retargeter.

It guarantees what the library promises: never a NaN, never outside the joint limits (a command that
is not finite is replaced by the last one sent: the stream holds), never a joint faster than its
velocity limit (:class:`dextwist.intent.filters.CommandFilter`: a per-joint rate limit at
``RobotHand.v_max``, optional smoothing, mimic relations kept). The arm command is never non-rigid,
non-finite or absurdly far: such a pose is replaced by the last one sent; and it moves and turns
no faster than ``command.arm_speed`` and ``arm_rate``. Every figure of a frame's
result (θ_robot, axis deviation, closure, drift) is measured on the command this stage returns.
"""

from __future__ import annotations

import numpy as np

from dextwist.geometry.elementwise import all_finite
from dextwist.geometry.se3 import is_rigid, limited_step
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
        self.config = config or CommandConfig()
        self.rate = CommandFilter(self.config, v_max, hand.q_lower, hand.q_upper)
        self.reset()

    def reset(self) -> None:
        self.last = self.hand.neutral()
        self.rate.reset()  # the first command of a stream is where it starts
        self._t_now: float | None = None  # the time (s) of this frame (its filter or its hold)
        self._t_arm: float | None = None  # the time of the last arm command (s)

    def hold(self, t: float) -> None:
        """A frame at ``t`` (s) sends no new command (held input): :attr:`last` is sent again and the
        rate limit's clock goes on. A stream whose first frames are held has sent :attr:`last` (the
        neutral pose), so its first real command is rate-limited from there, not a jump."""
        if self.rate.last is None:
            self.rate.reset(self.last)
        self.rate.hold(t)
        self._t_now = t

    def filter(self, q: np.ndarray, t: float) -> np.ndarray:
        """The command to send at ``t`` (s) for the proposed ``q`` (n,); it becomes :attr:`last`."""
        q = self.last.copy() if not all_finite(q) else self.hand.clip(q)
        q = self.hand.complete(self.rate(q, t))
        self.last = q
        self._t_now = t
        return q

    def arm(self, T: np.ndarray, T_last: np.ndarray) -> np.ndarray:
        """The arm command (4, 4) to send this frame (after its :meth:`filter` or :meth:`hold`) for the
        proposed ``T``: ``T`` when it is a rigid pose (to 1e-9, within ``geometry.se3.MAX_TRANSLATION``),
        else ``T_last`` (the arm twist or the ratchet turning a pose built from extreme keypoints); then
        moved from ``T_last`` no further than ``command.arm_speed`` and ``arm_rate`` allow since the last
        arm command."""
        T = T if is_rigid(T, 1e-9) else T_last.copy()
        t = self._t_now
        dt = None if self._t_arm is None or t is None else t - self._t_arm
        self._t_arm = t
        if dt is None or dt <= 0.0:
            return T
        return limited_step(T_last, T, self.config.arm_speed * dt, self.config.arm_rate * dt)
