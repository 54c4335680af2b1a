"""The face pinch: a tripod whose contacts sit on a plate's two faces (a key's bow, issue 16).

The thumb presses one face, the index and middle, side by side, the other. The three contacts are
not collinear in the plane across the plate's turning axis, so the tripod geometry of design §3.3
holds unchanged: its normal is the turning axis and its in-plane turn the plate's turn (the gate and
the intent estimator recognise the pinch as a tripod, measured on ``key_unlock``: docs/simulation.md
"Key"). What the plate adds is a *functional representation estimated from the contact geometry*
(the paper's discussion): the plate's frame — its mid-plane between the thumb and the fingers, the
direction across it, the direction along its width — which a grip strategy needs to close on the
faces and to open away from them (:mod:`dextwist.pipeline.strategies.key_grip`).

Supported contact sets: the three tripod tips only, in two arrangements the same geometry describes —
round (caps, knobs: every tip on a rim about the axis) and faces (this module). Both look alike to the
tips' positions alone (a cap's thumb at 180° and index and middle at ±35° also have index and middle
on one side), so the object, not the pinch, decides: the config's grip strategy (``twist.grip.strategy
= "key"`` for a plate). :func:`face_pinch` checks that a pinch *can* be a face pinch (index and middle
on one side of the mid-plane, the thumb on the other) and gives the plate's frame. A lateral pinch
(the thumb pad against the side of the index's middle phalanx, two contacts) is not supported: two
contacts define no turning axis, and the robot's index phalanx has no pad to press.

Frames: whichever frame the tips are given in (the palm frame, in the pipeline); metres.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dextwist.errors import DegenerateTripodError


class FacePinch(NamedTuple):
    """A plate held on its faces by the thumb (one face) and the index and middle (the other).

    Attributes:
        axis: (3,) unit turning axis (the tripod's normal, oriented as the caller's ``axis``).
        centre: (3,) the point of the axis on the plate's mid-plane: midway between the thumb and the
            mean of index and middle across the plate, centred between index and middle along its width
            (the plate centred on the fingers that hold its face; the thumb may sit off its middle).
        normal: (3,) unit, across the plate, from the fingers' face toward the thumb's (⊥ axis).
        width: (3,) unit, along the plate's width: axis × normal.
        gap: thumb-to-fingers distance across the plate (m).
        spread: index-to-middle distance along the width (m).
        offsets: (3, 2) each tip's (across, along) coordinates from ``centre`` (m).
        faces: the index and middle are on one side of the mid-plane and the thumb on the other, and
            index and middle are nearer each other across the plate than ``skew`` × the gap.
    """

    axis: np.ndarray
    centre: np.ndarray
    normal: np.ndarray
    width: np.ndarray
    gap: float
    spread: float
    offsets: np.ndarray
    faces: bool


def face_pinch(tips: np.ndarray, axis: np.ndarray, skew: float = 0.5) -> FacePinch:
    """The plate frame of a pinch of ``tips`` (3, 3) (thumb, index, middle) about unit ``axis`` (3,).

    Raises :class:`~dextwist.errors.DegenerateTripodError` when the thumb is on the fingers' line
    across the axis (no direction across the plate)."""
    P = np.asarray(tips, dtype=float)
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    fingers = 0.5 * (P[1] + P[2])
    d = P[0] - fingers
    d = d - (d @ a) * a
    gap = float(np.linalg.norm(d))
    if not np.isfinite(gap) or gap < 1e-4:
        raise DegenerateTripodError(f"face pinch: thumb {gap * 1e3:.2f} mm from the fingers across the axis")
    n = d / gap
    w = np.cross(a, n)
    c = fingers + 0.5 * gap * n  # across: midway; along the width: centred on index and middle
    rel = P - c
    across, along = rel @ n, rel @ w
    faces = bool(
        across[0] > 0 and across[1] < 0 and across[2] < 0 and abs(across[1] - across[2]) < skew * gap
    )
    return FacePinch(
        a, c, n, w, gap, float(abs(along[1] - along[2])), np.column_stack([across, along]), faces
    )


def face_pinch_goals(fp: FacePinch, half_gap: float, spread: float) -> np.ndarray:
    """(3, 3) tip goals of the face pinch closed on a plate: the thumb ``half_gap`` (m) from the
    mid-plane on its side, on the axis' line across; index and middle ``half_gap`` on the other side,
    ``spread`` (m) apart along the width, each keeping its side of the axis (index ``+`` where it was)."""
    side = 1.0 if fp.offsets[1, 1] >= fp.offsets[2, 1] else -1.0
    c, n, w = fp.centre, fp.normal, fp.width
    return np.array(
        [
            c + half_gap * n,
            c - half_gap * n + side * 0.5 * spread * w,
            c - half_gap * n - side * 0.5 * spread * w,
        ]
    )
