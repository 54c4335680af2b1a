"""A PyBullet scene with one robot hand carried by a fixed constraint, under joint position control.

Frames and units:
- the world frame {W} of the scene is the robot base frame of the arm command (design §3.10): the hand's
  mount frame is driven to ``arm_cmd`` (4×4, metres) in {W}; gravity acts along {W}'s −z by default;
- joint vectors ``q`` (n,) are in radians, in :attr:`RobotHand.joint_names` order (Pinocchio's order,
  which is *not* PyBullet's joint-index order; the scene maps names);
- Bullet reports a link's pose at its centre of mass; :meth:`SimScene.T_world_palm` and the base
  constraint convert through the URDF inertial frames, so every pose this module returns is of a URDF
  frame.

The base follows its target through a ``JOINT_FIXED`` constraint to the world whose child frame is moved
every frame (``changeConstraint`` with ``base_max_force``), so the hand is a dynamic body that contacts
can push against; joints are driven by ``POSITION_CONTROL`` servos limited to ``max_torque``
(``hand.servo = "rigid"``) or by a compliant PD loop (``"pd"``).
See :mod:`dextwist.sim.servo` for the PD loop.
"""

from __future__ import annotations

import contextlib
import os
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from dextwist.errors import RobotDescriptionError, SimError
from dextwist.geometry.so3 import exp3, log3
from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.robot.description import RobotDescription, load_description
from dextwist.robot.meshes import pybullet_urdf
from dextwist.robot.model import RobotHand
from dextwist.sim.config import PadContact, SimConfig
from dextwist.sim.fingertips import capsule_fingertips
from dextwist.sim.servo import PDServo


def pose_to_matrix(pos: Sequence[float], quat: Sequence[float]) -> np.ndarray:
    """(4, 4) from a position and an (x, y, z, w) quaternion."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(np.asarray(quat, dtype=float)).as_matrix()
    T[:3, 3] = pos
    return T


def matrix_to_pose(T: np.ndarray) -> tuple[list[float], list[float]]:
    """Position and (x, y, z, w) quaternion of a (4, 4) pose."""
    return list(map(float, T[:3, 3])), list(map(float, Rotation.from_matrix(T[:3, :3]).as_quat()))


def inv_pose(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid (4, 4) pose."""
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


@dataclass(frozen=True)
class TipSphere:
    """The collision sphere at the end of one finger: link index, centre in the link's COM frame (m),
    radius (m)."""

    link: int
    local: np.ndarray
    radius: float


def pad_dynamics(
    pad: PadContact, lateral_friction: float, mu_object: float, anchor: bool = True
) -> dict[str, float | bool]:
    """``changeDynamics`` keywords of a fingertip link with contact ``pad`` and Coulomb μ
    ``lateral_friction``, pressing an object of μ ``mu_object``; ``anchor``: Bullet's friction anchor.

    Bullet's pair coefficient is pad·μ_object + μ_pad·object (``btManifoldResult``): a pad that carries
    the pair's value alone (``pad.pair``; the object then gets 0, :meth:`SimScene.object_surface_friction`)
    is given it divided by the object's μ.
    """
    scale = 1.0 / mu_object if pad.pair and mu_object > 0 else 1.0
    kw: dict[str, float | bool] = {
        "lateralFriction": lateral_friction,
        "spinningFriction": pad.spinning * scale,
        "rollingFriction": pad.rolling * scale,
        "frictionAnchor": anchor,
    }
    if pad.stiffness is not None and pad.damping is not None:
        kw["contactStiffness"] = pad.stiffness
        kw["contactDamping"] = pad.damping
    return kw


