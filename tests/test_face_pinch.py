"""The face pinch (dextwist.intent.face_pinch): the plate's frame from three contacts."""

from __future__ import annotations

import numpy as np
import pytest

from dextwist.errors import DegenerateTripodError
from dextwist.intent.face_pinch import face_pinch, face_pinch_goals


def _frame(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A random rotation (3, 3) and origin (3,)."""
    r = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(r.normal(size=(3, 3)))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    return Q, r.normal(size=3) * 0.1


@pytest.mark.parametrize("seed", range(4))
def test_plate_frame_of_a_face_pinch(seed):
    R, o = _frame(seed)
    # plate coordinates: x across (toward the thumb), y along the width, z the axis
    local = np.array([[0.012, 0.001, 0.002], [-0.013, 0.011, -0.001], [-0.011, -0.012, 0.001]])
    P = local @ R.T + o
    fp = face_pinch(P, R[:, 2])
    assert fp.faces
    assert fp.normal @ R[:, 0] > 0.99 and abs(fp.normal @ R[:, 2]) < 1e-12
    assert fp.gap == pytest.approx(0.012 + 0.012, abs=1e-3)
    assert fp.spread == pytest.approx(0.023, abs=1e-3)
    g = face_pinch_goals(fp, 0.0125, 0.025)
    rel = (g - fp.centre) @ np.column_stack([fp.normal, fp.width, fp.axis])
    np.testing.assert_allclose(rel[:, 0], [0.0125, -0.0125, -0.0125], atol=1e-12)
    assert abs(rel[1, 1] - rel[2, 1]) == pytest.approx(0.025)
    # each finger keeps its side along the width
    assert np.sign(rel[1, 1]) == np.sign((P[1] - fp.centre) @ fp.width)


def test_a_pinch_with_a_finger_on_the_thumbs_side_is_not_a_face_pinch():
    P = np.array([[0.012, 0.0, 0.0], [0.008, 0.012, 0.0], [-0.012, -0.012, 0.0]])
    assert not face_pinch(P, [0, 0, 1.0]).faces


def test_thumb_on_the_fingers_line_is_degenerate():
    P = np.array([[0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, -0.01, 0.0]])
    with pytest.raises(DegenerateTripodError):
        face_pinch(P, [0, 0, 1.0])
