"""Vision Pro hand-tracking messages ↔ :class:`~dextwist.human.frame.HandFrame` (the avp-stream
conventions, checked against avp-stream 2.51's ``streamer.py`` and ``utils/grpc_utils.py``).

- A ``Matrix4x4`` message holds ``mRC`` = row R, column C; like avp-stream, only rows 0–2 are read and
  the last row is taken as (0, 0, 0, 1) (newer apps put other data in row 3 of some matrices).
- ``wristMatrix`` is the wrist pose in the app's y-up world frame. avp-stream converts it to z-up by
  left-multiplying ``YUP2ZUP`` (a +90° rotation about x: (x, y, z)_yup → (x, −z, y)_zup). The skeleton's
  ``jointMatrices`` are relative to the wrist and are *not* converted. World joint poses are
  ``YUP2ZUP @ wrist @ joint``; a keypoint is the translation of its joint pose.
- Joint order: avp-stream's ``JOINT_NAMES`` — 0 wrist; 1–4 thumbKnuckle, thumbIntermediateBase,
  thumbIntermediateTip, thumbTip; then index, middle, ring, little (5–9, 10–14, 15–19, 20–24)
  Metacarpal, Knuckle, IntermediateBase, IntermediateTip, Tip; 25 forearmWrist, 26 forearmArm in the
  27-joint skeleton of newer apps (any further entries carry other data and are ignored). That is
  DexTwist's ``avp25`` / ``avp27`` layout (design §3.1), so indices map one to one.

Only numpy is needed here; message objects come from :mod:`dextwist.sources._proto` (protobuf).
"""

from __future__ import annotations

import numpy as np

from dextwist.errors import InputError
from dextwist.human.frame import HandFrame
from dextwist.human.layouts import get_layout

#: avp-stream's y-up → z-up conversion of the wrist (and head) poses.
YUP2ZUP = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
ZUP2YUP = YUP2ZUP.T

_FIELDS = ("m00", "m01", "m02", "m03", "m10", "m11", "m12", "m13", "m20", "m21", "m22", "m23")


def matrix_from_msg(m) -> np.ndarray:
    """(4, 4) float of a ``Matrix4x4`` message (rows 0–2 read, last row (0, 0, 0, 1))."""
    T = np.eye(4)
    T[:3, :] = np.array([getattr(m, f) for f in _FIELDS], dtype=float).reshape(3, 4)
    return T


def fill_matrix(m, T: np.ndarray) -> None:
    """Write a (4, 4) matrix into a ``Matrix4x4`` message (all 16 entries)."""
    T = np.asarray(T, dtype=float)
    for r in range(4):
        for c in range(4):
            setattr(m, f"m{r}{c}", float(T[r, c]))


def joint_positions(hand_msg, n: int) -> np.ndarray | None:
    """(n, 3) translations of the first ``n`` joint matrices (wrist frame), or None if fewer."""
    joints = hand_msg.skeleton.jointMatrices
    if len(joints) < n:
        return None
    return np.array([(joints[k].m03, joints[k].m13, joints[k].m23) for k in range(n)], dtype=float)


def hand_to_frame(hand_msg, *, hand: str = "right", timestamp: float, layout: str = "avp25") -> HandFrame:
    """A :class:`HandFrame` (world frame, z up) from one ``Hand`` message.

    A hand that is not tracked in this message — no wrist matrix, fewer joints than the layout needs, a
    wrist rotation that is not a rotation (all zeros), or non-finite values — gives a frame whose
    keypoints are NaN and which has no wrist pose: the retargeter then holds its last command and the
    intent estimator treats it as a gap (design §3.4).
    """
    L = get_layout(layout)
    if L.name not in ("avp25", "avp27"):
        raise InputError(f"the Vision Pro stream gives layouts avp25 or avp27, not {L.name!r}")
    nan = HandFrame(np.full((L.n, 3), np.nan), L, timestamp, hand)
    if not hand_msg.HasField("wristMatrix"):
        return nan
    P = joint_positions(hand_msg, L.n)
    if P is None:
        return nan
    W = YUP2ZUP @ matrix_from_msg(hand_msg.wristMatrix)
    R = W[:3, :3]
    if not (np.all(np.isfinite(W)) and np.all(np.isfinite(P))) or abs(np.linalg.det(R) - 1.0) > 0.05:
        return nan
    kp = P @ R.T + W[:3, 3]
    return HandFrame(kp, L, timestamp, hand, T_wrist_to_world=W, frame="world")


def update_to_frame(msg, *, hand: str = "right", timestamp: float, layout: str = "avp25") -> HandFrame:
    """The chosen hand of a ``HandUpdate`` message as a :class:`HandFrame`."""
    if hand not in ("right", "left"):
        raise InputError(f"hand must be 'right' or 'left', got {hand!r}")
    return hand_to_frame(
        msg.right_hand if hand == "right" else msg.left_hand, hand=hand, timestamp=timestamp, layout=layout
    )


def fill_hand(hand_msg, keypoints_world: np.ndarray, T_wrist_to_world: np.ndarray) -> None:
    """Write one hand into a ``Hand`` message as the app would send it: the wrist pose in the y-up
    world frame and one joint matrix per keypoint, relative to the wrist (identity rotation — a
    recording keeps positions only)."""
    W = np.asarray(T_wrist_to_world, float)
    fill_matrix(hand_msg.wristMatrix, ZUP2YUP @ W)
    local = (np.asarray(keypoints_world, float) - W[:3, 3]) @ W[:3, :3]
    del hand_msg.skeleton.jointMatrices[:]
    for p in local:
        m = hand_msg.skeleton.jointMatrices.add()
        m.m00 = m.m11 = m.m22 = m.m33 = 1.0
        m.m03, m.m13, m.m23 = float(p[0]), float(p[1]), float(p[2])
