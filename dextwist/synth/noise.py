"""Tracking imperfections for synthetic recordings: noise, dropped frames, glitches, confidence.

All draws come from a caller's ``numpy.random.Generator``; every kind of imperfection has its own
child stream (:func:`noise_rngs`), so the same seed gives the same noise whatever else is switched on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dextwist.errors import InputError
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.human.layouts import Layout, get_layout

GLITCH_FINGERS = TRIPOD_ROLES  # the tripod fingers (dextwist.geometry.tripod)
DROPPED_CONFIDENCE = 0.0
GLITCH_CONFIDENCE = 0.2


@dataclass(frozen=True)
class NoiseModel:
    """What to do to the keypoints.

    Attributes:
        noise_mm: σ of isotropic Gaussian noise per keypoint and frame (mm).
        dropout: expected share of frames with missing keypoints (0–1): bursts start at random and
            last ``burst_mean`` frames on average (geometric lengths); a burst loses every keypoint
            (NaN rows) or, with probability ``tips_only_share``, the five fingertips only.
        glitch_rate: probability per frame that one tripod tip (thumb, index or middle) jumps by
            ``glitch_mm`` (uniform range, random direction) for that single frame.
        single_tip_share: of the bursts that are not whole frames, the share that loses one
            tripod tip only (the rest lose all five fingertips).
        n_glitches: this many more single glitch frames (at frames the caller allows, e.g. in
            grips); each moves one tripod tip or, with probability ``glitch_hand_share``, every
            keypoint of the hand by ``glitch_mm``.
        glitch_confidence: the confidence a glitched keypoint reports (1: the tracker does not know).
        confidence: ``ones`` (1 on every tracked keypoint) or ``egodex``: slowly varying values
            like the Vision Pro's in the EgoDex samples (fingertips 0.2–0.9, the middle tip lowest;
            docs/intent.md), 0 on missing keypoints in both.
    """

    noise_mm: float = 0.0
    dropout: float = 0.0
    glitch_rate: float = 0.0
    burst_mean: float = 2.0
    tips_only_share: float = 0.5
    glitch_mm: tuple[float, float] = (30.0, 80.0)
    single_tip_share: float = 0.0
    n_glitches: int = 0
    glitch_hand_share: float = 0.0
    glitch_confidence: float = GLITCH_CONFIDENCE
    confidence: str = "ones"

    def __post_init__(self) -> None:
        if self.noise_mm < 0 or not (0 <= self.dropout < 1) or not (0 <= self.glitch_rate <= 1):
            raise InputError(f"bad noise model {self}")
        if (
            self.n_glitches < 0
            or not (0 <= self.single_tip_share <= 1)
            or not (0 <= self.glitch_hand_share <= 1)
        ):
            raise InputError(f"bad noise model {self}")
        if self.confidence not in ("ones", "egodex"):
            raise InputError(f"confidence must be 'ones' or 'egodex', got {self.confidence!r}")
        if self.burst_mean < 1:
            raise InputError(f"burst_mean must be at least 1 frame, got {self.burst_mean}")


@dataclass
class NoiseEvents:
    """What was done: dropped (T,) bool frames with missing keypoints, tips_only (T,) bool of those
    only the tips, glitch (T,) int keypoint index that jumped (−1 none)."""

    dropped: np.ndarray
    tips_only: np.ndarray
    glitch: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def noise_rngs(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators for the noise, dropout and glitch draws of a seed."""
    children = np.random.SeedSequence([int(seed), 7919]).spawn(5)  # (the first three as ever)
    names = ("noise", "dropout", "glitch", "glitch_n", "confidence")
    return {k: np.random.default_rng(c) for k, c in zip(names, children, strict=True)}


def dropout_mask(rng: np.random.Generator, T: int, dropout: float, burst_mean: float) -> np.ndarray:
    """(T,) bool: an alternating renewal process of kept runs and dropped bursts.

    Bursts have geometric lengths of mean ``burst_mean``; kept runs geometric lengths of mean
    ``burst_mean (1 − dropout) / dropout``, so the long-run dropped share is ``dropout``.
    """
    out = np.zeros(T, bool)
    if dropout <= 0 or T == 0:
        return out
    mean_gap = burst_mean * (1.0 - dropout) / dropout
    p_gap = 1.0 / (1.0 + mean_gap)  # kept runs: geometric − 1 (≥ 0), mean ``mean_gap``
    t = int(rng.geometric(p_gap)) - 1
    while t < T:
        n = int(rng.geometric(1.0 / burst_mean))
        out[t : t + n] = True
        t += n + int(rng.geometric(p_gap)) - 1
    return out


# EgoDex-like confidences: median fingertip values of the samples (thumb, index, middle, ring, little)
_TIP_CONFIDENCE = {"thumb": 0.75, "index": 0.65, "middle": 0.38, "ring": 0.5, "little": 0.55}


