"""Filters of the tracked input and of the joint command.

- :class:`OneEuroFilter` (Casiez et al. 2012) for fingertip positions: low lag when moving, smooth at rest;
- :class:`GlitchGuard`: frames whose points jump implausibly far in one frame;
- :class:`CommandFilter`: joint commands smoothed and kept within the joints' velocity limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class OneEuroFilter:
    """Filters an array signal (any shape) sample by sample.

    The cutoff adapts per row of the last axis (per fingertip for (3, 3) tips: from that tip's speed);
    a scalar or 1-D signal is one row. The arithmetic runs on Python floats: the signals are a few
    numbers, where numpy's per-call overhead would dominate.

    Args:
        min_cutoff: cutoff (Hz) at rest; lower is smoother.
        beta: cutoff increase per unit speed (Hz per m/s for positions in metres); higher is less lag.
        d_cutoff: cutoff (Hz) of the speed estimate.
    """

    def __init__(self, min_cutoff: float = 1.5, beta: float = 40.0, d_cutoff: float = 1.0) -> None:
        self.min_cutoff = float(min_cutoff)
        self.beta = float(beta)
        self.d_cutoff = float(d_cutoff)
        self._shape: tuple[int, ...] = ()
        self._x: list[list[float]] | None = None  # state, as rows of the last axis
        self._dx: list[list[float]] | None = None

    @property
    def x(self) -> np.ndarray | None:
        """The filtered value (shape of the input), or None before the first sample."""
        return None if self._x is None else np.array(self._x).reshape(self._shape)

    @property
    def dx(self) -> np.ndarray | None:
        """The filtered rate of change (per second), or None before the first sample."""
        return None if self._dx is None else np.array(self._dx).reshape(self._shape)

    @staticmethod
    def _rows(x: np.ndarray) -> list[list[float]]:
        a = np.asarray(x, dtype=float)
        return a.reshape(-1, a.shape[-1]).tolist() if a.ndim else [[float(a)]]

    def reset(self, x: np.ndarray | None = None) -> None:
        """Forget the past; with ``x``, restart from that value."""
        if x is None:
            self._x = self._dx = None
            return
        self._shape = np.shape(x)
        self._x = self._rows(x)
        self._dx = [[0.0] * len(r) for r in self._x]

    def __call__(self, x: np.ndarray, dt: float) -> np.ndarray:
        """Filtered value of ``x`` after a step of ``dt`` seconds."""
        if self._x is None or not dt >= 1e-9 or np.shape(x) != self._shape:
            self.reset(x)
            return self.x
        self.step_rows(self._rows(x), dt)
        return self.x

    def step_rows(self, rows: list[list[float]], dt: float) -> list[list[float]]:
        """The same step on a signal given as rows of floats (the rows of the last axis, as
        :meth:`reset` saw them); returns the filtered rows (the filter's own state: do not modify)."""
        if self._x is None or not dt >= 1e-9 or len(rows) != len(self._x):
            self.reset(np.array(rows))
            return self._x
        a_d = 1.0 / (1.0 + 1.0 / (2.0 * math.pi * self.d_cutoff * dt))
        k_cut = 2.0 * math.pi * dt
        out_x, out_dx = [], []
        b_d = 1.0 - a_d
        for row, xf, dxf in zip(rows, self._x, self._dx):
            if len(row) == 3:  # a point: unrolled (the pipeline's case)
                (v0, v1, v2), (f0, f1, f2), (d0, d1, d2) = row, xf, dxf
                e0, e1, e2 = (
                    a_d * (v0 - f0) / dt + b_d * d0,
                    a_d * (v1 - f1) / dt + b_d * d1,
                    a_d * (v2 - f2) / dt + b_d * d2,
                )
                a = 1.0 / (
                    1.0
                    + 1.0 / (k_cut * (self.min_cutoff + self.beta * math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)))
                )
                b = 1.0 - a
                out_x.append([a * v0 + b * f0, a * v1 + b * f1, a * v2 + b * f2])
                out_dx.append([e0, e1, e2])
                continue
            dxr = [a_d * (v - f) / dt + b_d * d for v, f, d in zip(row, xf, dxf)]
            speed = math.sqrt(sum(d * d for d in dxr))
            # α = 1 / (1 + τ/dt), τ = 1 / (2π f_c): per row, from its own speed
            a = 1.0 / (1.0 + 1.0 / (k_cut * (self.min_cutoff + self.beta * speed)))
            out_x.append([a * v + (1.0 - a) * f for v, f in zip(row, xf)])
            out_dx.append(dxr)
        self._x, self._dx = out_x, out_dx
        return out_x


@dataclass(frozen=True)
class CommandConfig:
    """The command stage (issue 14): glitch frames rejected, joint commands smoothed and rate-limited.

    Attributes:
        glitch_jump: a frame whose tracked points (fingertips in the palm frame, the palm in the
            world) land further than this (m) from where their last two accepted frames put them
            (constant velocity) is a glitch: its command is held. Real tracking rarely does it (0.6 %
            of the EgoDex samples' frames at 3 cm); the synth glitches jump 3–8 cm.
        glitch_frames: after this many glitch frames in a row the jump is taken as real.
        min_cutoff, beta, d_cutoff: One-Euro filter of each joint command (Hz, Hz per rad/s, Hz);
            ``min_cutoff = 0`` (the default) disables it: on tuning seeds of the synth families it
            cost 0.2-0.3° of θ_robot vs the true twist (8 Hz, 0.5) for 0.1-0.2° less axis deviation,
            and the rate limit alone keeps every joint within its limit.
        rate_limit: no joint command moves faster than the robot's velocity limit (RobotHand.v_max)
            times this factor (0 disables the limit).
        arm_speed, arm_rate: the arm command (the hand's mount in the robot base) moves at most this
            fast (m/s) and turns at most this fast (rad/s) from the last one sent; what is left is
            caught up in the next frames (0 disables either). The defaults, 2 m/s and 4π rad/s, are
            above what a grip asks (the ratchet's turn follower: 6 rad/s) and what the synth families'
            wrists do away from tracking glitches (under 2 m/s; 10 rad/s on ``world_cap``), and catch
            what no arm follows: a wrist pose flipping with
            tracking noise (28 rad/s at 90 Hz on ``tracking_noise``), a foreign hand's grip onset (the
            Inspire's arm command jumped 118 mm and 56° in one frame). Set them to your arm's limits
            (a Franka's: 1.7 m/s, 2.5 rad/s).
    """

    glitch_jump: float = 0.03
    glitch_frames: int = 1
    min_cutoff: float = 0.0
    beta: float = 0.5
    d_cutoff: float = 2.0
    rate_limit: float = 1.0
    arm_speed: float = 2.0
    arm_rate: float = 4.0 * math.pi

    def __post_init__(self) -> None:
        from dextwist.errors import ConfigError

        for k in (
            "glitch_jump",
            "glitch_frames",
            "min_cutoff",
            "beta",
            "rate_limit",
            "arm_speed",
            "arm_rate",
        ):
            if not getattr(self, k) >= 0:
                raise ConfigError(f"command.{k} must be ≥ 0, got {getattr(self, k)}")
        if not self.d_cutoff > 0:
            raise ConfigError(f"command.d_cutoff must be > 0, got {self.d_cutoff}")


class GlitchGuard:
    """Flags frames whose points jump implausibly far from where their track predicts them.

    Each point (k, 3) m is predicted from its last accepted position and a smoothed velocity. A frame
    is a glitch when one point of the group deviates from its prediction by more than ``jump`` m (with
    ``relative``, beyond the others' mean deviation: the hand's own acceleration moves them alike), or the
    whole group or the anchor (the palm) more than ``jump`` from its prediction (a jump of the whole
    hand). The tracks keep their state; at most ``max_frames`` in a row: a jump that stays is real,
    and the tracks restart there; after a gap longer than ``max_gap`` s they restart too. With
    tracking noise σ per axis a residual is about 1.6 σ per axis.
    """

    SMOOTH = 0.5  # weight of a new velocity sample (relative)
    ALPHA, BETA = 0.6, 0.2  # gains of the alpha-beta tracks (not relative: points in the hand's frame)
    hand_factor = 1.0  # a jump of the whole hand: hand_factor × jump

    def __init__(
        self, jump: float, max_frames: int, max_gap: float = 0.1, anchor: bool = False, relative: bool = True
    ) -> None:
        self.jump = float(jump)
        self.max_frames = int(max_frames)
        self.max_gap = float(max_gap)
        self.anchor = bool(anchor)  # the last point is the hand's root (the palm), not one of the group
        # True: a group point is tested against the others' mean (points in the world, which the hand's
        # own motion moves alike); False: each on its own (points in the hand's frame, e.g. its bones)
        self.relative = bool(relative)
        self.reset()

    def reset(self) -> None:
        self._p: np.ndarray | None = None  # last accepted positions (k, 3), the velocities, time
        self._v: np.ndarray | None = None
        self._t = 0.0
        self._count = 0
        self._fresh = True

    def is_glitch(self, points: np.ndarray, t: float) -> bool:
        """Whether the points (k, 3) m at time ``t`` s are a glitch (then the tracks ignore them).
        Non-finite points are left out of the test and keep their last position."""
        P = np.asarray(points, float)
        dt = t - self._t
        if self.jump <= 0 or self._p is None or self._p.shape != P.shape or not 0 < dt <= self.max_gap:
            self._restart(P, t)
            return False
        if self._fresh:  # the second frame after a restart: its velocity, untested
            self._fresh = False
            ok = np.isfinite(P).all(axis=1)[:, None]
            self._v = np.where(ok, (P - self._p) / dt, 0.0)
            self._p, self._t = np.where(ok, P, self._p), t
            return False
        r = P - (self._p + self._v * dt)
        ok = np.isfinite(r).all(axis=1)
        if self._count < self.max_frames and self._jumped(r, ok):
            self._count += 1
            return True
        if self._count:  # the jump stayed: it is real
            self._restart(P, t)
            return False
        if self.relative:
            v_new = np.where(ok[:, None], (P - self._p) / dt, self._v)
            self._v = self._v + self.SMOOTH * (v_new - self._v)
            self._p = np.where(ok[:, None], P, self._p)
        else:  # an alpha-beta track: its prediction carries less of the tracking noise than the last point
            r0 = np.where(ok[:, None], r, 0.0)
            self._p = self._p + self._v * dt + self.ALPHA * r0
            self._v = self._v + (self.BETA / dt) * r0
        self._t = t
        return False

    def _jumped(self, r: np.ndarray, ok: np.ndarray) -> bool:
        """Residuals r (k, 3): a point of the group (all but the last point when ``anchor``) that moved
        ``jump`` away from the others' mean, or the group (or the anchor) that moved ``jump`` from
        its prediction (a whole-hand jump)."""
        g = (r[: len(r) - 1] if self.anchor else r)[ok[: len(r) - 1] if self.anchor else ok]
        if not self.relative and len(g) and np.sqrt((g * g).sum(axis=1)).max() > self.jump:
            return True
        if self.relative and len(g) >= 2:
            # each point against the mean of the others (a glitching point does not pull its own
            # reference); the mean of all against the whole-hand bound
            others = (g.sum(axis=0) - g) / (len(g) - 1)
            if np.sqrt(((g - others) ** 2).sum(axis=1)).max() > self.jump:
                return True
        if len(g) and np.sqrt((m := g.mean(axis=0)) @ m) > self.hand_factor * self.jump:
            return True
        return bool(self.anchor and ok[-1] and np.sqrt(r[-1] @ r[-1]) > self.hand_factor * self.jump)

    def _restart(self, P: np.ndarray, t: float) -> None:
        self._count = 0
        self._fresh = True
        self._p = np.where(np.isfinite(P), P, 0.0)
        self._v = np.zeros_like(self._p)
        self._t = t


class CommandFilter:
    """Smooths joint commands (n,) rad with a One-Euro filter per joint, then limits each joint's rate
    to ``v_max`` (n,) rad/s × ``rate_limit``, within the joint limits ``lower``/``upper`` (n,)."""

    def __init__(
        self, config: CommandConfig, v_max: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        self.config = config
        self.v_max = np.asarray(v_max, float) * config.rate_limit
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self._euro = OneEuroFilter(config.min_cutoff, config.beta, config.d_cutoff)
        self.last: np.ndarray | None = None
        self._t: float | None = None  # time of the last frame (a command sent or held)

    def reset(self, q: np.ndarray | None = None) -> None:
        """Start again (from the command ``q`` when given)."""
        self._euro.reset(None if q is None else np.asarray(q, float)[:, None])
        self.last = None if q is None else np.asarray(q, float).copy()
        self._t = None

    def hold(self, t: float) -> None:
        """A frame at ``t`` s whose command is the last one (held input)."""
        self._t = t

    def __call__(self, q: np.ndarray, t: float) -> np.ndarray:
        """The command to send at ``t`` s for the proposed ``q`` (n,)."""
        q = np.asarray(q, float)
        dt = (t - self._t) if self._t is not None else 0.0
        self._t = t
        if self.last is None:
            self.reset(q)
            self._t = t
            return q.copy()
        out = q
        if self.config.min_cutoff > 0 and dt > 0:
            out = self._euro(q[:, None], dt)[:, 0]
        if self.config.rate_limit > 0:
            step = self.v_max * max(dt, 0.0)
            out = self.last + np.clip(out - self.last, -step, step)
        out = np.minimum(np.maximum(out, self.lower), self.upper)
        self.last = out
        return out.copy()