def configure_world(bc: Any, cfg: SimConfig) -> None:
    """Give the Bullet client ``bc`` the world parameters of ``cfg``: its step, its solver's iterations
    and its contact breaking threshold (:class:`~dextwist.sim.config.SimConfig`)."""
    bc.setPhysicsEngineParameter(
        fixedTimeStep=cfg.time_step,
        numSolverIterations=cfg.solver_iterations,
        numSubSteps=0,
        contactBreakingThreshold=cfg.contact_breaking_threshold,
    )


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence the C-level stdout for a moment (Bullet's connect prints ``argv[0]=`` every time)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no fd 1 (a detached process): nothing to silence
        yield
        return
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def connect(gui: bool = False):
    """A Bullet client (``p.DIRECT`` headless, or the GUI)."""
    import pybullet as p
    from pybullet_utils import bullet_client

    if gui:
        if sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        ):
            # (Bullet's GUI ends the whole process when it finds no X server)
            raise SimError(
                "Bullet's GUI needs a display: DISPLAY is not set (run without --gui, or under xvfb-run)"
            )
        try:
            return bullet_client.BulletClient(connection_mode=p.GUI)
        except Exception as e:  # pybullet.error: no OpenGL context
            raise SimError(f"cannot open Bullet's GUI: {e}") from e
    with _quiet_stdout():
        return bullet_client.BulletClient(connection_mode=p.DIRECT)


