"""The DexTwist scene in Meshcat: robot hand, human skeleton, tripods, screw axes, object, angles.

Coordinates: the scene's world frame is the **robot palm frame** (the role file's ``palm_frame``), so
the robot hand sits at the origin exactly as the retargeter sees it. The human skeleton is drawn in the
same frame *as the vector retargeting sees it*: its keypoints relative to the wrist are expressed in the
operator frame {O}, rotated into the robot palm frame by the description's ``R_operator_to_palm`` and
scaled by the description's ``vector.scaling`` (design §3.8), with the wrist at the robot's
vector-origin frame — and then moved sideways by ``human_offset`` (default 0.30 m, away from the
robot's thumb) so both hands are seen side by side. The scaled human fingertips *without* the offset
are the vector stage's targets; they are drawn as small translucent spheres on the robot.

Every node is animatable with transforms, scales and visibility only (no geometry changes), so the same
drawing serves the live viewer and the recorded HTML animation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dextwist.geometry.tripod import TRIPOD_ROLES, tripod_from_stack
from dextwist.human.layouts import Layout, get_layout
from dextwist.robot.model import RobotHand
from dextwist.viz import geometry as vg
from dextwist.viz.geometry import mg

ROOT = "dextwist"

#: Colours (0xRRGGBB). The robot is blue, the human orange: tests look for both in screenshots.
COLORS: dict[str, int] = {
    "link": 0x3B6BB5,
    "tip": 0x8FB8F0,
    "human_joint": 0xFF7F0E,
    "human_bone": 0xD35400,
    "human_tripod": 0xC0392B,
    "human_axis": 0xE74C3C,
    "robot_tripod": 0x00A0A0,
    "robot_axis": 0x1F3FFF,
    "target": 0xFF7F0E,
    "object": 0xA8A8A8,
    "marker": 0x27AE60,
}
BACKGROUND = (0.96, 0.96, 0.97)
BONE_RADIUS = 0.0025  # flat background (top and bottom colours of meshcat's gradient)


@dataclass
class VizFrame:
    """What is drawn at one instant (all positions in the scene frame = robot palm frame, metres).

    Attributes:
        t: time (s).
        q: (n,) robot joint angles (rad).
        human: (J, 3) human keypoints as drawn (offset applied), or None.
        targets: (k, 3) the vector stage's fingertip targets on the robot, or None.
        human_axis: (3,) operator's screw axis a_task (unit) while the gate is on, else None.
        robot_axis: (3,) robot reference axis a_ref while a grip is latched, else None.
        robot_sign: ±1, orientation of the robot tripod normal (by the palm normal).
        active: the tripod gate is on.
        theta_task, theta_robot: accumulated turning (rad).
        episode: grip count.
        held: the input was unusable and the command is held.
        object_pose: (4, 4) object pose (its z = its turning axis) or None; object_angle its angle (rad).
        object_radius: cylinder radius (m).
        status: a free text line (e.g. "stream lost").
    """

    t: float
    q: np.ndarray
    human: np.ndarray | None = None
    targets: np.ndarray | None = None
    human_axis: np.ndarray | None = None
    robot_axis: np.ndarray | None = None
    robot_sign: float = 1.0
    active: bool = False
    theta_task: float = float("nan")
    theta_robot: float = float("nan")
    episode: int = 0
    held: bool = False
    object_pose: np.ndarray | None = None
    object_angle: float = 0.0
    object_radius: float = 0.02
    status: str = ""
    extra: dict = field(default_factory=dict)

    def text_lines(self) -> list[str]:
        """Lines of the angle read-out."""

        def deg(x: float) -> str:
            return "  n/a" if not np.isfinite(x) else f"{np.degrees(x):+6.1f}°"

        grip = f"grip {self.episode} ON" if self.active else ("held" if self.held else "no grip")
        lines = [f"θ_task  {deg(self.theta_task)}", f"θ_robot {deg(self.theta_robot)}", grip]
        if self.status:
            lines.append(self.status)
        return lines


class _LiveSink:
    """Draws into a meshcat Visualizer; skips commands that would not change anything."""

    def __init__(self, vis, merged: bool = False) -> None:
        self.vis = vis
        self.merged = merged
        self._pose: dict[str, np.ndarray] = {}
        self._vis: dict[str, bool] = {}

    def pose(self, path: str, T: np.ndarray, scale: np.ndarray | None = None) -> None:
        M = T if scale is None else T @ np.diag([*scale, 1.0])
        old = self._pose.get(path)
        if old is not None and np.array_equal(old, M):
            return
        self._pose[path] = M.copy()
        self.vis[path].set_transform(M)

    def visible(self, path: str, flag: bool) -> None:
        flag = bool(flag)
        if self._vis.get(path) is flag:
            return
        self._vis[path] = flag
        self.vis[path].set_property("visible", flag)

    def obj(self, path: str, obj) -> None:
        self.vis[path].set_object(obj)


class _AnimSink:
    """Writes one keyframe of a meshcat Animation."""

    def __init__(self, frame_vis) -> None:
        self.fv = frame_vis

    def pose(self, path: str, T: np.ndarray, scale: np.ndarray | None = None) -> None:
        f = self.fv[path]
        f.set_transform(T)
        f.set_property("scale", "vector3", [float(s) for s in (np.ones(3) if scale is None else scale)])

    def visible(self, path: str, flag: bool) -> None:
        self.fv[path].set_property("visible", "boolean", bool(flag))


def live_sink(vis, merged: bool = False) -> _LiveSink:
    """A sink drawing into ``vis``; ``merged``: the human as one mesh re-sent per frame (the scene must
    have been set up with ``live=True``)."""
    return _LiveSink(vis, merged)


def anim_sink(animation, vis, frame: float) -> _AnimSink:
    return _AnimSink(animation.at_frame(vis, frame))


class HandScene:
    """The scene of one robot hand (and optionally one human layout).

    Args:
        hand: the robot.
        layout: the human keypoint layout to draw (None: no human).
        human_offset: (3,) displacement of the drawn human hand in the scene frame; None chooses 0.30 m
            sideways, away from the robot thumb (0 overlays the scaled human hand on the robot).
        show_targets: draw the vector stage's fingertip targets on the robot.
        show_object: create the object nodes (a cylinder with a marker).
        colors: overrides of :data:`COLORS`.
    """

    def __init__(
        self,
        hand: RobotHand,
        layout: str | Layout | None = "avp25",
        *,
        human_offset: np.ndarray | None = None,
        show_targets: bool = True,
        show_object: bool = True,
        colors: dict[str, int] | None = None,
    ) -> None:
        import pinocchio as pin

        self._pin = pin
        self.hand = hand
        self.layout = get_layout(layout) if layout is not None else None
        self.colors = {**COLORS, **(colors or {})}
        self.show_targets = show_targets
        self.show_object = show_object
        self.visuals = vg.robot_visuals(
            hand.model, hand.desc.urdf, {"link": self.colors["link"], "tip": self.colors["tip"]}
        )
        self._data = hand.model.createData()
        self.T_root_to_palm = np.linalg.inv(hand.T_palm_to_root)
        q0 = hand.neutral()
        self.vector_origin = hand.frame_positions(q0, [hand.origin_fid])[0]
        tips0 = hand.tips_in_palm(
            q0, [r for r in ("thumb", "index", "middle", "ring", "little") if r in hand.desc.fingers]
        )
        finger_dir = tips0[1:].mean(axis=0) - self.vector_origin if len(tips0) > 1 else np.array([0, 0, 1.0])
        finger_dir = finger_dir / (np.linalg.norm(finger_dir) or 1.0)
        n = hand.desc.palm_normal
        side = np.cross(n, finger_dir)
        side = side / (np.linalg.norm(side) or 1.0)
        thumb = hand.tips_in_palm(q0, ["thumb"])[0] - self.vector_origin
        if side @ thumb > 0:  # away from the thumb
            side = -side
        self.palm_normal = n
        self.finger_dir = finger_dir
        self.side = side
        self.human_offset = 0.30 * side if human_offset is None else np.asarray(human_offset, float)
        self.bones = self.layout.bones() if self.layout is not None else []
        self._visual_joints = sorted({v.parent_joint for v in self.visuals})
        self._human_material = vg.phong(0xFFFFFF, vertexColors=True)

    # ---- camera ------------------------------------------------------------------------------
    def view_center(self) -> np.ndarray:
        c = self.vector_origin + 0.10 * self.finger_dir
        if self.layout is not None:
            c = c + 0.5 * self.human_offset + 0.04 * self.finger_dir
        return c

    def camera_position(self) -> np.ndarray:
        """Camera position in the scene frame: in front of the palm, a little above and to the side."""
        span = 0.24 + (0.75 * np.linalg.norm(self.human_offset) if self.layout is not None else 0.0)
        d = 0.8 * self.palm_normal + 0.6 * self.finger_dir
        return self.view_center() + span * d / np.linalg.norm(d)

    # ---- static scene ------------------------------------------------------------------------
    def setup(self, vis, live: bool = False) -> None:
        """Create every object (call once per viewer; transforms follow with :meth:`draw`).

        ``live``: the human skeleton is re-sent each frame as one triangle mesh (one command instead of
        one transform per joint and bone); otherwise every joint and bone is a node of its own, so that
        a recorded animation can move it.
        """
        c = self.colors
        vis[ROOT].delete()
        vis["/Background"].set_property("top_color", list(BACKGROUND))
        vis["/Background"].set_property("bottom_color", list(BACKGROUND))
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        center = self.view_center()
        cam = self.camera_position() - center
        # meshcat's orbit controls look at the world origin: move the scene so that its view centre is
        # there (the scene's own coordinates, the robot palm frame, stay those of the ROOT node)
        vis[ROOT].set_transform(vg.translation(-center))
        vis["/Cameras/default"].set_transform(np.eye(4))
        # meshcat's camera lives in a y-up frame rotated +90° about x: world (x, y, z) = rotated (x, z, −y)
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(cam[0]), float(cam[2]), float(-cam[1])]
        )
        for v in self.visuals:  # one node per joint frame, the primitives fixed inside it
            node = vis[f"{ROOT}/robot/j{v.parent_joint}/{v.name}"]
            node.set_object(v.obj)
            node.set_transform(v.placement @ v.local)
        # robot tripod: triangle edges, tool frame, axis; vector targets
        for k in range(3):
            self._segment(vis, f"{ROOT}/robot_tripod/e{k}", 0.0015, c["robot_tripod"])
        tri = vg.mg.triad(0.03)
        vg.fresh(tri, tri.geometry, tri.material)
        vis[f"{ROOT}/robot_tripod/frame"].set_object(tri)
        self._arrow(vis, f"{ROOT}/robot_axis", c["robot_axis"])
        if self.show_targets:
            for k in range(len(self.hand.desc.vector_fingers)):
                vis[f"{ROOT}/targets/t{k}"].set_object(vg.mesh(mg.Sphere(0.006), vg.phong(c["target"], 0.55)))
        if self.layout is not None and not live:
            for j in range(self.layout.n):
                r = self._joint_radius(j)
                vis[f"{ROOT}/human/j{j}"].set_object(vg.mesh(mg.Sphere(r), vg.phong(c["human_joint"])))
            for b in range(len(self.bones)):
                self._segment(vis, f"{ROOT}/human/b{b}", BONE_RADIUS, c["human_bone"])
        if self.layout is not None:
            for k in range(3):
                self._segment(vis, f"{ROOT}/human_tripod/e{k}", 0.0015, c["human_tripod"])
            tri = vg.mg.triad(0.04)
            vg.fresh(tri, tri.geometry, tri.material)
            vis[f"{ROOT}/human_tripod/frame"].set_object(tri)
            self._arrow(vis, f"{ROOT}/human_axis", c["human_axis"])
        if self.show_object:
            node = vis[f"{ROOT}/object"]
            node["body/g"].set_object(vg.mesh(mg.Cylinder(1.0, 1.0), vg.phong(c["object"], 0.6)))
            node["body/g"].set_transform(vg.Y_TO_Z)
            node["marker"].set_object(vg.mesh(mg.Box([1.0, 0.25, 0.5]), vg.phong(c["marker"])))
        self.place_text(vis)

    def place_text(self, vis) -> None:
        """Orient the text node to face the camera, above the hands."""
        cam = self.camera_position() - self.view_center()
        z = cam / np.linalg.norm(cam)
        up = np.array([0.0, 0.0, 1.0]) - z * z[2]
        up = up / (np.linalg.norm(up) or 1.0)
        T = np.eye(4)
        T[:3, :3] = np.column_stack([np.cross(up, z), up, z])
        T[:3, 3] = self.view_center() + 0.22 * self.finger_dir + 0.05 * self.palm_normal
        vis[f"{ROOT}/text"].set_transform(T)

    def set_text(self, vis, lines: list[str]) -> None:
        """Show ``lines`` as text planes (live viewer; replaces the objects)."""
        for k, line in enumerate(lines[:4]):
            node = vis[f"{ROOT}/text/l{k}"]
            node.set_object(vg.text_object(line, width=0.14, font_size=30))
            node.set_transform(vg.translation([0.0, -0.032 * k, 0.0]))
        for k in range(len(lines), 4):
            vis[f"{ROOT}/text/l{k}"].delete()

    def _segment(self, vis, path: str, radius: float, color: int) -> None:
        node = vis[path]
        node["g"].set_object(vg.mesh(mg.Cylinder(1.0, radius), vg.phong(color)))
        node["g"].set_transform(vg.translation([0, 0, 0.5]) @ vg.Y_TO_Z)

    def _arrow(self, vis, path: str, color: int, length: float = 0.07) -> None:
        node = vis[path]
        shaft = 0.8 * length
        node["shaft"].set_object(vg.mesh(mg.Cylinder(shaft, 0.002), vg.phong(color)))
        node["shaft"].set_transform(vg.translation([0, 0, shaft / 2]) @ vg.Y_TO_Z)
        head = length - shaft
        cone = mg.Cylinder(head, radiusTop=0.0, radiusBottom=0.006)
        node["head"].set_object(vg.mesh(cone, vg.phong(color)))
        node["head"].set_transform(vg.translation([0, 0, shaft + head / 2]) @ vg.Y_TO_Z)

    # ---- per frame ---------------------------------------------------------------------------
    def robot_poses(self, q: np.ndarray) -> dict[int, np.ndarray]:
        """Pose (4, 4) in the scene frame of every joint frame that carries visuals, at configuration q."""
        pin = self._pin
        pin.forwardKinematics(self.hand.model, self._data, np.asarray(q, float))
        return {j: self.T_root_to_palm @ self._data.oMi[j].homogeneous for j in self._visual_joints}

    def visual_poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Pose (4, 4) in the scene frame of every visual primitive (URDF convention) at q."""
        P = self.robot_poses(q)
        return {v.name: P[v.parent_joint] @ v.placement for v in self.visuals}

    def _joint_radius(self, j: int) -> float:
        return 0.007 if j in self.layout.tips.values() else 0.0055

    def draw(self, sink, f: VizFrame) -> None:
        """Place every node for frame ``f`` (sink: :func:`live_sink` or :func:`anim_sink`)."""
        for j, T in self.robot_poses(f.q).items():
            sink.pose(f"{ROOT}/robot/j{j}", T)
        P = self.hand.tips_in_palm(f.q, TRIPOD_ROLES)
        tri = tripod_from_stack(P)
        self._tripod(sink, "robot_tripod", P, tri, f.robot_sign)
        if f.robot_axis is not None:
            sink.pose(f"{ROOT}/robot_axis", vg.frame_along(f.robot_axis, tri.centroid))
        sink.visible(f"{ROOT}/robot_axis", f.robot_axis is not None and f.active)
        if self.show_targets:
            ok = f.targets is not None and np.all(np.isfinite(f.targets))
            for k in range(len(self.hand.desc.vector_fingers)):
                if ok:
                    sink.pose(f"{ROOT}/targets/t{k}", vg.translation(f.targets[k]))
            sink.visible(f"{ROOT}/targets", ok)
        if self.layout is not None:
            self._human(sink, f)
        if self.show_object:
            if f.object_pose is not None and np.all(np.isfinite(f.object_pose)):
                T = f.object_pose @ _rot_z(f.object_angle)
                r = float(f.object_radius)
                sink.pose(f"{ROOT}/object", T)
                sink.pose(f"{ROOT}/object/body", np.eye(4), np.array([r, r, 0.025]))
                sink.pose(
                    f"{ROOT}/object/marker", vg.translation([r, 0.0, 0.0125]), np.array([0.012, 0.012, 0.012])
                )
                sink.visible(f"{ROOT}/object", True)
            else:
                sink.visible(f"{ROOT}/object", False)

    def _tripod(self, sink, name: str, P: np.ndarray, tri, sign: float) -> None:
        ok = np.all(np.isfinite(P)) and not tri.degenerate
        if np.all(np.isfinite(P)):
            for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
                T, s = vg.segment_pose(P[i], P[j])
                sink.pose(f"{ROOT}/{name}/e{k}", T, s)
        sink.visible(f"{ROOT}/{name}", bool(np.all(np.isfinite(P))))
        if ok:
            T = np.eye(4)
            R = tri.R_tool if sign > 0 else tri.R_tool @ np.diag([1.0, -1.0, -1.0])
            T[:3, :3] = R
            T[:3, 3] = tri.centroid
            sink.pose(f"{ROOT}/{name}/frame", T)
        sink.visible(f"{ROOT}/{name}/frame", bool(ok))

    def _human(self, sink, f: VizFrame) -> None:
        L = self.layout
        H = f.human
        have = H is not None and H.shape == (L.n, 3)
        sink.visible(f"{ROOT}/human", bool(have))
        if not have:
            sink.visible(f"{ROOT}/human_tripod", False)
            sink.visible(f"{ROOT}/human_axis", False)
            return
        ok = np.all(np.isfinite(H), axis=1)
        if getattr(sink, "merged", False):
            geo = vg.skeleton_mesh(
                H,
                [self._joint_radius(j) for j in range(L.n)],
                self.bones,
                BONE_RADIUS,
                self.colors["human_joint"],
                self.colors["human_bone"],
            )
            if geo is not None:
                sink.obj(f"{ROOT}/human/mesh", vg.mesh(geo, self._human_material))
        else:
            self._human_parts(sink, H, ok)
        P = np.array([H[L.tips[r]] for r in TRIPOD_ROLES])
        tri = tripod_from_stack(P)
        sign = 1.0
        if f.human_axis is not None and np.isfinite(tri.normal).all() and tri.normal @ f.human_axis < 0:
            sign = -1.0
        self._tripod(sink, "human_tripod", P, tri, sign)
        show_axis = f.human_axis is not None and f.active and np.all(np.isfinite(P))
        if show_axis:
            sink.pose(f"{ROOT}/human_axis", vg.frame_along(f.human_axis, tri.centroid))
        sink.visible(f"{ROOT}/human_axis", bool(show_axis))

    def _human_parts(self, sink, H: np.ndarray, ok: np.ndarray) -> None:
        L = self.layout
        for j in range(L.n):
            if ok[j]:
                sink.pose(f"{ROOT}/human/j{j}", vg.translation(H[j]))
            sink.visible(f"{ROOT}/human/j{j}", bool(ok[j]))
        for b, (i, j) in enumerate(self.bones):
            if ok[i] and ok[j]:
                T, s = vg.segment_pose(H[i], H[j])
                sink.pose(f"{ROOT}/human/b{b}", T, s)
            sink.visible(f"{ROOT}/human/b{b}", bool(ok[i] and ok[j]))


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T
