"""Kalman filter of one grip's twist (design §3.5, issue 14): the angle of the tripod, from each
frame's least-squares in-plane rotation of the raw tips against one reference frame of the grip.

Why not a key frame that advances, or a low-pass on the tips: each re-anchoring of the reference adds
one frame's angle noise for good (a random walk over a grip), and a low-pass on positions lags the twist
(at 100°/s, 50 ms of lag is 5°). Here a grip has one reference frame, and the measurement of frame k

    z_k = y_k + n_k,    y_k = θ_k − n_0,

is the tripod's angle θ_k relative to the reference's true angle, shifted by the reference's own noise
−n_0 (a constant of the grip), plus this frame's noise n_k (variance ``R``). Only differences of y are
used (the twist since activation, y_k − y_activation), so the constant drops out. The state (y, ω) follows
a constant-rate model driven by white angular acceleration (spectral density ``q``, rad²/s³): a steady
twist is followed without lag. The grip's start is anchored on the filtered state at activation, after
the settled frames before it (the tripod gate's ``t_on`` window) were measured too, so the anchor is an
average of several frames, not one.

``R`` is the tracker's angle noise per frame, estimated online (a property of the stream, kept across
grips) from the second differences of the measurements: for white noise and a smooth twist,
E|z_k − 2 z_{k−1} + z_{k−2}| = √(6R) √(2/π). Everything is in rad and seconds, on Python floats (a few
numbers, where numpy's per-call overhead would dominate).
"""

from __future__ import annotations

import math

SQRT_6_2_PI = math.sqrt(6.0 * 2.0 / math.pi)  # E|second difference| / σ for white noise


class NoiseLevel:
    """Running estimate of a measurement's noise σ (rad) from its second differences.

    Args:
        sigma0: σ assumed before any data (rad).
        weight: EMA weight of a new sample once ``1 / weight`` samples were seen (faster before).
    """

    def __init__(self, sigma0: float, weight: float = 0.02) -> None:
        self.sigma0 = float(sigma0)
        self.weight = float(weight)
        self.reset()

    def reset(self) -> None:
        self._mean_abs = self.sigma0 * SQRT_6_2_PI
        self._n = 0
        self._z: list[float] = []  # the last (up to 2) measurements of the current run

    @property
    def sigma(self) -> float:
        return self._mean_abs / SQRT_6_2_PI

    def break_run(self) -> None:
        """The next measurement does not follow the last ones (a gap, a new grip)."""
        self._z = []

    def add(self, z: float) -> None:
        """A measurement that follows the previous one by one frame."""
        if len(self._z) == 2:
            d2 = abs(z - 2.0 * self._z[1] + self._z[0])
            self._n += 1
            w = max(self.weight, 1.0 / (self._n + 1))
            self._mean_abs += w * (d2 - self._mean_abs)
            self._z = [self._z[1], z]
        else:
            self._z.append(z)


class TwistKalman:
    """State (y, ω, y_a): the tripod's angle against the grip's reference (rad), its rate (rad/s), and
    the angle it had at the anchor (activation), kept as a constant state so that the next frames refine
    it too (fixed-point smoothing, until :meth:`freeze_anchor`): the grip's twist so far is ``y − y_a``
    (:attr:`twist`).

    Args:
        q: spectral density of the white angular acceleration (rad²/s³): larger follows faster
            changes of rate with less smoothing.
        rate_sigma0: σ of the twist rate at the reference frame (rad/s).
        gate_sigma: a measurement whose innovation exceeds this many σ is rejected (a glitch), at most
            ``max_rejects`` in a row (then the jump is real).
    """

    def __init__(
        self, q: float, rate_sigma0: float = 1.0, gate_sigma: float = 5.0, max_rejects: int = 2
    ) -> None:
        self.q = float(q)
        self.rate_sigma0 = float(rate_sigma0)
        self.gate_sigma = float(gate_sigma)
        self.max_rejects = int(max_rejects)
        self.start(0.0)

    def start(self, R: float) -> None:
        """A new reference frame (its own measurement is 0 by definition; its noise has variance
        ``R``): y = 0 ± √R, ω = 0 ± ``rate_sigma0``; the anchor at the reference."""
        self.y = self.w = 0.0
        self.p00, self.p01, self.p11 = float(R), 0.0, self.rate_sigma0**2
        self._rejects = 0
        self.anchor()

    def anchor(self) -> None:
        """The grip's twist counts from now: y_a = y (fully correlated with it)."""
        self.ya = self.y
        self.p02, self.p12, self.p22 = self.p00, self.p01, self.p00

    def freeze_anchor(self) -> None:
        """Later frames no longer refine y_a: once the grip turns, a lag of the model (at the start of
        a twist the measurements run ahead of a constant rate) would push the anchor along with it."""
        self.p02 = self.p12 = 0.0

    @property
    def twist(self) -> float:
        """The twist since the anchor (rad)."""
        return self.y - self.ya

    def predict(self, dt: float) -> None:
        """Advance by ``dt`` s."""
        q, dt2 = self.q, dt * dt
        self.y += self.w * dt
        self.p00 += 2.0 * dt * self.p01 + dt2 * self.p11 + q * dt2 * dt / 3.0
        self.p01 += dt * self.p11 + q * dt2 / 2.0
        self.p02 += dt * self.p12
        self.p11 += q * dt

    def update(self, z: float, R: float) -> bool:
        """Fuse the measurement ``z`` (rad) of variance ``R``; False when it was rejected as a glitch."""
        h0, h1, h2 = self.p00, self.p01, self.p02
        S = h0 + R
        nu = z - self.y
        if nu * nu > self.gate_sigma**2 * S and self._rejects < self.max_rejects:
            self._rejects += 1
            return False
        self._rejects = 0
        k0, k1, k2 = h0 / S, h1 / S, h2 / S
        self.y += k0 * nu
        self.w += k1 * nu
        self.ya += k2 * nu
        self.p00 -= k0 * h0
        self.p01 -= k0 * h1
        self.p02 -= k0 * h2
        self.p11 -= k1 * h1
        self.p12 -= k1 * h2
        self.p22 -= k2 * h2
        return True