def egodex_confidence(rng: np.random.Generator, T: int, lay: Layout) -> np.ndarray:
    """(T, J) slowly varying confidences like the EgoDex samples': ~0.97 on the wrist and palm, the
    fingertips around their medians (:data:`_TIP_CONFIDENCE`) ± 0.2, within 0.1–1."""
    conf = np.clip(0.97 + rng.normal(0.0, 0.02, (T, lay.n)), 0.0, 1.0)
    t = np.arange(T) / 30.0
    for f, j in lay.tips.items():
        per = rng.uniform(1.0, 4.0, 3)
        ph = rng.uniform(0.0, 2 * np.pi, 3)
        wobble = np.sum(np.sin(2 * np.pi * t[:, None] / per + ph), axis=1) / 3.0
        conf[:, j] = np.clip(_TIP_CONFIDENCE[f] + 0.2 * wobble + rng.normal(0.0, 0.05, T), 0.1, 1.0)
    return conf


def apply_noise(
    keypoints: np.ndarray,
    layout: str | Layout,
    model: NoiseModel,
    seed: int,
    glitch_where: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, NoiseEvents]:
    """Noisy keypoints (T, J, 3) m, confidence (T, J) in [0, 1] and the events, for a seed.

    Order: Gaussian noise, then glitches, then dropped keypoints (NaN, confidence 0); a glitched
    keypoint gets confidence ``glitch_confidence``, all else 1 (or EgoDex-like values). The
    ``n_glitches`` frames are drawn among ``glitch_where`` (T,) bool (default: every frame). The
    input is not modified.
    """
    lay = get_layout(layout)
    kp = np.array(keypoints, dtype=float, copy=True)
    T, J, _ = kp.shape
    rngs = noise_rngs(seed)
    conf = np.ones((T, J)) if model.confidence == "ones" else egodex_confidence(rngs["confidence"], T, lay)
    if model.noise_mm > 0:
        kp += rngs["noise"].normal(0.0, model.noise_mm * 1e-3, kp.shape)
    glitch = np.full(T, -1, int)
    if model.n_glitches > 0:
        r = rngs["glitch_n"]
        cand = np.flatnonzero(np.ones(T, bool) if glitch_where is None else glitch_where)
        # frames at least 3 apart, so each glitch is a single frame
        picks: list[int] = []
        for t in r.permutation(cand):
            if all(abs(int(t) - p) >= 3 for p in picks):
                picks.append(int(t))
            if len(picks) == model.n_glitches:
                break
        tips = np.array([lay.tips[f] for f in GLITCH_FINGERS])
        for t in picks:
            d = r.normal(size=3)
            d *= r.uniform(*model.glitch_mm) * 1e-3 / np.linalg.norm(d)
            if r.random() < model.glitch_hand_share:
                kp[t] += d
                conf[t] = np.minimum(conf[t], model.glitch_confidence)
                glitch[t] = J  # J: the whole hand
            else:
                j = int(tips[r.integers(len(tips))])
                kp[t, j] += d
                conf[t, j] = model.glitch_confidence
                glitch[t] = j
    if model.glitch_rate > 0:
        r = rngs["glitch"]
        hit = r.random(T) < model.glitch_rate
        tips = np.array([lay.tips[f] for f in GLITCH_FINGERS])
        which = tips[r.integers(0, len(tips), T)]
        d = r.normal(size=(T, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        mag = r.uniform(*model.glitch_mm, T) * 1e-3
        idx = np.flatnonzero(hit)
        kp[idx, which[idx]] += d[idx] * mag[idx, None]
        conf[idx, which[idx]] = model.glitch_confidence
        glitch[idx] = which[idx]
    r = rngs["dropout"]
    dropped = dropout_mask(r, T, model.dropout, model.burst_mean)
    tips_only = np.zeros(T, bool)
    if dropped.any():
        # one kind per burst
        starts = np.flatnonzero(dropped & ~np.concatenate([[False], dropped[:-1]]))
        kinds = r.random(len(starts)) < model.tips_only_share
        burst_id = np.clip(np.cumsum(dropped & ~np.concatenate([[False], dropped[:-1]])) - 1, 0, None)
        tips_only = dropped & kinds[burst_id]
        tip_idx = np.array(list(lay.tips.values()))
        full = dropped & ~tips_only
        kp[full] = np.nan
        conf[full] = DROPPED_CONFIDENCE
        single = np.zeros(T, bool)
        if model.single_tip_share > 0:  # (drawn only then: the other streams stay as they were)
            one = r.random(len(starts)) < model.single_tip_share
            which = np.array([lay.tips[f] for f in GLITCH_FINGERS])[r.integers(0, 3, len(starts))]
            single = tips_only & one[burst_id]
            rows = np.flatnonzero(single)
            kp[rows, which[burst_id[rows]]] = np.nan
            conf[rows, which[burst_id[rows]]] = DROPPED_CONFIDENCE
        rows = np.flatnonzero(tips_only & ~single)
        kp[np.ix_(rows, tip_idx)] = np.nan
        conf[np.ix_(rows, tip_idx)] = DROPPED_CONFIDENCE
        glitch[full] = -1
        glitch[tips_only & np.isin(glitch, tip_idx)] = -1
    return kp, conf, NoiseEvents(dropped, tips_only, glitch)
