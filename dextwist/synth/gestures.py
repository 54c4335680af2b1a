"""Free-space gestures without a tripod grip (truth: no twist, never active).

In the right-hand wrist frame (see :mod:`dextwist.synth.skeleton`); the caller mirrors a left hand.
Gestures: ``wave`` (open, spread hand; the wrist waves), ``fist`` (thumb tucked: its tip pressed on the
index fingertip, so the tripod collapses — smallest distance < 5 mm — before the tips gather),
``point`` (index out, the others curled, the thumb on the middle finger), ``pinch`` (thumb–index pinch,
the middle finger extended, away), ``flex`` (each finger in turn curls and opens).
Whenever the thumb, index and middle tips are all within 5 cm of each other, the tripod is collapsed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dextwist.synth.motion import DEG, hold, n_frames, ramp
from dextwist.synth.scripts import OPEN_POSE_DEG
from dextwist.synth.skeleton import FINGER_ORDER, HandSkeleton

GESTURES: tuple[str, ...] = ("wave", "fist", "point", "pinch", "flex")
GESTURE_CODE = {"idle": 0, **{g: k + 1 for k, g in enumerate(GESTURES)}}

SPREAD_DEG = np.array(
    [
        [-25.0, -5.0, 0.0, 0.0],
        [-14.0, 0.0, 5.0, 3.0],
        [-2.0, 0.0, 5.0, 3.0],
        [10.0, 2.0, 5.0, 3.0],
        [20.0, 3.0, 5.0, 3.0],
    ]
)
FIST_DEG = np.array(
    [
        [30.0, 40.0, 60.0, 60.0],
        [0.0, 75.0, 90.0, 60.0],
        [0.0, 78.0, 92.0, 62.0],
        [2.0, 80.0, 95.0, 63.0],
        [4.0, 82.0, 95.0, 63.0],
    ]
)  # row 0: the thumb's own flexion in ``flex`` (in ``fist`` the thumb follows the index tip)
PINCH_INDEX_DEG = np.array([-3.0, 45.0, 55.0, 37.0])
RELAXED_RING_LITTLE_DEG = np.array([[4.0, 30.0, 40.0, 27.0], [8.0, 35.0, 40.0, 27.0]])
TUCK_OFFSET_MM = np.array([0.0, -3.0, 0.0])  # thumb tip from the index tip in the fist (collapsed), any scale
PINCH_OFFSET_MM = np.array([0.0, -6.0, 2.0])  # thumb tip from the index tip in the pinch
THUMB_GUESS_DEG = np.array([20.0, 5.0, 40.0, 30.0])


@dataclass
class GestureMotion:
    """q (T, 20) rad poses; gesture (T,) int8 codes (:data:`GESTURE_CODE`); wave (T,) in [0, 1],
    the waving envelope (the wrist pose waves by it)."""

    q: np.ndarray
    gesture: np.ndarray
    wave: np.ndarray


class _Builder:
    """Appends pose segments; the thumb may follow the index tip through the inverse kinematics."""

    def __init__(
        self, sk: HandSkeleton, rate: float, q0: np.ndarray, speed: float, rng: np.random.Generator
    ) -> None:
        self.sk, self.rate, self.speed, self.rng = sk, rate, speed, rng
        self.lo = np.concatenate([sk.chains[f].limits[:, 0] for f in FINGER_ORDER])
        self.hi = np.concatenate([sk.chains[f].limits[:, 1] for f in FINGER_ORDER])
        self.chunks: list[np.ndarray] = []
        self.codes: list[np.ndarray] = []
        self.waves: list[np.ndarray] = []
        self.cur = q0.copy()
        self.code = 0
        self.waving = 0.0

    def vary(self, q: np.ndarray, sigma_deg: float = 3.0) -> np.ndarray:
        """A pose (20,) with each angle jittered by N(0, sigma_deg), within the joint limits."""
        return np.clip(q + self.rng.normal(0.0, sigma_deg * DEG, q.shape), self.lo, self.hi)

    def n(self, dur: float) -> int:
        return n_frames(dur / self.speed, self.rate)

    def _push(self, q: np.ndarray, wave: np.ndarray | float = 0.0) -> None:
        self.chunks.append(q)
        self.codes.append(np.full(len(q), self.code, np.int8))
        self.waves.append(np.broadcast_to(np.asarray(wave, float), (len(q),)).copy())
        self.cur = q[-1].copy()

    def to(self, q_goal: np.ndarray, dur: float) -> None:
        self._push(ramp(self.cur, q_goal, self.n(dur)))

    def stay(self, dur: float, wave: bool = False) -> None:
        n = self.n(dur)
        env = np.sin(np.pi * np.arange(1, n + 1) / (n + 1)) ** 2 if wave else 0.0
        self._push(hold(self.cur, n), env)

    def thumb_follow(self, index_goal: np.ndarray, offset: np.ndarray, dur: float) -> None:
        """The index ramps to ``index_goal`` (4,) rad; the thumb tip stays at its tip + ``offset`` m."""
        q = ramp(self.cur, np.concatenate([self.cur[:4], index_goal, self.cur[8:]]), self.n(dur))
        targets = self.sk.chains["index"].tip(q[:, 4:8]) + offset
        q[:, :4], _ = self.sk.solve_tip_path("thumb", targets, self.cur[:4], tol=2e-4)
        self._push(q)

    def thumb_onto_index(self, q_index: np.ndarray, offset: np.ndarray) -> np.ndarray:
        """(4,) thumb angles putting the thumb tip at the index tip (for ``q_index``) + ``offset``."""
        target = self.sk.chains["index"].tip(q_index) + offset
        q, _ = self.sk.solve_tip("thumb", target, THUMB_GUESS_DEG * DEG)
        return q


def _pose(rows: np.ndarray) -> np.ndarray:
    return np.asarray(rows, float).reshape(-1) * DEG


def _gesture(b: _Builder, name: str) -> None:
    """Append one gesture (from and back to the open hand), its poses jittered by a few degrees."""
    s = b.sk.scale
    open_q = _pose(OPEN_POSE_DEG)
    fist_q = b.vary(_pose(FIST_DEG))
    b.code = GESTURE_CODE[name]
    if name == "wave":
        b.to(b.vary(_pose(SPREAD_DEG)), 0.4)
        b.stay(1.8, wave=True)
        b.to(open_q, 0.4)
    elif name == "fist":
        q = open_q.copy()
        q[4:8] = PINCH_INDEX_DEG * DEG
        q = b.vary(q)
        q_idx = q[4:8].copy()
        off = TUCK_OFFSET_MM * 1e-3
        q[:4] = b.thumb_onto_index(q_idx, off)
        b.to(q, 0.5)  # the thumb tucks onto the index tip while the middle is still out
        q[8:] = fist_q[8:]
        b.to(q, 0.4)  # middle, ring, little curl
        b.thumb_follow(fist_q[4:8], off, 0.4)  # the index curls, the thumb rides on it
        b.stay(0.6)
        b.thumb_follow(q_idx, off, 0.4)
        q = b.cur.copy()
        q[8:] = open_q[8:]
        b.to(q, 0.4)
        b.to(open_q, 0.5)
    elif name == "point":
        q = fist_q.copy()
        q[4:8] = b.vary(_pose(SPREAD_DEG) * 0.3)[4:8]  # the index points
        pts = b.sk.chains["middle"].points(q[8:12])
        target = 0.5 * (pts[0] + pts[1]) + np.array([0.0, -0.010, 0.012]) * s
        q[:4], _ = b.sk.solve_tip("thumb", target, THUMB_GUESS_DEG * DEG)
        b.to(q, 0.5)
        b.stay(0.8)
        b.to(open_q, 0.5)
    elif name == "pinch":
        q = open_q.copy()
        q[4:8] = PINCH_INDEX_DEG * DEG
        q[12:] = _pose(RELAXED_RING_LITTLE_DEG)
        q = b.vary(q)
        q[:4] = b.thumb_onto_index(q[4:8], PINCH_OFFSET_MM * s * 1e-3)
        b.to(q, 0.5)
        b.stay(0.7)
        b.to(open_q, 0.5)
    elif name == "flex":
        for f in range(5):
            q = open_q.copy()
            q[4 * f : 4 * f + 4] = fist_q[4 * f : 4 * f + 4] if f else _pose(FIST_DEG)[:4]
            b.to(q, 0.35)
            b.to(open_q, 0.35)
    else:  # pragma: no cover - guarded by GESTURES
        raise ValueError(name)
    b.code = 0
    b.stay(0.15)


NOMINAL_S = {"wave": 2.75, "fist": 3.35, "point": 1.95, "pinch": 1.85, "flex": 3.65}  # incl. trailing rest


def gesture_session(
    rng: np.random.Generator, skeleton: HandSkeleton, rate: float, duration: float
) -> GestureMotion:
    """Gestures in a random order (all five, repeated, as the duration allows) for ``duration`` s.

    The gestures that fit run at their natural speed and an open hand fills the rest; if even one
    does not fit, it is sped up. Exactly round(duration · rate) frames.
    """
    T = max(2, round(duration * rate))
    order: list[str] = []
    total = 0.3
    while True:
        perm = [GESTURES[i] for i in rng.permutation(len(GESTURES))]
        added = False
        for g in perm:
            if total + NOMINAL_S[g] <= duration - 0.3:
                order.append(g)
                total += NOMINAL_S[g]
                added = True
        if not added:
            break
    speed = 1.0
    if not order:
        order = [perm[0]]
        speed = (0.6 + NOMINAL_S[perm[0]]) / max(duration, 0.1)
    q_open = _pose(OPEN_POSE_DEG)
    b = _Builder(skeleton, rate, q_open, speed, rng)
    b.stay(rng.uniform(0.2, 0.4))
    for g in order:
        _gesture(b, g)
    q = np.concatenate(b.chunks)
    code = np.concatenate(b.codes)
    wave = np.concatenate(b.waves)
    if len(q) < T:
        pad = T - len(q)
        q = np.concatenate([q, hold(q[-1], pad)])
        code = np.concatenate([code, np.zeros(pad, np.int8)])
        wave = np.concatenate([wave, np.zeros(pad)])
    return GestureMotion(q[:T], code[:T], wave[:T])
