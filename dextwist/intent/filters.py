"""One-Euro filter (Casiez et al. 2012) for fingertip positions: low lag when moving, smooth at rest."""

from __future__ import annotations

import math

import numpy as np


class OneEuroFilter:
    """Filters an array signal (any shape) sample by sample.

    Args:
        min_cutoff: cutoff (Hz) at rest; lower is smoother.
        beta: cutoff increase per unit speed (Hz per m/s for positions in metres); higher is less lag.
        d_cutoff: cutoff (Hz) of the speed estimate.
    """

    def __init__(self, min_cutoff: float = 1.5, beta: float = 40.0, d_cutoff: float = 1.0) -> None:
        self.min_cutoff = float(min_cutoff)
        self.beta = float(beta)
        self.d_cutoff = float(d_cutoff)
        self.x: np.ndarray | None = None
        self.dx: np.ndarray | None = None

    def reset(self, x: np.ndarray | None = None) -> None:
        """Forget the past; with ``x``, restart from that value."""
        self.x = None if x is None else np.array(x, dtype=float)
        self.dx = None if x is None else np.zeros_like(self.x)

    def __call__(self, x: np.ndarray, dt: float) -> np.ndarray:
        """Filtered value of ``x`` after a step of ``dt`` seconds."""
        if self.x is None or dt <= 0:
            self.reset(x)
            return self.x.copy()
        dx = (x - self.x) / dt
        a_d = 1.0 / (1.0 + 1.0 / (2.0 * math.pi * self.d_cutoff * dt))
        self.dx = a_d * dx + (1.0 - a_d) * self.dx
        speed = np.sqrt((self.dx * self.dx).sum(axis=-1, keepdims=True)) if self.dx.ndim else abs(self.dx)
        # α = 1 / (1 + τ/dt), τ = 1 / (2π f_c): per row, from its own speed
        a = 1.0 / (1.0 + 1.0 / (2.0 * math.pi * (self.min_cutoff + self.beta * speed) * dt))
        self.x = a * x + (1.0 - a) * self.x
        return self.x.copy()
