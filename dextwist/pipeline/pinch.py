"""Pinch-aware nominal stage (design §3.11 lever 1): when the operator pinches, the vector stage also
matches the tripod's tip-to-tip vectors at the human's size, so the robot forms a closed tripod before
the twist gate opens.

The pinch weight switches with hysteresis on the human tripod's largest tip distance (on below
``d_engage``, off above ``d_release``) and ramps over ``t_ramp`` seconds, so the nominal pose never
jumps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.errors import ConfigError
from dextwist.geometry.elementwise import circumradius

TRIPOD_PAIRS: tuple[tuple[str, str], ...] = (("thumb", "index"), ("thumb", "middle"), ("index", "middle"))


@dataclass(frozen=True)
class PinchConfig:
    """Pinch terms: weight (per m²), hysteresis distances (m), ramp time (s), size scaling.

    ``tip_offset`` (m) sizes the pinch for the robot's fingertips: the human's tip keypoints sit on the
    object's rim, the robot's tip frames at the centres of its fingertip pads (spheres), so the robot's
    tripod is the human's (times ``scaling``) enlarged about its circumcentre until its circumradius is
    larger by this offset (0 = the human's size).
    """

    enabled: bool = True
    weight: float = 30.0
    d_engage: float = 0.065
    d_release: float = 0.08
    t_ramp: float = 0.15
    scaling: float = 1.0
    tip_offset: float = 0.0

    def __post_init__(self) -> None:
        if not 0 < self.d_engage < self.d_release:
            raise ConfigError("pinch needs 0 < d_engage < d_release")
        if self.weight < 0 or self.t_ramp < 0 or self.scaling <= 0:
            raise ConfigError("pinch weight and t_ramp must be ≥ 0 and scaling > 0")
        if not 0.0 <= self.tip_offset <= 0.05:
            raise ConfigError(f"pinch.tip_offset must be in [0, 0.05] m, got {self.tip_offset}")

    def size_factor(self, tips: np.ndarray) -> float:
        """Factor from the human tripod's tip-to-tip vectors to the robot's pinch targets.

        Args:
            tips: (3, 3) the human thumb, index and middle tips (m, any frame).
        Returns:
            ``scaling`` × (1 + ``tip_offset`` / ρ), ρ the human tripod's circumradius (m); just
            ``scaling`` for a degenerate (collinear) tripod.
        """
        return float(self.size_factors(np.asarray(tips, float)[None])[0])

    def size_factors(self, tips: np.ndarray) -> np.ndarray:
        """:meth:`size_factor` of T tripods (T, 3, 3) at once, (T,)."""
        if self.tip_offset == 0.0:
            return np.full(tips.shape[0], self.scaling)
        with np.errstate(all="ignore"):
            rho = circumradius(tips)
            k = self.scaling * (1.0 + self.tip_offset / np.maximum(rho, 1e-3))
        return np.where(np.isnan(rho), self.scaling, k)


class PinchSwitch:
    """Hysteresis plus a rate-limited ramp of the pinch weight."""

    def __init__(self, config: PinchConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self.engaged = False
        self.weight = 0.0

    def update(self, d_max: float | None, dt: float) -> float:
        """Weight for this frame from the human tripod's largest tip distance (None: missing)."""
        c = self.config
        if not c.enabled:
            return 0.0
        if d_max is not None:
            if not self.engaged and d_max < c.d_engage:
                self.engaged = True
            elif self.engaged and d_max > c.d_release:
                self.engaged = False
        goal = c.weight if self.engaged else 0.0
        step = c.weight * dt / c.t_ramp if c.t_ramp > 0 else abs(goal - self.weight)
        self.weight += max(-step, min(step, goal - self.weight))
        return self.weight
