"""Twist-intent estimator (design §3.5): the operator's screw axis and accumulated twist, ratcheting.

Input per frame: the thumb, index and middle tips in the human palm frame {P} (or ``None`` when they
are missing) and the timestamp. All rotations are in palm coordinates; the palm normal is +z of {P}.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from dextwist.geometry.elementwise import pair_distances
from dextwist.geometry.so3 import inplane_rotation
from dextwist.geometry.tripod import tripod_shape
from dextwist.intent.config import IntentConfig
from dextwist.intent.filters import OneEuroFilter
from dextwist.intent.gate import TripodGate
from dextwist.intent.twist_filter import NoiseLevel, TwistKalman

MAX_TIP_M = 1e3  # tips further than this (m) from the palm are not a hand: treated as missing


class IntentState(NamedTuple):
    """The estimator's output for one frame.

    Attributes:
        active: the tripod gate is on.
        activated, deactivated: the gate switched on this frame.
        theta_task: operator's total twist (rad), accumulated over all episodes.
        theta_target: twist of this episode (rad): θ_task − θ_task(at activation).
        axis: stabilised screw axis a_task (3,) in the human palm frame (unit), or None when inactive.
        dtheta: twist added this frame (rad).
        episode: number of episodes started so far.
        valid: the tips of this frame were usable.
        relatched: references were re-latched after a gap.
        tips_in_palm: the filtered tips (3, 3) in the palm frame, or None.
        restarted: the episode that ended this frame was a hover, not a grip (the tripod closed
            further, :class:`~dextwist.intent.gate.GateConfig` ``restart_on_close``): θ_task is back at
            its value before it, and its turn is not the operator's.
    """

    active: bool
    activated: bool
    deactivated: bool
    theta_task: float
    theta_target: float
    axis: np.ndarray | None
    dtheta: float
    episode: int
    valid: bool
    relatched: bool
    tips_in_palm: np.ndarray | None
    restarted: bool = False


def _centred(P: np.ndarray) -> list[list[float]]:
    """The tips P (3, 3) minus their centroid, as rows of floats."""
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = P.tolist()
    cx, cy, cz = (x0 + x1 + x2) / 3.0, (y0 + y1 + y2) / 3.0, (z0 + z1 + z2) / 3.0
    return [[x0 - cx, y0 - cy, z0 - cz], [x1 - cx, y1 - cy, z1 - cz], [x2 - cx, y2 - cy, z2 - cz]]


class IntentEstimator:
    """Stateful per-stream estimator; call :meth:`update` once per frame in time order."""

    def __init__(self, config: IntentConfig | None = None) -> None:
        self.config = config or IntentConfig()
        self.gate = TripodGate(self.config.gate)
        self.reset()

    def reset(self) -> None:
        """Forget everything, including the accumulated twist."""
        c = self.config
        self.gate.reset()
        self._filter = OneEuroFilter(c.filter_min_cutoff, c.filter_beta)
        self.theta_task = 0.0
        self._theta_at_activation = 0.0
        self.episode = 0
        # the axes (unit 3-tuples) and the key frame's centred tips (rows) are kept as Python floats
        self._a_task: tuple[float, float, float] | None = None
        self._a_prev: tuple[float, float, float] | None = None
        self._P_ref: list[list[float]] | None = None  # centred raw tips of the grip's reference
        self._kf = TwistKalman(c.twist_q, c.rate_sigma0)
        self._angle_noise = NoiseLevel(c.angle_sigma0)  # per-frame angle noise of the stream (rad)
        self._theta_base = 0.0  # the grip's twist (rad) at its reference (0, or at a re-latch)
        self._pre: list[tuple[float, list[list[float]]]] = []  # settled closed frames before activation
        self._t_anchor: float | None = None  # time of the anchor while later frames still refine it
        self._t_kf: float | None = None  # time of the filter's state
        self._measured_last = False  # the previous valid frame was measured (for the noise level)
        self._t_last: float | None = None  # time of the last valid frame
        self._t_prev: float | None = None  # time of the previous frame (valid or not)
        self._P_last_raw: np.ndarray | None = None
        self._rows_last_raw: list[list[float]] | None = None
        self._rows: list[list[float]] = []  # the accepted (filtered) tips of this frame, as rows
        self._e_grip: float | None = None
        self._frozen = False  # the last frame was held by the release freeze (or an opening)
        # (t, mean tip distance) of recent valid frames, filtered and raw tips
        self._hist_f: list[tuple[float, float]] = []
        self._hist_r: list[tuple[float, float]] = []
        self._glitches = 0
        self._noise = 0.0  # running estimate of the tips' tracking noise (m)
        # (t, opening beyond the grip (m), θ_task after the frame) of this episode's recent frames
        self._ep_hist: list[tuple[float, float, float]] = []

    # ------------------------------------------------------------------------------------------
    def _accept(self, P: np.ndarray | None, dt_valid: float) -> np.ndarray | None:
        """Reject missing/glitched tips; return the filtered tips or None. (Python floats: the
        tips are nine numbers, where numpy's per-call overhead would dominate.)"""
        c = self.config
        if P is None:
            return None
        rows = P.tolist()
        # missing or absurd (beyond MAX_TIP_M, where squares could overflow) tips are missing
        if not max(map(abs, rows[0] + rows[1] + rows[2])) <= MAX_TIP_M:  # NaN compares False
            return None
        if self._rows_last_raw is not None:
            (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = rows
            (b0, b1, b2), (b3, b4, b5), (b6, b7, b8) = self._rows_last_raw
            d0, d1, d2, d3, d4, d5 = a0 - b0, a1 - b1, a2 - b2, a3 - b3, a4 - b4, a5 - b5
            d6, d7, d8 = a6 - b6, a7 - b7, a8 - b8
            jump = math.sqrt(
                max(
                    d0 * d0 + d1 * d1 + d2 * d2,
                    d3 * d3 + d4 * d4 + d5 * d5,
                    d6 * d6 + d7 * d7 + d8 * d8,
                )
            )
            if jump > max(0.02, c.glitch_speed * dt_valid) and self._glitches < c.glitch_frames:
                self._glitches += 1
                return None
            if jump > max(0.02, c.glitch_speed * dt_valid):
                self._filter.reset()  # a sustained jump is real: restart the filter there
        self._glitches = 0
        self._P_last_raw, self._rows_last_raw = P, rows
        if not c.filter:
            self._rows = rows
            return P.copy()
        F = self._filter.step_rows(rows, dt_valid)
        (a0, a1, a2), (a3, a4, a5), (a6, a7, a8) = rows
        (f0, f1, f2), (f3, f4, f5), (f6, f7, f8) = F
        d0, d1, d2, d3, d4, d5 = a0 - f0, a1 - f1, a2 - f2, a3 - f3, a4 - f4, a5 - f5
        d6, d7, d8 = a6 - f6, a7 - f7, a8 - f8
        sq = d0 * d0 + d1 * d1 + d2 * d2 + d3 * d3 + d4 * d4
        sq += d5 * d5 + d6 * d6 + d7 * d7 + d8 * d8
        self._noise += 0.05 * (math.sqrt(sq / 3.0) - self._noise)
        self._rows = F
        return np.array(F)

    def update(
        self,
        tips_in_palm: np.ndarray | None,
        t: float,
        palm_scale: float = 1.0,
        *,
        e_mean_raw: float | None = None,
    ) -> IntentState:
        """Advance by one frame.

        Args:
            tips_in_palm: (3, 3) thumb, index, middle tips in {P} (m), or None when missing.
            t: timestamp (s).
            palm_scale: the hand's palm length (m), for relative gate thresholds.
            e_mean_raw: the mean pairwise distance of ``tips_in_palm`` (m) when the caller has it
                (:func:`~dextwist.geometry.elementwise.pair_distances`, summed and divided by 3).
        """
        c = self.config
        dt_frame = (t - self._t_prev) if self._t_prev is not None else 1.0 / c.default_rate
        dt_frame = max(dt_frame, 1e-4)
        self._t_prev = t
        dt_valid = (t - self._t_last) if self._t_last is not None else dt_frame
        P = self._accept(None if tips_in_palm is None else np.asarray(tips_in_palm, float), dt_valid)
        if P is None:
            return self._state(False, False, 0.0, valid=False, relatched=False, P=None)
        gap = self._t_last is not None and (t - self._t_last) > self.gate.config.max_gap
        self._t_last = t
        if e_mean_raw is None or not c.open_raw:
            e_mean_raw = self._closure_mean(P)
        tri = tripod_shape(self._rows)  # of the filtered tips P, as floats
        # closing/opening rates over a short window: of the filtered tips for the gate (robust to
        # tracking noise), of the raw tips for the opening test (less lag)
        e_f = tri.closure
        rate_f = self._closure_rate(self._hist_f, t, (e_f[0] + e_f[1] + e_f[2]) / 3.0)
        rate = self._closure_rate(self._hist_r, t, e_mean_raw)
        # the closure rate tracking noise alone gives over the rate's window (filtered tips)
        floor = c.settle_noise * self._noise / max(self.gate.config.t_on, 0.1)
        dmin = tri.min_distance if not tri.degenerate else 0.0
        ev = self.gate.update(tri.max_distance, dmin, dt_frame, palm_scale, rate_f, settle_floor=floor)
        if not ev.active or ev.activated:
            self._remember_settled(tri, rate_f, palm_scale, t, gap, floor)
        if ev.activated:
            if tri.degenerate:  # the gate refuses degenerate tripods, but be explicit
                return self._state(False, False, 0.0, valid=True, relatched=False, P=P)
            nx, ny, nz = tri.normal
            a = (nx, ny, nz) if nz >= 0 else (-nx, -ny, -nz)  # on the palm side (+z of {P})
            self._a_task = self._a_prev = a
            self._e_grip = e_mean_raw
            self._frozen = False
            self._theta_at_activation = self.theta_task
            self._latch_reference(self._pre)
            self._pre = []
            self._ep_hist = []
            self.episode += 1
            return self._state(True, False, 0.0, valid=True, relatched=False, P=P)
        if ev.restarted:  # a hover: what it measured was the closing, not twist
            self.theta_task, self._ep_hist = self._theta_at_activation, []
        elif ev.deactivated:
            self._roll_back_release(t, e_mean_raw)
        if ev.deactivated or not ev.active:
            self._a_task = None
            self._measured_last = False
            return self._state(
                False, ev.deactivated, 0.0, valid=True, relatched=False, P=P, restarted=ev.restarted
            )
        # active, continuing
        if self._e_grip is not None:
            self._ep_hist.append((t, e_mean_raw - self._e_grip, math.nan))
        skip = self._skip
        if c.open_tol > 0 and self._e_grip is not None and not tri.degenerate:
            dev = e_mean_raw - self._e_grip
            # thresholds above the tracking noise (estimated online from raw − filtered tips)
            tol = max(c.open_tol, 2.5 * self._noise)
            if dev < -tol:  # closing further: the grip's size follows, the frame is not measured
                self._e_grip += 0.5 * dev
                return skip(P)
            v = (
                max(self.gate.config.v_settle, 2.5 * self._noise / 0.1)
                if self.gate.config.v_settle > 0
                else 0
            )
            if dev > tol or (v > 0 and rate > v):
                self._frozen = True
                return skip(P)  # opening: not turning, not measured (the filter waits)
            self._e_grip += c.open_follow * dev
            thr = max(c.freeze_tol, c.freeze_noise * self._noise)
            if c.freeze_noise > 0 and (dev > thr or (self._frozen and dev > c.freeze_resume * thr)):
                self._frozen = True
                return skip(P)  # maybe the release beginning: θ held (the grip's size still follows)
            self._frozen = False
        if gap or self._P_ref is None:
            # a long gap: the operator may have re-placed the tips; a new reference, no twist across
            self._latch_reference([(t, _centred(self._P_last_raw))])
            return self._state(False, False, 0.0, valid=True, relatched=True, P=P)
        if tri.degenerate:
            return skip(P)
        nx, ny, nz = tri.normal
        px, py, pz = self._a_prev
        a = (nx, ny, nz) if nx * px + ny * py + nz * pz >= 0 else (-nx, -ny, -nz)
        tx, ty, tz = self._a_task
        if a[0] * tx + a[1] * ty + a[2] * tz < math.cos(math.radians(c.outlier_deg)):
            return skip(P)
        self._a_prev = a
        # this frame's twist since the reference: the least-squares in-plane rotation of the raw tips
        # (the filter smooths it; filtering the tips first would only add lag)
        self._measure(_centred(self._P_last_raw), t)
        if self._t_anchor is not None and t - self._t_anchor > c.anchor_window:
            self._kf.freeze_anchor()  # the anchor is refined over the frames around activation only
            self._t_anchor = None
        lim = c.dtheta_max * dt_frame
        target = self._theta_at_activation + self._theta_base + self._kf.twist
        dtheta = min(max(target - self.theta_task, -lim), lim)
        self.theta_task += dtheta
        if c.axis_smoothing > 0:
            w0, w1 = 1.0 - c.axis_smoothing, c.axis_smoothing
            mx, my, mz = w0 * tx + w1 * a[0], w0 * ty + w1 * a[1], w0 * tz + w1 * a[2]
            mn = math.sqrt(mx * mx + my * my + mz * mz)
            self._a_task = (mx / mn, my / mn, mz / mn)
        return self._state(False, False, dtheta, valid=True, relatched=False, P=P)

    def _roll_back_release(self, t: float, e_mean_raw: float) -> None:
        """The episode ends at ``t``: undo the twist integrated in the release's first frames (see
        ``rollback_tol``), i.e. set θ_task back to its value before the unbroken run of frames, up to
        this one, in which the tripod was open wider than the grip."""
        c = self.config
        h, self._ep_hist = self._ep_hist, []
        if c.rollback_window <= 0 or self._e_grip is None or not h:
            return
        tol = max(c.rollback_tol, c.rollback_noise * self._noise)
        if e_mean_raw - self._e_grip <= tol:
            return  # not opening (an episode ended otherwise): nothing to undo
        j = len(h)
        while j > 0 and h[j - 1][1] > tol and h[j - 1][0] >= t - c.rollback_window - 1e-9:
            j -= 1
        if j == 0 or j == len(h):
            return  # the whole episode was open (no held frame to go back to), or nothing to undo
        self.theta_task = h[j - 1][2]

    def _skip(self, P: np.ndarray) -> IntentState:
        """An active frame that is not measured (opening, closing, degenerate, an outlier normal)."""
        self._measured_last = False
        return self._state(False, False, 0.0, valid=True, relatched=False, P=P)

    def _remember_settled(self, tri, rate_f: float, scale: float, t: float, gap: bool, floor: float) -> None:
        """Keep the raw tips of the recent frames (``anchor_window`` s) in which the tripod was closed
        and settled, as the gate wants it before it activates (for the grip's anchor)."""
        g = self.gate.config
        k = scale if g.relative else 1.0
        ok = not tri.degenerate and tri.max_distance < g.d_on * k
        ok = ok and (g.v_settle <= 0 or abs(rate_f) <= max(g.v_settle * k, floor))
        if not ok or gap:
            self._pre = []
            if not ok:
                return
        self._pre.append((t, _centred(self._P_last_raw)))
        while self._pre[0][0] < t - self.config.anchor_window - 1e-9:
            self._pre.pop(0)

    def _latch_reference(self, frames: list[tuple[float, list[list[float]]]]) -> None:
        """A new reference: the first of ``frames`` ((t, centred raw tips), the last one is this frame);
        the others are measured against it, and the grip is anchored on the filtered angle at the last."""
        t0, self._P_ref = frames[0]
        self._theta_base = self.theta_task - self._theta_at_activation
        sigma = self._angle_noise.sigma
        self._kf.start(sigma * sigma)
        self._angle_noise.break_run()
        self._measured_last = False
        self._t_kf = t0
        for t, P_c in frames[1:]:
            self._measure(P_c, t)
        self._kf.anchor()
        self._t_anchor = frames[-1][0]

    def _measure(self, P_c: list[list[float]], t: float) -> None:
        """Measure the centred raw tips ``P_c`` at ``t`` s against the reference and filter the angle."""
        z = inplane_rotation(self._P_ref, P_c, self._a_task)
        kf = self._kf
        kf.predict(max(t - self._t_kf, 0.0))
        self._t_kf = t
        z += 2.0 * math.pi * round((kf.y - z) / (2.0 * math.pi))  # unwrapped near the prediction
        if not self._measured_last:
            self._angle_noise.break_run()
        self._angle_noise.add(z)
        self._measured_last = True
        sigma = self._angle_noise.sigma
        kf.update(z, sigma * sigma)

    def _closure_rate(self, h: list[tuple[float, float]], t: float, e_mean: float) -> float:
        """Rate (m/s) of the mean tip distance over the last ``max(t_on, 0.1)`` s (history ``h``): a
        window, so that tracking noise does not look like closing."""
        window = max(self.gate.config.t_on, 0.1)
        h.append((t, e_mean))
        while len(h) > 2 and h[1][0] <= t - window:
            h.pop(0)
        t0, e0 = h[0]
        return (e_mean - e0) / (t - t0) if t > t0 else 0.0

    def _closure_mean(self, P: np.ndarray) -> float:
        """Mean pairwise tip distance (m) of the raw (``open_raw``: less lag) or filtered tips."""
        Q = self._P_last_raw if self.config.open_raw and self._P_last_raw is not None else P
        e = pair_distances(Q).tolist()
        return (e[0] + e[1] + e[2]) / 3.0

    def _state(
        self,
        activated: bool,
        deactivated: bool,
        dtheta: float,
        *,
        valid: bool,
        relatched: bool,
        P: np.ndarray | None,
        restarted: bool = False,
    ) -> IntentState:
        active = self.gate.active
        if active and self._ep_hist and math.isnan(self._ep_hist[-1][2]):
            tt, dev, _ = self._ep_hist[-1]
            self._ep_hist[-1] = (tt, dev, self.theta_task)
            while self._ep_hist[0][0] < tt - 2.0 * self.config.rollback_window - 1e-9:
                self._ep_hist.pop(0)
        return IntentState(
            active=active,
            activated=activated,
            deactivated=deactivated,
            theta_task=self.theta_task,
            theta_target=self.theta_task - self._theta_at_activation if active else 0.0,
            axis=None if (not active or self._a_task is None) else np.array(self._a_task),
            dtheta=dtheta,
            episode=self.episode,
            valid=valid,
            relatched=relatched,
            tips_in_palm=P,
            restarted=restarted,
        )
