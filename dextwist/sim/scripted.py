"""Scripted tripod grips without a human: close the thumb, index and middle on an object, turn it by a
commanded angle with small inverse-kinematics steps, release. Used to check the simulator (and the sign
convention of the object angle) independently of the retargeter.

Frames: IK targets are the role file's tip frames in the robot palm frame (metres); the object axis and
origin are in the world {W} and are brought into the palm frame through the hand's actual pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from dextwist.geometry.tripod import TRIPOD_ROLES, tripod_from_stack
from dextwist.pipeline.arm import rotation_about
from dextwist.robot.model import RobotHand
from dextwist.sim.config import ObjectConfig
from dextwist.sim.contacts import ContactAccumulator, sample_contacts
from dextwist.sim.objects import SimObject, add_object
from dextwist.sim.scene import SimScene, inv_pose


def pinch_pose(hand: RobotHand, side: float = 0.045, seed: np.ndarray | None = None) -> np.ndarray:
    """A closed tripod pinch (n,): thumb, index and middle tips form an equilateral triangle of ``side``
    metres (least squares over the tripod joints from a hand-picked seed, within the joint limits).

    The seed opposes the thumb (first thumb joint at 1.2 rad) and half-curls index and middle; it suits
    the Allegro and gives some pinch on other hands.
    """
    idx = hand.finger_joints(TRIPOD_ROLES)
    if seed is None:
        seed = hand.neutral()
        f = hand.desc.fingers
        curl = {"thumb": (1.2, 0.4, 0.4, 0.4), "index": (0.0, 0.8, 0.5, 0.4), "middle": (0.0, 0.8, 0.5, 0.4)}
        for role, vals in curl.items():
            ji = hand.joint_index(f[role].joints)
            seed[ji[: len(vals)]] = vals[: len(ji)]
        seed = hand.clip(seed)
    x0 = seed[idx]

    def res(x: np.ndarray) -> np.ndarray:
        q = seed.copy()
        q[idx] = x
        tri = tripod_from_stack(hand.tips_in_palm(q, TRIPOD_ROLES))
        return np.concatenate([10.0 * (tri.closure - side), 0.02 * (x - x0)])

    r = least_squares(res, x0, bounds=(hand.q_lower[idx], hand.q_upper[idx]))
    q = seed.copy()
    q[idx] = r.x
    return hand.clip(q)


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def points_jacobian(
    hand: RobotHand, q: np.ndarray, roles: Sequence[str], offsets: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Points fixed to the tip frames of ``roles`` — ``offsets`` (k, 3) in each tip frame's coordinates,
    default 0, i.e. the tip frames themselves — in the palm frame (k, 3), and their Jacobians (k, 3, n).

    The translational part is :meth:`RobotHand.tips_jacobian`; an offset adds −[R o]× J_ω.
    """
    import pinocchio as pin

    P, J = hand.tips_jacobian(q, roles)
    if offsets is None or not np.any(offsets):
        return P, J
    m, d = hand.model, hand.data
    R_rp = hand.T_palm_to_root[:3, :3].T  # root → palm rotation
    P, J = P.copy(), J.copy()
    for i, r in enumerate(roles):
        fid = hand.tip_fids[r]
        R = R_rp @ d.oMf[fid].rotation  # tip_jacobian's computeJointJacobians left the placements current
        Jw = R_rp @ hand.couple_jacobian(
            pin.getFrameJacobian(m, d, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[3:]
        )
        w = R @ offsets[i]
        P[i] += w
        J[i] -= _skew(w) @ Jw
    return P, J


def ik_tips(
    hand: RobotHand,
    q: np.ndarray,
    targets: np.ndarray,
    roles: Sequence[str] = TRIPOD_ROLES,
    joints: np.ndarray | None = None,
    iters: int = 10,
    damping: float = 1e-4,
    step_max: float = 0.1,
    offsets: np.ndarray | None = None,
) -> np.ndarray:
    """Damped least-squares IK of the tip frames of ``roles`` (or of points at ``offsets`` from them,
    see :func:`points_jacobian`) to ``targets`` (k, 3) in the palm frame, moving only ``joints``
    (default: the fingers of ``roles``), from q (n,), within the joint limits."""
    idx = hand.finger_joints(roles) if joints is None else np.asarray(joints, dtype=int)
    q = np.array(q, dtype=float)
    for _ in range(iters):
        P, J = points_jacobian(hand, q, roles, offsets)
        e = (np.asarray(targets) - P).reshape(-1)
        if np.max(np.abs(e)) < 1e-5:
            break
        A = J.reshape(-1, hand.n)[:, idx]
        dq = np.linalg.solve(A.T @ A + damping * np.eye(len(idx)), A.T @ e)
        dq = np.clip(dq, -step_max, step_max)
        q[idx] += dq
        q = hand.clip(q)
    return q


def sphere_offsets(scene: SimScene, roles: Sequence[str] = TRIPOD_ROLES) -> np.ndarray:
    """(k, 3) centre of each tip collision sphere in its tip frame's coordinates (m)."""
    return np.array([scene.sphere_offsets[r] for r in roles])


@dataclass
class ScriptedTwist:
    """What a scripted grip did, per control frame: time (s), commanded tip rotation (rad), object angle
    (rad), normal force (N) and slip (m per frame) per tripod finger, the phase name, and the object."""

    t: np.ndarray
    commanded: np.ndarray
    object_angle: np.ndarray
    force: np.ndarray
    slip: np.ndarray
    phase: np.ndarray
    obj: SimObject

    def at(self, phase: str) -> np.ndarray:
        """Object angles of one phase (``settle``, ``close``, ``twist``, ``hold``, ``release``, ``rest``)."""
        return self.object_angle[self.phase == phase]


def scripted_tripod_twist(
    scene: SimScene,
    angle: float,
    obj_cfg: ObjectConfig | None = None,
    *,
    side: float = 0.045,
    squeeze: float = 0.0005,
    open_by: float = 0.02,
    twist_time: float = 1.5,
    rate: float = 60.0,
) -> ScriptedTwist:
    """Grip an object with a scripted pinch, turn the tips by ``angle`` (rad, counter-clockwise about the
    object's axis, which is the tripod normal oriented along the palm normal), then open the fingers.

    The object's default here is a cap centred on the tip spheres' circumcentre (all three touch).
    Steps: reset the hand at a pinch of side ``side`` m with its mount at the world origin; place the
    object so that the tip spheres just touch its rim (zero interference); open the tip-sphere centres
    radially by ``open_by`` m; close them to ``squeeze`` m inside the rim; turn them about the object's
    axis by ``angle`` over ``twist_time`` s (IK every control frame at ``rate`` Hz); hold; relieve the
    squeeze and open again. The IK moves the sphere centres (points at a fixed offset from the role
    file's tip frames, which sit on the sphere surface), so that they stay on the rim's circle.
    """
    import dataclasses

    hand = scene.hand
    cfg = obj_cfg or ObjectConfig(centre="circumcentre")
    cfg = dataclasses.replace(cfg, interference=0.0)
    q_pinch = pinch_pose(hand, side)
    scene.reset(q_pinch, np.eye(4))
    n_sub = max(1, round(1.0 / (rate * scene.config.time_step)))
    scene.step(n_sub * 10, q_pinch)
    obj = add_object(scene, cfg)
    T_pw = inv_pose(scene.T_world_palm())
    a = T_pw[:3, :3] @ obj.axis  # object axis and origin in the palm frame
    o = T_pw[:3, :3] @ obj.origin + T_pw[:3, 3]
    off = sphere_offsets(scene)  # IK on the tip-sphere centres, which must stay on the rim's circle
    S0, _ = points_jacobian(hand, q_pinch, TRIPOD_ROLES, off)
    rad = (S0 - o) - np.outer((S0 - o) @ a, a)
    u = rad / np.linalg.norm(rad, axis=1, keepdims=True)  # contact normals of the round rim

    def ik(q_from: np.ndarray, targets: np.ndarray, iters: int = 30) -> np.ndarray:
        return ik_tips(hand, q_from, targets, iters=iters, offsets=off)

    S_closed = S0 - squeeze * u
    q_open = ik(q_pinch, S0 + open_by * u)
    q_closed = ik(q_pinch, S_closed)

    rows: list[tuple] = []
    acc = ContactAccumulator(dt=scene.config.time_step)

    def run(q_target: np.ndarray, phase: str, commanded: float) -> None:
        acc.reset()
        scene.step(n_sub, q_target, on_substep=lambda _k: acc.add(sample_contacts(scene, obj)))
        res = acc.result()
        rows.append((len(rows) / rate, commanded, obj.angle(), res["force"], res["slip"], phase))

    def ramp(q_a: np.ndarray, q_b: np.ndarray, frames: int, phase: str, commanded: float) -> None:
        for i in range(frames):
            run(q_a + (i + 1) / frames * (q_b - q_a), phase, commanded)

    # open the fingers before the object is there to be pushed (the object is already placed: the open
    # tips are clear of it), then settle, close and press
    scene.step(n_sub * 15, q_open)
    ramp(q_open, q_open, int(0.3 * rate), "settle", 0.0)
    ramp(q_open, q_closed, int(0.5 * rate), "close", 0.0)
    ramp(q_closed, q_closed, int(0.3 * rate), "close", 0.0)
    q = q_closed
    frames = max(1, int(twist_time * rate))
    for i in range(frames):
        th = angle * (i + 1) / frames
        R = rotation_about(a, th)
        q = ik(q, (S_closed - o) @ R.T + o, iters=5)
        run(q, "twist", th)
    ramp(q, q, int(0.3 * rate), "hold", angle)
    # let go: first relieve the squeeze, then open along the contact normals
    R = rotation_about(a, angle)
    S_end = (S_closed - o) @ R.T + o
    u_end = u @ R.T
    q_touch = ik(q, S_end + squeeze * u_end)
    q_rel = ik(q_touch, S_end + (open_by + squeeze) * u_end)
    ramp(q, q_touch, int(0.3 * rate), "release", angle)
    ramp(q_touch, q_rel, int(0.4 * rate), "release", angle)
    ramp(q_rel, q_rel, int(0.5 * rate), "rest", angle)
    t, c, ang, f, s, ph = zip(*rows, strict=True)
    return ScriptedTwist(np.array(t), np.array(c), np.array(ang), np.array(f), np.array(s), np.array(ph), obj)