class SimScene:
    """One robot hand in a PyBullet world.

    Args:
        robot: bundled robot name, role-file path or a loaded :class:`RobotDescription`.
        config: the simulation parameters.
    """

    def __init__(self, robot: str | os.PathLike | RobotDescription, config: SimConfig | None = None) -> None:
        import pybullet as p

        self.p = p
        self.config = cfg = config or SimConfig()
        desc = robot if isinstance(robot, RobotDescription) else load_description(robot)
        self.hand = RobotHand(desc)
        self.desc = desc
        self.bc = connect(cfg.gui)
        bc = self.bc
        configure_world(bc, cfg)
        bc.setGravity(*cfg.gravity)
        if cfg.gui:
            bc.configureDebugVisualizer(p.COV_ENABLE_GUI, 0)
        flags = p.URDF_USE_INERTIA_FROM_FILE
        if cfg.hand.self_collision:
            flags |= p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_ALL_PARENTS
        urdf, dropped = pybullet_urdf(desc.urdf)  # .glb visuals (PyBullet reads none) left out
        if dropped:
            warnings.warn(
                f"{desc.urdf.name}: PyBullet cannot read {len(dropped)} visual mesh(es) "
                f"({dropped[0]}, ...); they are left out of the simulation (its contacts use the "
                "collision geometry)",
                stacklevel=2,
            )
        if cfg.hand.fingertip == "capsule":
            urdf, _ = capsule_fingertips(urdf)
        self.body = bc.loadURDF(str(urdf), useFixedBase=False, flags=flags)
        self._index_joints()
        self._couple_mimic_joints()
        self._init_frames()
        self._init_dynamics()
        self.constraint: int | None = None
        self.T_base_target = np.eye(4)  # the base constraint's target now (mount frame in {W})
        self.T_base_command = np.eye(4)  # the last arm command (a ramp's end; the target runs ahead)
        self._base_ramp: tuple[np.ndarray, np.ndarray] | None = None  # (from, to) over the next step()
        self.q_target = self.hand.neutral()
        self.objects: list = []
        self.sent = 0  # number of joint-target commands sent
        self.on_send: Callable[[np.ndarray], None] | None = None  # observer of every target sent

    # ---- setup -------------------------------------------------------------------------------
    def _index_joints(self) -> None:
        bc, b = self.bc, self.body
        self.n_pb = bc.getNumJoints(b)
        name_to_pb: dict[str, int] = {}
        self.link_name: dict[int, str] = {-1: bc.getBodyInfo(b)[0].decode()}
        self.parent: dict[int, int] = {}
        self._effort: dict[str, float] = {}
        for j in range(self.n_pb):
            info = bc.getJointInfo(b, j)
            name_to_pb[info[1].decode()] = j
            self.link_name[j] = info[12].decode()
            self.parent[j] = info[16]
            self._effort[info[1].decode()] = float(info[10])
        missing = [nm for nm in self.hand.joint_names if nm not in name_to_pb]
        if missing:
            raise RobotDescriptionError(f"PyBullet does not see joints {missing} of {self.desc.urdf.name}")
        self.pb_joints = np.array([name_to_pb[nm] for nm in self.hand.joint_names], dtype=int)
        self.link_index = {nm: j for j, nm in self.link_name.items()}
        # links of each finger: every link below one of its joints
        self.finger_links: dict[str, set[int]] = {}
        for role, f in self.desc.fingers.items():
            roots = {name_to_pb[j] for j in f.joints}
            links = set()
            for j in range(self.n_pb):
                k = j
                while k != -1:
                    if k in roots:
                        links.add(j)
                        break
                    k = self.parent[k]
            self.finger_links[role] = links
        self.link_role: dict[int, str] = {j: r for r, ls in self.finger_links.items() for j in ls}

    def _couple_mimic_joints(self, max_force: float = 100.0) -> None:
        """A gear constraint per URDF mimic joint, q_m = a q_p + b, so that the coupled joints move
        together under contact as the hand's linkage makes them (their motors get the same, coupled
        targets); PyBullet's gear keeps q_p − q_m / a at −b / a."""
        name_to_pb = dict(zip(self.hand.joint_names, self.pb_joints.tolist(), strict=True))
        self.gears: list[int] = []
        for m in self.hand.mimic:
            if m.multiplier == 0.0:
                continue
            c = self.bc.createConstraint(
                self.body,
                name_to_pb[self.hand.joint_names[m.primary]],
                self.body,
                name_to_pb[m.name],
                self.p.JOINT_GEAR,
                [0, 1, 0],
                [0, 0, 0],
                [0, 0, 0],
            )
            self.bc.changeConstraint(
                c,
                gearRatio=-1.0 / m.multiplier,
                relativePositionTarget=-m.offset / m.multiplier,
                maxForce=max_force,
                erp=0.8,
            )
            self.gears.append(c)

    def _init_frames(self) -> None:
        bc, b, hand = self.bc, self.body, self.hand
        info = bc.getDynamicsInfo(b, -1)
        self.T_root_com = pose_to_matrix(info[3], info[4])  # base COM frame in the URDF root frame
        if hand.model.frames[hand.mount_fid].parentJoint != 0:
            raise RobotDescriptionError(f"mount frame {self.desc.mount_frame!r} must be fixed to the root")
        T_palm_root = hand.T_palm_to_root  # palm pose in the root frame
        self.T_root_palm = T_palm_root
        self.T_root_mount = T_palm_root @ hand.T_frame_to_palm(hand.neutral(), self.desc.mount_frame)
        # tip frames and tip collision spheres
        self.tip_link: dict[str, int] = {}
        self.tip_sphere: dict[str, TipSphere] = {}
        for role, f in self.desc.fingers.items():
            if f.tip not in self.link_index:
                raise RobotDescriptionError(f"tip frame {f.tip!r} is not a link PyBullet sees")
            self.tip_link[role] = self.link_index[f.tip]
            self.tip_sphere[role] = self._find_sphere(self.link_index[f.tip])
        # each tip sphere's centre in its tip frame's coordinates (both are fixed to the distal link)
        self.sphere_offsets: dict[str, np.ndarray] = {}
        for role in self.desc.fingers:
            st = bc.getLinkState(b, self.tip_link[role])
            T_tip = pose_to_matrix(st[4], st[5])
            s = self.tip_sphere[role]
            T_com = self.link_com_pose(s.link)
            c = T_com[:3, :3] @ s.local + T_com[:3, 3]
            self.sphere_offsets[role] = T_tip[:3, :3].T @ (c - T_tip[:3, 3])

    def _find_sphere(self, link: int) -> TipSphere:
        """The sphere collision shape nearest up the chain from ``link`` (the fingertip pad)."""
        p = self.p
        k = link
        while k != -1:
            for shape in self.bc.getCollisionShapeData(self.body, k):
                if shape[2] == p.GEOM_SPHERE:
                    return TipSphere(k, np.asarray(shape[5], dtype=float), float(shape[3][0]))
            k = self.parent[k]
        # no sphere: treat the tip frame as a point contact of radius 0
        return TipSphere(link, np.zeros(3), 0.0)

    def _init_dynamics(self) -> None:
        bc, b, c = self.bc, self.body, self.config.hand
        mt = c.max_torque
        if mt == "auto":
            mt = self.desc.motor_torque if self.desc.motor_torque is not None else "urdf"
        if mt == "urdf":
            self.max_torque = np.array(
                [self._effort[nm] if self._effort[nm] > 0 else 1.0 for nm in self.hand.joint_names]
            )
        else:
            self.max_torque = np.full(self.hand.n, float(mt))
        self.servo: PDServo | None = None
        if c.servo == "pd":
            jn = list(self.hand.joint_names)
            role_joints = {
                r: [jn.index(j) for j in f.joints if j in jn] for r, f in self.desc.fingers.items()
            }
            self.servo = PDServo(self.hand, c, self.config.time_step, role_joints)
        for j in range(-1, self.n_pb):
            bc.changeDynamics(b, j, linearDamping=0.0, angularDamping=0.0)
        self.pad: dict[str, PadContact] = {}
        mu_obj = self.config.object.lateral_friction
        for role in self.desc.fingers:
            pad = self.pad[role] = c.contact(self.tip_sphere[role].radius or 0.012)
            kw = pad_dynamics(pad, c.lateral_friction, mu_obj, c.friction_anchor)
            for j in self.finger_links[role]:
                bc.changeDynamics(b, j, **kw)

    def object_surface_friction(self, spinning: float, rolling: float) -> tuple[float, float]:
        """The object's own spinning / rolling coefficients (m) to give Bullet: as configured, or 0 when
        the fingertip pads carry the pair's values (``hand.pad = "soft"``)."""
        if any(p.pair for p in self.pad.values()):
            return 0.0, 0.0
        return spinning, rolling

    # ---- state -------------------------------------------------------------------------------
    def reset(self, q: np.ndarray, T_world_mount: np.ndarray) -> None:
        """Teleport the hand to configuration q (n,) with its mount frame at ``T_world_mount`` (4, 4)."""
        bc, b = self.bc, self.body
        q = self._safe_target(np.asarray(q, dtype=float), self.hand.neutral())
        T_com = T_world_mount @ inv_pose(self.T_root_mount) @ self.T_root_com
        pos, quat = matrix_to_pose(T_com)
        bc.resetBasePositionAndOrientation(b, pos, quat)
        bc.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0])
        for k, j in enumerate(self.pb_joints):
            bc.resetJointState(b, int(j), float(q[k]), 0.0)
        if getattr(self, "servo", None) is not None:
            self.servo.reset()
        if self.constraint is None:
            self.constraint = bc.createConstraint(
                b, -1, -1, -1, self.p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos, [0, 0, 0, 1], quat
            )
        self.T_base_target = np.array(T_world_mount, dtype=float)
        self.T_base_command = self.T_base_target.copy()
        self.set_base_target(T_world_mount)
        self.q_target = q
        self.send_targets(q)

    def set_base_target(self, T_world_mount: np.ndarray, ramp: bool = False) -> None:
        """Move the constraint's target: the mount frame goes to ``T_world_mount`` (4, 4) in {W}; with
        ``ramp`` (and ``hand.interpolate_base``) over the physics steps of the next :meth:`step`, from
        the present target (rotation along the geodesic, translation on a line), as an arm's controller
        interpolates between the commands of a 30–90 Hz stream."""
        T = np.asarray(T_world_mount, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            return
        if ramp and self.config.hand.interpolate_base:
            # from the last command, not from the target sent last (which ran ``base_lead_steps`` ahead
            # of it: ramping from there added the lead to every frame's start, and the hand's base
            # lagged the command by 0.1–0.8° in turn, alternately from frame to frame)
            self._base_ramp = (self.T_base_command.copy(), T.copy())
            self.T_base_command = T.copy()
            return
        self.T_base_command = T.copy()
        self._base_ramp = None
        self._send_base(T)

    def _send_base(self, T: np.ndarray) -> None:
        """The base constraint's target becomes ``T`` (4, 4, mount frame in {W})."""
        self.T_base_target = T.copy()
        pos, quat = matrix_to_pose(T @ inv_pose(self.T_root_mount) @ self.T_root_com)
        self.bc.changeConstraint(
            self.constraint,
            jointChildPivot=pos,
            jointChildFrameOrientation=quat,
            maxForce=self.config.hand.base_max_force,
        )

    def _safe_target(self, q: np.ndarray, fallback: np.ndarray) -> np.ndarray:
        """Finite and within limits: non-finite entries take the fallback's value, then clip."""
        q = np.array(q, dtype=float).reshape(self.hand.n)
        bad = ~np.isfinite(q)
        if np.any(bad):
            q[bad] = fallback[bad]
        return self.hand.clip(q)

    def send_targets(self, q: np.ndarray) -> None:
        """Send one joint-position target (n,) to the servos (made finite and clipped first)."""
        q = self._safe_target(q, self.q_target)
        assert np.all(np.isfinite(q)) and np.all(q >= self.hand.q_lower) and np.all(q <= self.hand.q_upper)
        if self.on_send is not None:
            self.on_send(q)
        if self.servo is not None:
            self.servo.goal = q
            self._pd_drive()
            self.sent += 1
            return
        c = self.config.hand
        n = self.hand.n
        self.bc.setJointMotorControlArray(
            self.body,
            [int(j) for j in self.pb_joints],
            self.p.POSITION_CONTROL,
            targetPositions=list(map(float, q)),
            targetVelocities=[0.0] * n,
            forces=list(map(float, self.max_torque)),
            positionGains=[c.position_gain] * n,
            velocityGains=[c.velocity_gain] * n,
        )
        self.sent += 1

    def gravity_torque(self, q: np.ndarray) -> np.ndarray:
        """Joint torques (n,) (N·m) that hold the fingers still against gravity at q (n,), with the hand at
        its actual orientation (the kinematic model's inertias, which are the URDF's)."""
        if self.servo is None:
            raise RuntimeError("gravity_torque needs the pd servo's model (hand.servo = 'pd')")
        return self.servo.gravity_torque(q, self.T_world_root()[:3, :3], self.config.gravity)

    def _pd_drive(self) -> None:
        """One physics step's motor commands of the PD servo (:class:`~dextwist.sim.servo.PDServo`)."""
        idx = [int(j) for j in self.pb_joints]
        states = self.bc.getJointStates(self.body, idx)
        touching = {
            role
            for pt in self.bc.getContactPoints(bodyA=self.body)
            if (role := self.link_role.get(pt[3])) is not None
        }
        v, force = self.servo.command(
            np.array([st[0] for st in states]),
            np.array([st[1] for st in states]),
            np.array([st[3] for st in states]),
            touching,
            self.T_world_root()[:3, :3],
            self.config.gravity,
            self.max_torque,
        )
        self.bc.setJointMotorControlArray(
            self.body,
            idx,
            self.p.VELOCITY_CONTROL,
            targetVelocities=list(map(float, v)),
            forces=list(map(float, force)),
            velocityGains=[1.0] * len(idx),
        )

    def step(
        self, n: int = 1, q_target: np.ndarray | None = None, on_substep: Callable[[int], None] | None = None
    ) -> None:
        """Advance ``n`` physics steps toward ``q_target`` (ramped from the previous target if the config
        says ``interpolate``); ``on_substep(k)`` runs after each step."""
        q_from = self.q_target
        q_to = q_from if q_target is None else self._safe_target(q_target, q_from)
        ramp, self._base_ramp = self._base_ramp, None
        if ramp is not None:
            T0, T1 = ramp
            w = log3(T1[:3, :3] @ T0[:3, :3].T)
        lead = self.config.hand.base_lead_steps
        for k in range(n):
            if ramp is not None:
                # ahead along the ramp by the constraint's own lag (it removes a quarter of its error
                # per step: a target moving at v is followed 4 steps behind, measured)
                s_b = (k + 1 + lead) / n
                T = np.eye(4)
                T[:3, :3] = exp3(s_b * w) @ T0[:3, :3]
                T[:3, 3] = T0[:3, 3] + s_b * (T1[:3, 3] - T0[:3, 3])
                self._send_base(T)
            if q_target is not None and (k == 0 or self.config.hand.interpolate):
                s = (k + 1) / n if self.config.hand.interpolate else 1.0
                self.send_targets(q_from + s * (q_to - q_from))
            elif self.servo is not None:
                self._pd_drive()  # the PD loop runs every physics step, on the held target
            for obj in self.objects:
                obj.before_step()
            self.bc.stepSimulation()
            if on_substep is not None:
                on_substep(k)
        self.q_target = q_to
        if self.config.gui and self.config.realtime:
            import time

            time.sleep(n * self.config.time_step)

    def q_actual(self) -> np.ndarray:
        """Measured joint positions (n,), rad."""
        return np.array([s[0] for s in self.bc.getJointStates(self.body, [int(j) for j in self.pb_joints])])

    def qd_actual(self) -> np.ndarray:
        """Measured joint velocities (n,), rad/s."""
        return np.array([s[1] for s in self.bc.getJointStates(self.body, [int(j) for j in self.pb_joints])])

    def T_world_root(self) -> np.ndarray:
        """Actual pose of the URDF root frame in {W}."""
        pos, quat = self.bc.getBasePositionAndOrientation(self.body)
        return pose_to_matrix(pos, quat) @ inv_pose(self.T_root_com)

    def T_world_palm(self) -> np.ndarray:
        """Actual pose of the robot palm frame in {W} (the frame of every palm-frame quantity)."""
        return self.T_world_root() @ self.T_root_palm

    def T_world_mount(self) -> np.ndarray:
        """Actual pose of the mount frame in {W} (compare with the arm command)."""
        return self.T_world_root() @ self.T_root_mount

    def T_world_palm_target(self) -> np.ndarray:
        """Pose of the robot palm frame in {W} where the base is going: the last arm command's (the end
        of the ramp of the next :meth:`step`)."""
        return self.T_base_command @ inv_pose(self.T_root_mount) @ self.T_root_palm

    def link_com_pose(self, link: int) -> np.ndarray:
        """(4, 4) pose of a link's centre-of-mass frame in {W}."""
        if link == -1:
            pos, quat = self.bc.getBasePositionAndOrientation(self.body)
        else:
            st = self.bc.getLinkState(self.body, link)
            pos, quat = st[0], st[1]
        return pose_to_matrix(pos, quat)

    def tip_frames_world(self, roles: Sequence[str] = TRIPOD_ROLES) -> np.ndarray:
        """(k, 3) actual positions of the fingertip frames (the role file's ``tip``) in {W}."""
        out = []
        for r in roles:
            st = self.bc.getLinkState(self.body, self.tip_link[r])
            out.append(st[4])
        return np.asarray(out, dtype=float)

    def tip_spheres_world(self, roles: Sequence[str] = TRIPOD_ROLES) -> tuple[np.ndarray, np.ndarray]:
        """(k, 3) actual centres (m, in {W}) and (k,) radii of the fingertip collision spheres."""
        C, R = [], []
        for r in roles:
            s = self.tip_sphere[r]
            T = self.link_com_pose(s.link)
            C.append(T[:3, :3] @ s.local + T[:3, 3])
            R.append(s.radius)
        return np.asarray(C), np.asarray(R)

    def commanded_tips_world(
        self, q: np.ndarray, roles: Sequence[str] = TRIPOD_ROLES, palm: str = "actual"
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where the fingertips of configuration q (n,) are, by the kinematic model, with the palm at its
        ``"actual"`` pose or at its ``"target"`` (:meth:`T_world_palm_target`): tip frames (k, 3),
        tip-sphere centres (k, 3) in {W} (m) and sphere radii (k,)."""
        if palm not in ("actual", "target"):
            raise ValueError(f"palm must be 'actual' or 'target', got {palm!r}")
        T_wp = self.T_world_palm() if palm == "actual" else self.T_world_palm_target()
        P, C = [], []
        for r in roles:
            T = T_wp @ self.hand.T_frame_to_palm(q, self.desc.fingers[r].tip)
            P.append(T[:3, 3])
            C.append(T[:3, :3] @ self.sphere_offsets[r] + T[:3, 3])
        return np.asarray(P), np.asarray(C), np.array([self.tip_sphere[r].radius for r in roles])

    def link_point_velocity(self, link: int, point: np.ndarray) -> np.ndarray:
        """Velocity (m/s, {W}) of the material point of ``link`` at world ``point``."""
        if link == -1:
            pos, _ = self.bc.getBasePositionAndOrientation(self.body)
            v, w = self.bc.getBaseVelocity(self.body)
        else:
            st = self.bc.getLinkState(self.body, link, computeLinkVelocity=1)
            pos, v, w = st[0], st[6], st[7]
        return np.asarray(v) + np.cross(np.asarray(w), np.asarray(point) - np.asarray(pos))

    # ---- teardown ----------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect from Bullet (idempotent)."""
        if getattr(self, "bc", None) is not None:
            with contextlib.suppress(Exception):  # already disconnected
                self.bc.disconnect()
            self.bc = None

    def __enter__(self) -> SimScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        with contextlib.suppress(Exception):
            self.close()
