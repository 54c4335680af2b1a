"""Tripod gate with hysteresis (design §3.4), timed in seconds so 30 Hz and 90 Hz behave alike."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple


@dataclass(frozen=True)
class GateConfig:
    """Thresholds of the tripod gate.

    Distances are metres, or fractions of the palm length when ``relative`` is true.
    ``t_on``/``t_off`` are seconds that the condition must hold; ``max_gap`` seconds of missing
    frames after which an active episode's references are re-latched. ``v_settle`` (m/s): the
    tripod must also have stopped closing (its mean tip distance changing slower than this) before
    the gate opens, so the closing motion of a grip is not taken for twist (0 disables).
    """

    d_on: float = 0.060
    d_off: float = 0.080
    d_min: float = 0.008
    t_on: float = 0.10
    t_off: float = 0.10
    max_gap: float = 0.25
    relative: bool = False
    v_settle: float = 0.05

    def __post_init__(self) -> None:
        from dextwist.errors import ConfigError

        if not (0 < self.d_min < self.d_on < self.d_off):
            raise ConfigError(
                f"gate needs 0 < d_min < d_on < d_off, got d_min={self.d_min}, d_on={self.d_on}, "
                f"d_off={self.d_off}"
            )
        if self.t_on < 0 or self.t_off < 0 or self.max_gap <= 0:
            raise ConfigError("gate times t_on, t_off must be ≥ 0 and max_gap > 0")


class GateEvent(NamedTuple):
    """What the gate did on one frame."""

    active: bool
    activated: bool
    deactivated: bool


class TripodGate:
    """Hysteresis on the largest and smallest pairwise tripod distances."""

    def __init__(self, config: GateConfig | None = None) -> None:
        self.config = config or GateConfig()
        self.reset()

    def reset(self) -> None:
        self.active = False
        self._hold = 0.0

    def update(
        self,
        d_max: float | None,
        d_min: float | None,
        dt: float,
        scale: float = 1.0,
        closure_rate: float = 0.0,
    ) -> GateEvent:
        """Advance by one frame of ``dt`` s. ``None`` distances mean a missing frame (no change).

        ``scale`` is the palm length (m) when thresholds are relative; ``closure_rate`` the rate of
        change (m/s) of the tripod's mean tip distance.
        """
        c = self.config
        if d_max is None or d_min is None:
            return GateEvent(self.active, False, False)
        k = scale if c.relative else 1.0
        if not self.active:
            ok = d_max < c.d_on * k and d_min > c.d_min * k
            if c.v_settle > 0 and abs(closure_rate) > c.v_settle * k:
                ok = False
            self._hold = self._hold + dt if ok else 0.0
            if ok and self._hold >= c.t_on - 1e-9:
                self.active, self._hold = True, 0.0
                return GateEvent(True, True, False)
            return GateEvent(False, False, False)
        off = d_max > c.d_off * k
        self._hold = self._hold + dt if off else 0.0
        if off and self._hold >= c.t_off - 1e-9:
            self.active, self._hold = False, 0.0
            return GateEvent(False, False, True)
        return GateEvent(True, False, False)
