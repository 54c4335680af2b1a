"""From the pipeline's data to :class:`~dextwist.viz.scene.VizFrame`: live steps, recordings, results."""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np

from dextwist.errors import DegenerateTripodError, InputError
from dextwist.geometry.tripod import TRIPOD_ROLES, tripod_from_stack
from dextwist.human.frame import HandFrame
from dextwist.human.palm import operator_frame, palm_frame
from dextwist.objectives.twist import TwistObjective, TwistReference
from dextwist.robot.model import RobotHand
from dextwist.viz.scene import HandScene, VizFrame

TIP_RADIUS = 0.012  # m: fingertip sphere radius, subtracted from the tripod radius for the virtual object


def virtual_object(ref: TwistReference) -> tuple[np.ndarray, float]:
    """Pose (4, 4) and radius (m) of a virtual cap held by the latched robot tripod: centred on the
    tripod, its z the reference axis a_ref, its x toward the thumb (the reference tool frame)."""
    T = np.eye(4)
    T[:3, :3] = ref.R_ref
    T[:3, 3] = ref.c_ref
    radius = max(0.008, float(np.mean(ref.e_ref)) / np.sqrt(3.0) - TIP_RADIUS)
    return T, radius


class FrameBuilder:
    """Builds the drawn state of each frame for one scene.

    Args:
        scene: the scene (gives the robot, the human offset and the drawing frame).
        object_mode: ``"virtual"`` draws a cap held by the robot tripod during grips, turned by the
            grip's θ_robot; ``"none"`` draws no object; ``"auto"`` draws the simulated object when the data
            has one (``object_pose`` (T, 4, 4) in the robot palm frame and ``object_angle`` (T,) in a
            result file), else nothing.
    """

    def __init__(self, scene: HandScene, object_mode: str = "auto") -> None:
        if object_mode not in ("auto", "virtual", "none"):
            raise InputError(f"object mode must be auto, virtual or none, got {object_mode!r}")
        self.scene = scene
        self.hand: RobotHand = scene.hand
        self.desc = self.hand.desc
        self.object_mode = object_mode
        self._twist = TwistObjective(self.hand, self.hand.finger_joints(TRIPOD_ROLES))
        self._was_active = False
        self._ref: TwistReference | None = None

    def reset(self) -> None:
        self._was_active = False
        self._ref = None

    # ---- human -------------------------------------------------------------------------------
    def human(self, frame: HandFrame) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """Drawn keypoints (J, 3), vector targets (k, 3) and the rotation palm {P} → scene (3, 3);
        Nones when the frame's palm cannot be built."""
        L = frame.layout
        kp = frame.keypoints
        try:
            T_O = operator_frame(kp, L, frame.hand)
            T_P = palm_frame(kp, L, frame.hand)
        except InputError:
            return None, None, None
        R = self.desc.R_operator_to_palm @ T_O[:3, :3].T
        disp = self.scene.vector_origin + self.desc.vector_scaling * (kp - kp[L.wrist]) @ R.T
        targets = np.array([disp[L.tips[r]] for r in self.desc.vector_fingers])
        return disp + self.scene.human_offset, targets, R @ T_P[:3, :3]

    def _robot_sign(self, q: np.ndarray) -> float:
        tri = tripod_from_stack(self.hand.tips_in_palm(q, TRIPOD_ROLES))
        if tri.degenerate:
            return 1.0
        return 1.0 if tri.normal @ self.desc.palm_normal >= 0 else -1.0

    def _object_poses(self, res, T: int) -> np.ndarray | None:
        """The stored object's pose in the robot palm frame per frame ((T, 4, 4)), or None. A
        simulation result stores one world-fixed pose (4, 4) and the mount's actual pose per frame
        (``mount_actual`` (T, 4, 4)); a (T, 4, 4) ``object_pose`` is already in the palm frame."""
        if "object_pose" not in res:
            return None
        pose = np.asarray(res["object_pose"], float)
        if pose.shape == (T, 4, 4):
            return pose
        if pose.shape != (4, 4) or "mount_actual" not in res:
            raise InputError(
                f"object_pose has shape {pose.shape}: expected (T, 4, 4) in the palm frame, or (4, 4) in "
                "the world with mount_actual (T, 4, 4)"
            )
        T_world_mount = np.asarray(res["mount_actual"], float)
        T_palm_mount = self.hand.T_frame_to_palm(self.hand.neutral(), self.desc.mount_frame)
        T_world_palm = T_world_mount @ np.linalg.inv(T_palm_mount)
        return np.linalg.inv(T_world_palm) @ pose

    def _object(self, f: VizFrame, ref: TwistReference | None, theta_episode: float) -> None:
        if self.object_mode == "virtual" and f.active and ref is not None:
            f.object_pose, f.object_radius = virtual_object(ref)
            f.object_angle = float(theta_episode)

    # ---- live pipeline -----------------------------------------------------------------------
    def from_step(
        self, frame: HandFrame, result, rt=None, status: str = "", *, ref: TwistReference | None = None
    ) -> VizFrame:
        """The state after ``Retargeter.step(frame)`` returned ``result``. The latched reference (robot
        axis, virtual object) is ``ref``, or the result's latched grip (``rt`` is not needed)."""
        H, targets, R_P = self.human(frame)
        it = result.intent
        grip = getattr(result, "grip", None)
        if ref is None and grip is not None:
            ref = grip.reference
        latched = bool(it.active and ref is not None and np.isfinite(result.axis_dev))
        f = VizFrame(
            t=frame.timestamp,
            q=np.asarray(result.q, float),
            human=H,
            targets=targets,
            human_axis=(R_P @ it.axis) if (it.axis is not None and R_P is not None) else None,
            robot_axis=ref.a_ref.copy() if latched else None,
            robot_sign=ref.sign if latched else self._robot_sign(result.q),
            active=bool(it.active),
            theta_task=float(it.theta_task),
            theta_robot=float(result.theta_robot),
            episode=int(it.episode),
            held=bool(result.held),
            status=status,
        )
        self._object(f, ref if latched else None, result.theta_episode)
        return f

    # ---- stored results ----------------------------------------------------------------------
    def from_result(self, res: Mapping[str, np.ndarray], recording=None) -> Iterator[VizFrame]:
        """States of every frame of a result file (design §5), with the human from ``recording`` if
        given (same number of frames). The robot reference axis is re-latched from the stored
        configuration (``q_vector`` when present, as the retargeter does) at each grip's first frame."""
        self.reset()
        q = np.asarray(res["q"], float)
        T = len(q)
        if q.ndim != 2 or q.shape[1] != self.hand.n:
            raise InputError(
                f"result q has shape {q.shape}, the robot {self.desc.name} has {self.hand.n} joints"
            )
        if recording is not None and len(recording) != T:
            raise InputError(f"the recording has {len(recording)} frames, the result {T}")
        ts = np.asarray(res["timestamps"], float) if "timestamps" in res else np.arange(T) / 30.0
        qv = np.asarray(res["q_vector"], float) if "q_vector" in res else q
        active = np.asarray(res["active"], bool)
        episode = (
            np.asarray(res["episode"], int)
            if "episode" in res
            else np.cumsum(np.diff(np.concatenate([[False], active]).astype(int)) > 0)
        )
        held = np.asarray(res["held"], bool) if "held" in res else np.zeros(T, bool)
        obj_pose = self._object_poses(res, T)
        obj_angle = np.asarray(res["object_angle"], float) if "object_angle" in res else None
        th_ep = np.asarray(res["theta_episode"], float) if "theta_episode" in res else None
        th_task = np.asarray(res["theta_task"], float)
        th_robot = np.asarray(res["theta_robot"], float)
        ref: TwistReference | None = None
        theta0 = 0.0
        for t in range(T):
            if active[t] and not (t > 0 and active[t - 1]):
                try:
                    ref = self._twist.latch(qv[t])
                except DegenerateTripodError:
                    ref = None
                theta0 = th_robot[t - 1] if t > 0 else 0.0
            if not active[t]:
                ref = None
            H = targets = R_P = None
            if recording is not None:
                H, targets, R_P = self.human(recording[t])
            f = VizFrame(
                t=float(ts[t]),
                q=q[t],
                human=H,
                targets=targets,
                robot_axis=None if ref is None else ref.a_ref,
                robot_sign=ref.sign if ref is not None else self._robot_sign(q[t]),
                active=bool(active[t]),
                theta_task=float(th_task[t]),
                theta_robot=float(th_robot[t]),
                episode=int(episode[t]),
                held=bool(held[t]),
            )
            if recording is not None and R_P is not None and active[t]:
                # the operator's axis is not stored: the human tripod normal, palm-normal oriented
                kp = recording[t]
                P = np.array([kp.keypoints[kp.layout.tips[r]] for r in TRIPOD_ROLES])
                tri = tripod_from_stack(P)
                if not tri.degenerate:
                    Tp = palm_frame(kp.keypoints, kp.layout, kp.hand)
                    a = Tp[:3, :3].T @ tri.normal
                    f.human_axis = R_P @ (a if a[2] >= 0 else -a)
            if obj_pose is not None and self.object_mode == "auto":
                angle = float(obj_angle[t]) if obj_angle is not None else 0.0
                placed = np.isfinite(angle)  # (a simulated object exists from its placement on)
                f.object_pose = obj_pose[t] if placed else None
                f.object_angle = angle if placed else 0.0
                if "object_radius" in res:
                    f.object_radius = float(np.asarray(res["object_radius"]).reshape(-1)[0])
            else:
                ep = th_ep[t] if th_ep is not None else th_robot[t] - theta0
                self._object(f, ref, ep)
            yield f
