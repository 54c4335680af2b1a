"""One-Euro filter (Casiez et al. 2012) for fingertip positions: low lag when moving, smooth at rest."""

from __future__ import annotations

import math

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
