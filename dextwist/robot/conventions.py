"""Convention checks of a role file: do ``palm_normal``, ``R_operator_to_palm`` and ``hand`` agree with
what the robot's kinematics show? (``dextwist hand`` prints them; docs/robot_description.md.)

Measured from the kinematics alone, in the palm frame:

- the *curl direction* of each non-thumb finger: its driven joints are sampled uniformly inside their
  limits (the other joints at neutral) and the tip's mean displacement from its neutral position, across
  the finger, is where it curls — whatever the order of its joints (abduction first or last, one joint
  or four); the neutral pose (zero, clipped) is taken as the open hand;
- the *finger direction*: from the finger's first joint to its neutral tip, averaged over the fingers;
- the *thumb side*: from the middle finger's first joint toward the index finger's and the thumb's.

The operator frame {O} (design §3.2) has x_O on the palm side, z_O toward the fingers and y_O toward the
thumb on a right hand (away from it on a left hand), so R_operator_to_palm's columns must be those three
directions and ``palm_normal`` the curl direction. A column that points more than 60° off is an error,
more than 25° a warning; the message gives the matrix (or vector) to write instead.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from dextwist.robot.description import format_matrix as fmt_matrix
from dextwist.robot.description import format_vector as fmt
from dextwist.robot.model import RobotHand

ERROR_COS = 0.5  # 60°
WARN_COS = 0.9  # ~25°
N_SAMPLES = 64


class ConventionReport(NamedTuple):
    """Measured directions (unit, palm frame), per-finger curl shares, and the findings."""

    curl: dict[str, float]  # per non-thumb finger: share of its tip motion along palm_normal
    curl_direction: np.ndarray  # (3,) where the fingers curl (the palm normal the kinematics show)
    finger_direction: np.ndarray  # (3,) palm → fingertips
    thumb_direction: np.ndarray  # (3,) middle → thumb side, across the palm
    suggested_R: np.ndarray  # noqa: N815 (3, 3) R_operator_to_palm the kinematics suggest
    errors: list[str]
    warnings: list[str]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.linalg.norm(v)), 1e-12)


def _snap(R: np.ndarray) -> np.ndarray:
    """R rounded to the nearest signed permutation when every column is within ~25° of an axis."""
    S = np.zeros((3, 3))
    for j in range(3):
        i = int(np.argmax(np.abs(R[:, j])))
        S[i, j] = np.sign(R[i, j])
    if np.all(np.abs(R[np.abs(S) > 0]) > WARN_COS) and abs(np.linalg.det(S) - 1.0) < 1e-9:
        return S
    return R


def _joint_origin(hand: RobotHand, q: np.ndarray, name: str) -> np.ndarray:
    m, d = hand.model, hand.data
    pin.forwardKinematics(m, d, hand.complete(q))
    p = d.oMi[m.getJointId(name)].translation
    T = hand.T_palm_to_root
    return T[:3, :3].T @ (p - T[:3, 3])


def check_conventions(hand: RobotHand, seed: int = 0) -> ConventionReport:
    """Measure the curl, finger and thumb directions and compare them with the role file."""
    d = hand.desc
    rng = np.random.default_rng(seed)
    q0 = hand.neutral()
    fingers = [r for r in d.fingers if r != "thumb"]
    curl_dirs, finger_dirs, curl = {}, [], {}
    for r in fingers:
        idx = hand.finger_joints([r])
        base = _joint_origin(hand, q0, d.fingers[r].joints[0])
        Q = np.repeat(q0[None], N_SAMPLES, axis=0)
        Q[:, idx] = rng.uniform(hand.q_lower[idx], hand.q_upper[idx], size=(N_SAMPLES, len(idx)))
        P = np.array([hand.tips_in_palm(q, [r])[0] for q in Q])
        ext = hand.tips_in_palm(q0, [r])[0]
        f = _unit(ext - base)
        D = P - ext
        c = D.mean(axis=0)
        c = _unit(c - (c @ f) * f)  # across the finger: curling also brings the tip back along f
        curl_dirs[r] = c
        curl[r] = float(c @ d.palm_normal)
        finger_dirs.append(f)
    n_est = _unit(np.sum(list(curl_dirs.values()), axis=0))
    f_est = _unit(np.sum(finger_dirs, axis=0))
    f_est = _unit(f_est - (f_est @ n_est) * n_est)
    mid = _joint_origin(hand, q0, d.fingers["middle"].joints[0])
    ind = _joint_origin(hand, q0, d.fingers["index"].joints[0])
    thumb_tip = hand.tips_in_palm(q0, ["thumb"])[0]
    across = _unit(np.cross(f_est, n_est))  # ± the thumb side, orthogonal to the other two
    side = (ind - mid) @ across + 0.5 * (thumb_tip - mid) @ across
    t_est = across if side > 0 else -across
    y_O = t_est if d.hand == "right" else -t_est
    R_s = _snap(np.column_stack([n_est, y_O, f_est]))
    other = "left" if d.hand == "right" else "right"
    mirrored = bool(np.linalg.det(R_s) < 0)  # no rotation fits: the kinematics are the other hand's
    if mirrored:
        R_s = _snap(np.column_stack([n_est, -y_O, f_est]))
    errors, warnings = [], []
    R = d.R_operator_to_palm

    def judge(cos: float, what: str, fix: str) -> None:
        if cos < ERROR_COS:
            errors.append(f"{what} (cos {cos:.2f}); fix: {fix}")
        elif cos < WARN_COS:
            warnings.append(f"{what} (cos {cos:.2f}); consider: {fix}")

    judge(
        float(d.palm_normal @ n_est),
        f"palm_normal {fmt(d.palm_normal)} is not the side the fingers curl toward ({fmt(n_est)})",
        f"palm_normal = {fmt(R_s[:, 0])}",
    )
    fixR = f"R_operator_to_palm = {fmt_matrix(R_s)}"
    if mirrored:
        fixR = f'set hand = "{other}" (the kinematics are a {other} hand\'s), with {fixR}'
    judge(
        float(R[:, 0] @ n_est),
        f"R_operator_to_palm maps the operator's palm-side normal x_O to {fmt(R[:, 0])}, but the fingers "
        f"curl toward {fmt(n_est)}",
        fixR,
    )
    judge(
        float(R[:, 2] @ f_est),
        f"R_operator_to_palm maps the operator's finger direction z_O to {fmt(R[:, 2])}, but the fingers "
        f"point along {fmt(f_est)}",
        fixR,
    )
    side_word = "toward" if d.hand == "right" else "away from"
    cos_y = float(R[:, 1] @ y_O)
    if cos_y < ERROR_COS and float(R[:, 0] @ n_est) >= ERROR_COS and float(R[:, 2] @ f_est) >= ERROR_COS:
        fix = fixR if mirrored else f'if the robot is a {other} hand, set hand = "{other}", otherwise {fixR}'
        errors.append(
            f"the thumb is on the {fmt(t_est)} side, but R_operator_to_palm maps y_O (which points "
            f"{side_word} the thumb on a {d.hand} hand) to {fmt(R[:, 1])}; fix: {fix}"
        )
    else:
        judge(cos_y, f"R_operator_to_palm maps y_O ({side_word} the thumb) to {fmt(R[:, 1])}", fixR)
    return ConventionReport(curl, n_est, f_est, t_est, R_s, errors, warnings)
