"""Tripod gate with hysteresis (design §3.4), timed in seconds so 30 Hz and 90 Hz behave alike."""

from __future__ import annotations

import math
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

    Release relative to the grip (design §3.4): operators often re-grasp by opening only 15–40 mm
    beyond their grip, below ``d_off``. So an episode also ends (after ``t_off``) when the largest
    distance exceeds both ``release_ratio`` × and ``release_margin`` (m, or × palm length when
    relative) more than the grip's size ``d_grip`` (its largest distance at activation, following the
    tripod down when it closes further). After such a release the gate re-arms only once the
    tripod has closed again by ``release_margin`` from the widest it opened, so fingers that hover
    open or turn back for the next grip are never a grip. ``release_ratio = 0`` disables this.
    The defaults (1.3×, 10 mm) were chosen on tuning seeds of the synth families: while held, the
    largest distance rose at most 6.3 mm / 1.22× above the size at activation (1 mm noise);
    re-grasps opened at least 26 mm / 1.68× beyond it; DESIGN §3.4 puts real openings at 15 mm
    and more.

    A hover is not a grip (``restart_on_close``): a tripod can settle above the object before it
    closes on it (a pre-grasp pause), and the gate, which sees only the tips, opens there. When the
    tripod then closes below ``min(d_act / release_ratio, d_act − release_margin)`` (``d_act``: its
    largest distance at activation; the release's own ratio and margin, mirrored) for ``t_off``, the
    episode ends as ``restarted`` and the gate re-arms at once: the operator had not reached the
    object (``release_ratio = 0`` turns this off too). Measured on tuning seeds 0–7 of the six twist
    families: in grips the tripod closed at most 8.7 mm below its size at activation (95th
    percentile 2.9 mm); the five pre-grasp pauses that opened the gate closed by 22–33 mm from
    53–59 mm (docs/intent.md "A hover is not a grip").
    """

    d_on: float = 0.060
    d_off: float = 0.080
    d_min: float = 0.008
    t_on: float = 0.10
    t_off: float = 0.10
    max_gap: float = 0.25
    relative: bool = False
    v_settle: float = 0.05
    release_ratio: float = 1.3
    release_margin: float = 0.010
    restart_on_close: bool = True

    def __post_init__(self) -> None:
        from dextwist.errors import ConfigError

        if not (0 < self.d_min < self.d_on < self.d_off):
            raise ConfigError(
                f"gate needs 0 < d_min < d_on < d_off, got d_min={self.d_min}, d_on={self.d_on}, "
                f"d_off={self.d_off}"
            )
        if self.t_on < 0 or self.t_off < 0 or self.max_gap <= 0:
            raise ConfigError("gate times t_on, t_off must be ≥ 0 and max_gap > 0")
        if not (self.release_ratio == 0 or self.release_ratio > 1) or self.release_margin < 0:
            raise ConfigError(
                f"gate needs release_ratio 0 (off) or > 1 and release_margin ≥ 0, got "
                f"release_ratio={self.release_ratio}, release_margin={self.release_margin}"
            )


class GateEvent(NamedTuple):
    """What the gate did on one frame."""

    active: bool
    activated: bool
    deactivated: bool
    released: bool = False  # the episode ended by the release relative to the grip
    restarted: bool = False  # the episode ended because the tripod closed further (a hover, not a grip)


class TripodGate:
    """Hysteresis on the largest and smallest pairwise tripod distances, plus the release relative
    to the grip's size (see :class:`GateConfig`)."""

    def __init__(self, config: GateConfig | None = None) -> None:
        self.config = config or GateConfig()
        self.reset()

    def reset(self) -> None:
        self.active = False
        self._hold = 0.0
        self.d_grip: float | None = None  # the grip's size (largest distance, m) while active
        self.d_act: float | None = None  # the largest distance (m) at activation, while active
        self._peak: float | None = None  # widest opening since a relative release (m), until re-armed

    def release_threshold(self, scale: float = 1.0) -> float:
        """The largest distance (m) above which the active grip counts as released (inf: none)."""
        c = self.config
        if c.release_ratio <= 0 or self.d_grip is None:
            return math.inf
        k = scale if c.relative else 1.0
        return max(c.release_ratio * self.d_grip, self.d_grip + c.release_margin * k)

    def restart_threshold(self, scale: float = 1.0) -> float:
        """The largest distance (m) below which the active episode was a hover (see
        :class:`GateConfig`; −inf: none)."""
        c = self.config
        if not c.restart_on_close or c.release_ratio <= 0 or self.d_act is None:
            return -math.inf
        k = scale if c.relative else 1.0
        return min(self.d_act / c.release_ratio, self.d_act - c.release_margin * k)

    def update(
        self,
        d_max: float | None,
        d_min: float | None,
        dt: float,
        scale: float = 1.0,
        closure_rate: float = 0.0,
        settle_floor: float = 0.0,
    ) -> GateEvent:
        """Advance by one frame of ``dt`` s. ``None`` distances mean a missing frame (no change).

        ``scale`` is the palm length (m) when thresholds are relative; ``closure_rate`` the rate of
        change (m/s) of the tripod's mean tip distance; ``settle_floor`` (m/s) the least settling
        threshold (the rate that tracking noise alone gives), so noise does not delay activation.
        """
        c = self.config
        if d_max is None or d_min is None:
            return GateEvent(self.active, False, False)
        k = scale if c.relative else 1.0
        if not self.active:
            ok = d_max < c.d_on * k and d_min > c.d_min * k
            if c.v_settle > 0 and abs(closure_rate) > max(c.v_settle * k, settle_floor):
                ok = False
            if self._peak is not None:  # after a relative release: re-armed once it closed again
                self._peak = max(self._peak, d_max)
                if d_max < self._peak - c.release_margin * k:
                    self._peak = None
                else:
                    ok = False
            self._hold = self._hold + dt if ok else 0.0
            if ok and self._hold >= c.t_on - 1e-9:
                self.active, self._hold, self.d_grip, self.d_act = True, 0.0, d_max, d_max
                return GateEvent(True, True, False)
            return GateEvent(False, False, False)
        rel = d_max > self.release_threshold(scale)
        closed = d_max < self.restart_threshold(scale)
        off = d_max > c.d_off * k or rel or closed
        if self.d_grip is not None and d_max < self.d_grip:  # closing further: the grip follows
            self.d_grip += 0.2 * (d_max - self.d_grip)
        self._hold = self._hold + dt if off else 0.0
        if off and self._hold >= c.t_off - 1e-9:
            self.active, self._hold, self.d_grip, self.d_act = False, 0.0, None, None
            self._peak = d_max if rel and d_max <= c.d_off * k else None
            return GateEvent(False, False, True, released=self._peak is not None, restarted=closed)
        return GateEvent(True, False, False)
