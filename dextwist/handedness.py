"""Right and left hands: a recording whose hand is not the robot's is an error, or is mirrored on request.

A mirrored right hand is a left hand. The mirror is the reflection y → −y, applied in the world frame to
the keypoints and the wrist position, and in the wrist frame to the wrist orientation, so the wrist pose
stays a proper rigid transform: R' = M R M, p' = M p, with M = diag(1, −1, 1) (the reflection the
synthetic generator uses between its right and left hands, :mod:`dextwist.synth.skeleton`). Keypoints
given in the wrist frame are mirrored by the same M. The truth of a generated recording follows: the
twist angle changes sign and the screw axis in the palm frame has its y negated (the palm frame of a
left hand is the mirror of the right one's).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dextwist.errors import HandednessError
from dextwist.human.frame import HandFrame
from dextwist.recording import Recording

MIRROR = np.diag([1.0, -1.0, 1.0])
OTHER = {"right": "left", "left": "right"}


def _mirror_points(p: np.ndarray) -> np.ndarray:
    return np.asarray(p, dtype=float) * np.array([1.0, -1.0, 1.0])


def _mirror_poses(T: np.ndarray | None) -> np.ndarray | None:
    """(..., 4, 4) poses mirrored: R → M R M, p → M p."""
    if T is None:
        return None
    T = np.array(T, dtype=float)
    T[..., :3, :3] = MIRROR @ T[..., :3, :3] @ MIRROR
    T[..., :3, 3] = _mirror_points(T[..., :3, 3])
    return T


def mirror_frame(frame: HandFrame) -> HandFrame:
    """The mirror image of one frame: the same motion made by the other hand."""
    return dataclasses.replace(
        frame,
        keypoints=_mirror_points(frame.keypoints),
        hand=OTHER[frame.hand],
        T_wrist_to_world=_mirror_poses(frame.T_wrist_to_world),
    )


def mirror_recording(rec: Recording) -> Recording:
    """The mirror image of a recording (keypoints, wrist poses, hand label and the known truth)."""
    truth = dict(rec.truth)
    for key in ("truth_theta", "truth_theta_world"):  # a mirror reverses every sense of turning
        if key in truth:
            truth[key] = -np.asarray(truth[key])
    if "truth_axis_in_palm" in truth:
        truth["truth_axis_in_palm"] = _mirror_points(truth["truth_axis_in_palm"])
    return dataclasses.replace(
        rec,
        keypoints=_mirror_points(rec.keypoints),
        hand=OTHER[rec.hand],
        wrist=_mirror_poses(rec.wrist),
        truth=truth,
        source=f"{rec.source} (mirrored)" if rec.source else "(mirrored)",
    )


def needs_mirror(input_hand: str, robot_hand: str, mirror: bool, robot: str = "the robot") -> bool:
    """Whether the input must be mirrored to drive ``robot_hand``: ``mirror`` opts in to mirroring an
    input of the other hand (an input of the robot's own hand is never mirrored).

    Raises:
        HandednessError: the hands differ and ``mirror`` is False; the message names the fix.
    """
    if input_hand == robot_hand:
        return False
    if not mirror:
        raise HandednessError(
            f"the input is a {input_hand} hand but {robot} is a {robot_hand} hand; use a "
            f"{input_hand}-hand robot (--robot with a {input_hand} role file), or mirror the input "
            "(--mirror on the command line, mirror = true in the config, mirror=True in Python)"
        )
    return True


# fingertip height above the palm (median over frames, palm lengths) below which a recording's keypoints
# are taken for the other hand: every real and generated recording tried gives +0.19 … +0.88 under its
# own label (the fingers curl toward the palm side, +z of the palm frame) and exactly the negative under
# the other (13 EgoDex samples, both hands; the MediaPipe recording; every synth family and gestures)
LABEL_CURL_MIN = -0.1


def curl_height(rec: Recording, hand: str | None = None) -> float:
    """Median over frames of the index, middle and ring tips' mean height above the palm plane, along the
    palm normal of ``hand``'s palm frame (design §3.2; default: the recording's own label), in palm
    lengths; NaN when no frame has the keypoints."""
    from dextwist.human.palm import palm_frames, palm_lengths

    L, kp = rec.layout, rec.keypoints
    with np.errstate(invalid="ignore", divide="ignore"):
        T = palm_frames(kp, L, hand or rec.hand)
        z, p_w = T[:, :3, 2], T[:, :3, 3]
        tips = [L.tips[f] for f in ("index", "middle", "ring")]
        h = np.mean([np.einsum("ij,ij->i", kp[:, t] - p_w, z) for t in tips], axis=0)
        h = h / palm_lengths(kp, L)
    h = h[np.isfinite(h)]
    return float(np.median(h)) if h.size else float("nan")


def check_label(rec: Recording) -> None:
    """A recording whose keypoints are plainly the other hand's than its ``hand`` label says (its
    fingers curl toward the back of the labelled palm) is a :class:`HandednessError` naming the fix:
    under the wrong label every twist would change sign."""
    h = curl_height(rec)
    if h < LABEL_CURL_MIN:
        other = OTHER[rec.hand]
        raise HandednessError(
            f"{rec.source or 'the recording'} is labelled hand = {rec.hand!r} (a file without a `hand` "
            f"array is taken as 'right'), but its keypoints are a "
            f"{other} hand's: its fingertips lie {-h:.2f} palm lengths behind the {rec.hand} palm "
            f"(median over frames; fingers curl toward the palm side); relabel it hand = {other!r}"
        )
