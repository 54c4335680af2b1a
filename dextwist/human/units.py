"""Plausibility of a hand's size: keypoints must be in metres.

A human palm (wrist to middle knuckle) is 6–12 cm long; anything outside :data:`PALM_LENGTH_RANGE_M`
is no hand in metres. Keypoints in millimetres (a palm of 90 "m"), centimetres or scaled by 1e6 are
caught here and reported with the unit they were most likely in, instead of giving no grip at all.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from dextwist.human.layouts import Layout

PALM_LENGTH_RANGE_M = (0.03, 0.30)  # m: wrist to middle knuckle of any plausible hand
TYPICAL_PALM_M = 0.09

# unit name → metres per unit (the candidates named when the size is implausible)
_UNITS = {
    "millimetres": 1e-3,
    "centimetres": 1e-2,
    "inches": 0.0254,
    "decimetres": 0.1,
    "micrometres": 1e-6,
    "kilometres": 1e3,
}


class UnitWarning(UserWarning):
    """Keypoints whose size is implausible for a hand in metres (probably another unit)."""


def likely_unit(palm_length: float) -> str | None:
    """The unit (of :data:`_UNITS`) in which a palm of ``palm_length`` "metres" has the most typical
    size, or None when no unit makes it plausible."""
    best, best_err = None, math.inf
    for name, metres in _UNITS.items():
        L = palm_length * metres
        if PALM_LENGTH_RANGE_M[0] <= L <= PALM_LENGTH_RANGE_M[1]:
            err = abs(math.log(L / TYPICAL_PALM_M))
            if err < best_err:
                best, best_err = name, err
    return best


def palm_length_problem(palm_length: float) -> str | None:
    """Why a palm length (m, wrist to middle knuckle) is implausible, naming the likely unit; None
    when it is plausible (or not finite: a missing keypoint is not a unit mistake)."""
    if not math.isfinite(palm_length):
        return None
    lo, hi = PALM_LENGTH_RANGE_M
    if lo <= palm_length <= hi:
        return None
    unit = likely_unit(palm_length)
    guess = (
        f"are the keypoints in {unit}? (multiply by {_UNITS[unit]:g} for metres)"
        if unit
        else "the keypoints are not a hand in metres"
    )
    return (
        f"the palm (wrist to middle knuckle) is {palm_length:.4g} m long, outside the "
        f"{lo * 100:.0f}–{hi * 100:.0f} cm of a human hand: {guess}"
    )


def median_palm_length(keypoints: np.ndarray, layout: Layout) -> float:
    """Median wrist-to-middle-knuckle length (m) over the frames of ``keypoints`` (T, J, 3) where both
    are finite (NaN when there is none)."""
    d = keypoints[:, layout.middle_knuckle] - keypoints[:, layout.wrist]
    with np.errstate(all="ignore"):
        L = np.sqrt((d * d).sum(axis=1))
    L = L[np.isfinite(L)]
    return float(np.median(L)) if L.size else math.nan


def warn_if_implausible(keypoints: np.ndarray, layout: Layout, what: str = "keypoints") -> None:
    """A :class:`UnitWarning` when one frame's keypoints (J, 3) have a palm too long for a hand in
    metres (shown once per call site by the warnings filter: a stream in millimetres warns, it does not
    flood). Too short a palm is not warned about: a collapsed frame is a tracking glitch, not a unit."""
    w, m = keypoints[layout.wrist].tolist(), keypoints[layout.middle_knuckle].tolist()
    dx, dy, dz = m[0] - w[0], m[1] - w[1], m[2] - w[2]  # (float products overflow to inf, never raise)
    L = math.sqrt(dx * dx + dy * dy + dz * dz)
    if PALM_LENGTH_RANGE_M[1] < L < math.inf:
        warnings.warn(f"{what}: {palm_length_problem(L)}", UnitWarning, stacklevel=3)
