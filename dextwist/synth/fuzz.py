"""Fuzzed hand frames: a real-looking twist stream with broken frames mixed in, for robustness tests.

:func:`fuzz_frames` yields the keyword arguments of :class:`~dextwist.human.frame.HandFrame` (not frames:
some are of the wrong type on purpose, and building the frame must then raise a typed error). Most frames
are clean frames of a generated twist recording (so the pipeline really grips and turns); the others are
broken in one of the ways of :data:`FAULTS`: special values (NaN, ±inf, 1e300, 1e155, subnormals, zero)
in some keypoints or coordinates, noise, collapsed or collinear tips, another unit's scale, a mirrored
hand, timestamps that repeat, go back, jump or creep, odd confidences, broken wrist poses, and values of
the wrong type (None, strings, ragged lists, arrays). The sequence is a pure function of the seed.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from dextwist.recording import Recording

SPECIAL = (np.nan, np.inf, -np.inf, 1e300, -1e300, 1e155, 1e20, 1e6, 1e3, 0.0, -0.0, 5e-324, 1e-300)

#: the kinds of broken frame, with their relative weights
FAULTS: dict[str, float] = {
    "special_value": 3.0,
    "special_keypoint": 2.0,
    "noise": 1.0,
    "collapse": 0.5,
    "tips_together": 0.5,
    "collinear_tips": 0.5,
    "scale": 0.5,
    "mirror": 0.3,
    "timestamp": 1.0,
    "confidence": 1.0,
    "wrist_pose": 1.0,
    "bad_type": 1.0,
}


def fuzz_frames(
    rec: Recording, n: int, seed: int = 0, *, p_fault: float = 0.5, hold: int = 3
) -> Iterator[tuple[str, dict[str, Any]]]:
    """``n`` (fault name, HandFrame keyword arguments) pairs cycling through ``rec``'s frames; a fault
    lasts ``hold`` frames on average (a glitch is seldom one frame alone). ``fault`` is ``"clean"`` for
    untouched frames."""
    rng = np.random.default_rng(seed)
    names = list(FAULTS)
    w = np.array([FAULTS[k] for k in names])
    w = w / w.sum()
    T = len(rec)
    t_offset = 0.0
    fault, left = "clean", 0
    for i in range(n):
        k = i % T
        if k == 0 and i > 0:
            t_offset += float(rec.timestamps[-1] - rec.timestamps[0]) + 1.0
        if left <= 0:
            fault = str(rng.choice(names, p=w)) if rng.random() < p_fault / hold else "clean"
            left = int(rng.integers(1, 2 * hold)) if fault != "clean" else 1
        left -= 1
        args: dict[str, Any] = dict(
            keypoints=rec.keypoints[k].copy(),
            layout=rec.layout,
            timestamp=float(rec.timestamps[k]) + t_offset,
            hand=rec.hand,
            T_wrist_to_world=None if rec.wrist is None else rec.wrist[k].copy(),
            frame=rec.frame,
            confidence=None if rec.confidence is None else rec.confidence[k].copy(),
        )
        if fault != "clean":
            _apply(fault, args, rec, rng)
        yield fault, args


def _apply(fault: str, a: dict[str, Any], rec: Recording, rng: np.random.Generator) -> None:
    kp: np.ndarray = a["keypoints"]
    L = rec.layout
    J = kp.shape[0]
    tips = [L.tips[r] for r in ("thumb", "index", "middle")]
    if fault == "special_value":
        for _ in range(int(rng.integers(1, 4))):
            kp[rng.integers(J), rng.integers(3)] = SPECIAL[rng.integers(len(SPECIAL))]
    elif fault == "special_keypoint":
        key = [L.wrist, L.index_knuckle, L.middle_knuckle, L.little_knuckle, *tips, int(rng.integers(J))]
        kp[key[rng.integers(len(key))]] = SPECIAL[rng.integers(len(SPECIAL))]
    elif fault == "noise":
        kp += rng.normal(0.0, float(rng.choice([0.003, 0.03, 0.3, 3.0])), kp.shape)
    elif fault == "collapse":
        kp[:] = kp[rng.integers(J)]
    elif fault == "tips_together":
        kp[tips] = kp[tips[0]] + rng.normal(0.0, 1e-4, (3, 3))
    elif fault == "collinear_tips":
        d = kp[tips[1]] - kp[tips[0]]
        kp[tips[2]] = kp[tips[0]] + float(rng.uniform(-2, 2)) * d
    elif fault == "scale":
        kp *= float(rng.choice([1e-3, 1e-2, 10.0, 1e3, 1e6]))
    elif fault == "mirror":  # a mirrored hand, or one labelled with the other side
        if rng.random() < 0.5:
            kp[:, 0] = -kp[:, 0]
        else:
            a["hand"] = "left" if a["hand"] == "right" else "right"
    elif fault == "timestamp":
        choice = int(rng.integers(5))
        a["timestamp"] += (0.0, -float(rng.uniform(0.01, 5.0)), 1e6, 1e-12, 1e15)[choice]
    elif fault == "confidence":
        c = rng.choice([np.nan, -1.0, 0.0, 0.5, 2.0, np.inf], size=J)
        a["confidence"] = c if rng.random() < 0.7 else np.full(J, c[0])
    elif fault == "wrist_pose":
        T = np.eye(4) if a["T_wrist_to_world"] is None else a["T_wrist_to_world"]
        choice = int(rng.integers(5))
        if choice == 0:
            T = np.full((4, 4), np.nan)
        elif choice == 1:
            T = T.copy()
            T[:3, :3] *= 2.0  # not a rotation
        elif choice == 2:
            T = T.copy()
            T[:3, 3] = 1e300
        elif choice == 3:
            T = np.diag([1.0, 1.0, -1.0, 1.0]) @ T  # a reflection
        else:
            T = rng.normal(size=(4, 4))
        a["T_wrist_to_world"] = T
        a["frame"] = str(rng.choice(["world", "wrist"]))
    elif fault == "bad_type":
        choice = int(rng.integers(7))
        if choice == 0:
            a["timestamp"] = None
        elif choice == 1:
            a["timestamp"] = str(a["timestamp"])
        elif choice == 2:
            a["timestamp"] = np.array([a["timestamp"], a["timestamp"]])
        elif choice == 3:
            rows = kp.tolist()
            rows[int(rng.integers(J))] = rows[0][:2]
            a["keypoints"] = rows
        elif choice == 4:
            a["confidence"] = ["high"] * J
        elif choice == 5:
            a["keypoints"] = kp.astype(str)
        else:
            a["hand"] = str(rng.choice(["both", "RIGHT", ""]))
    else:  # pragma: no cover
        raise ValueError(fault)
