"""Objects the tripod turns — bottle cap, key in a lock (:mod:`dextwist.sim.key`), knob, bolt
(:mod:`dextwist.sim.bolt`) — and their placement at the robot tripod.

Each object is a static base (fixed in the world) with one turning link on a revolute joint about the
object's own z axis. The object frame {Ob}: origin on the turning axis at the middle of the turning part,
z = the screw axis (the robot tripod's latched a_ref in the world, oriented along the robot's palm normal,
so the object angle is counter-clockwise positive about a_ref like θ_task and θ_robot), x = the in-plane
direction from the axis toward the thumb at placement. The object angle (rad) is the joint's position:
0 at placement, counter-clockwise positive about z.

Joint friction is a velocity motor with zero target velocity whose force limit is the Coulomb friction
torque (implicit, so it holds a static object exactly), plus a small explicit viscous damping.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from dextwist.pipeline.grip import circumcentre_about
from dextwist.sim.config import ObjectConfig
from dextwist.sim.scene import SimScene, matrix_to_pose, pose_to_matrix


@dataclass(frozen=True)
class Placement:
    """Where an object goes, in the world frame {W} (metres).

    Attributes:
        T_world_object: (4, 4) pose of {Ob} (module docstring).
        radius: cap/knob radius, or half the key's thickness (m).
        height: length along the axis (m).
        width: the key's width across the axis (m); 0 for round objects.
        tip_gaps: (3,) surface distance of each tripod tip sphere (thumb, index, middle) from the object
            at placement (m; negative = the rim reaches into the sphere).
        tip_depths: (3,) how far (m) each tip-sphere centre is below the object's palm-side face, along
            the axis (positive: beside the rim; negative: above the face, toward the palm).
    """

    T_world_object: np.ndarray
    radius: float
    height: float
    width: float
    tip_gaps: np.ndarray
    tip_depths: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def axis(self) -> np.ndarray:
        return self.T_world_object[:3, 2].copy()

    @property
    def origin(self) -> np.ndarray:
        return self.T_world_object[:3, 3].copy()


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def place_at_tripod(
    cfg: ObjectConfig,
    axis: np.ndarray,
    tip_points: np.ndarray,
    sphere_centres: np.ndarray,
    sphere_radii: np.ndarray,
) -> Placement:
    """Placement of an object at a robot tripod (all in {W}).

    Args:
        cfg: the object's parameters.
        axis: (3,) screw axis (the latched a_ref in the world), oriented along the palm normal.
        tip_points: (3, 3) the thumb, index and middle tip frames (their centroid is the tripod centroid).
        sphere_centres, sphere_radii: (3, 3) and (3,) the tip collision spheres.
    """
    a = _unit(np.asarray(axis, dtype=float))
    S = np.asarray(sphere_centres, dtype=float)
    rs = np.asarray(sphere_radii, dtype=float)
    if cfg.centre == "circumcentre":
        o = circumcentre_about(S, a)  # the line along a equidistant from the three sphere centres
    else:
        o = np.asarray(tip_points, dtype=float).mean(axis=0)
    rel = S - o
    s_ax = rel @ a  # axial coordinates of the sphere centres
    radial = rel - np.outer(s_ax, a)
    d = np.linalg.norm(radial, axis=1)
    # axial extent: the palm-side face is top_margin above the sphere centres (toward −a, the palm):
    # above their mean, or above the highest one (nearest the palm)
    s_ref = float(s_ax.min()) if cfg.top_from == "highest" else float(s_ax.mean())
    s_top = s_ref - cfg.top_margin
    o = o + a * (s_top + 0.5 * cfg.height)
    x = radial[0] if d[0] > 1e-9 else np.cross(a, [1.0, 0.0, 0.0])
    x = _unit(x - (x @ a) * a)
    width = 0.0
    if cfg.kind == "key":
        from dextwist.sim.key import place_key

        key = place_key(cfg, o, x, radial, rs)
        o, radius, width, tip_gaps, x = key.origin, key.radius, key.width, key.tip_gaps, key.across
    else:
        if isinstance(cfg.radius, str):
            lo, hi = cfg.radius_range
            # each sphere's reach toward the axis (m): at its own height, or at the face's edge for a
            # sphere centre above the face (toward the palm, by δ): the rim whose edge is
            # ``interference`` inside that sphere
            above = np.clip(s_top - s_ax, 0.0, None)
            r_in = np.maximum(rs - cfg.interference, 0.0)
            reach = d - np.sqrt(np.clip(r_in**2 - above**2, 0.0, None))
            rim = np.min(reach) if cfg.radius_rule == "min" else np.mean(reach)
            radius = float(np.clip(rim, lo, hi))
        else:
            radius = float(cfg.radius)
        tip_gaps = np.sqrt((d - radius) ** 2 + np.clip(s_top - s_ax, 0.0, None) ** 2) - rs
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(a, x), a, o
    return Placement(T, radius, cfg.height, width, tip_gaps, s_ax - s_top)


def _inertia_cylinder(m: float, r: float, h: float) -> tuple[float, float, float]:
    ixx = m * (3 * r * r + h * h) / 12.0
    return ixx, ixx, 0.5 * m * r * r


def _inertia_box(m: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return m * (sy * sy + sz * sz) / 12.0, m * (sx * sx + sz * sz) / 12.0, m * (sx * sx + sy * sy) / 12.0


def object_urdf(cfg: ObjectConfig, pl: Placement) -> str:
    """URDF text of the object (static base + turning link about z), in its own frame {Ob}."""
    if cfg.kind == "key":
        from dextwist.sim.key import key_urdf_parts

        k = key_urdf_parts(cfg, pl)
        geom, I, limit, jtype, base_vis, colour = (
            k["geom"],
            k["inertia"],
            k["limit"],
            k["jtype"],
            k["base_vis"],
            k["colour"],
        )
    else:
        geom = f'<cylinder radius="{pl.radius:.6f}" length="{pl.height:.6f}"/>'
        I = _inertia_cylinder(cfg.mass, pl.radius, pl.height)
        limit = '<limit lower="-1e9" upper="1e9" effort="100" velocity="50"/>'
        jtype = "continuous"
        # the bottle / panel behind the object (visual only: only the turning part collides)
        base_vis = (
            f'<visual><origin xyz="0 0 {0.5 * pl.height + 0.03:.6f}"/><geometry><cylinder '
            f'radius="{pl.radius * 1.1:.6f}" length="0.06"/></geometry>'
            f'<material name="bottle"><color rgba="0.3 0.5 0.8 0.4"/></material></visual>'
        )
        colour = "0.9 0.2 0.2 1" if cfg.kind == "cap" else "0.2 0.2 0.2 1"
    mx = 0.7 * pl.radius if cfg.kind != "key" else 0.0  # a white mark on the face, to see it turn
    mark = (
        f'<visual><origin xyz="{mx:.6f} 0 {-0.5 * pl.height:.6f}"/>'
        f'<geometry><box size="{max(pl.radius, 0.004):.6f} 0.003 0.001"/></geometry>'
        f'<material name="mark"><color rgba="1 1 1 1"/></material></visual>'
    )
    return f"""<?xml version="1.0"?>
<robot name="{cfg.kind}">
  <link name="base">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    {base_vis}
  </link>
  <link name="turning">
    <inertial><origin xyz="0 0 0"/><mass value="{cfg.mass:.6f}"/>
      <inertia ixx="{I[0]:.4e}" ixy="0" ixz="0" iyy="{I[1]:.4e}" iyz="0" izz="{I[2]:.4e}"/></inertial>
    <visual><geometry>{geom}</geometry><material name="c"><color rgba="{colour}"/></material></visual>
    {mark}
    <collision><geometry>{geom}</geometry></collision>
    <contact><lateral_friction value="{cfg.lateral_friction}"/>
      <spinning_friction value="{cfg.spinning_friction}"/>
      <rolling_friction value="{cfg.rolling_friction}"/></contact>
  </link>
  <joint name="turn" type="{jtype}">
    <parent link="base"/><child link="turning"/><axis xyz="0 0 1"/>
    {limit}
    <dynamics damping="{cfg.damping}" friction="0"/>
  </joint>
</robot>
"""


class SimObject:
    """An object in a :class:`SimScene`: static base, one revolute joint (index 0) about z of {Ob}."""

    def __init__(self, scene: SimScene, cfg: ObjectConfig, placement: Placement) -> None:
        self.scene = scene
        self.config = cfg
        self.placement = placement
        bc = scene.bc
        text = object_urdf(cfg, placement)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix=f"dextwist_{cfg.kind}_")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(text)
            pos, quat = matrix_to_pose(placement.T_world_object)
            flags = scene.p.URDF_USE_INERTIA_FROM_FILE
            if cfg.collision == "exact":  # (a URDF cylinder is a mesh hull ~1 mm too large otherwise)
                flags |= scene.p.URDF_USE_IMPLICIT_CYLINDER
            self.body = bc.loadURDF(path, pos, quat, useFixedBase=True, flags=flags)
        finally:
            os.unlink(path)
        spin, roll = scene.object_surface_friction(cfg.spinning_friction, cfg.rolling_friction)
        bc.changeDynamics(
            self.body,
            0,
            linearDamping=0.0,
            angularDamping=0.0,
            lateralFriction=cfg.lateral_friction,
            spinningFriction=spin,
            rollingFriction=roll,
            frictionAnchor=scene.config.hand.friction_anchor,
        )
        bc.setJointMotorControl2(
            self.body, 0, scene.p.VELOCITY_CONTROL, targetVelocity=0.0, force=cfg.friction_torque
        )
        scene.objects.append(self)

    @property
    def kind(self) -> str:
        return self.config.kind

    @property
    def axis(self) -> np.ndarray:
        """Turning axis (3,) in {W}."""
        return self.placement.axis

    @property
    def origin(self) -> np.ndarray:
        """A point (3,) of the turning axis in {W}."""
        return self.placement.origin

    def angle(self) -> float:
        """Joint angle (rad): 0 at placement, counter-clockwise positive about :attr:`axis`."""
        return float(self.scene.bc.getJointState(self.body, 0)[0])

    def velocity(self) -> float:
        """Joint velocity (rad/s)."""
        return float(self.scene.bc.getJointState(self.body, 0)[1])

    def T_world_turning(self) -> np.ndarray:
        """Pose (4, 4) of the turning link (its frame is {Ob} turned by :meth:`angle`)."""
        st = self.scene.bc.getLinkState(self.body, 0)
        return pose_to_matrix(st[4], st[5])

    def surface_coordinates(self, centres: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gap (k,) m between spheres (centres (k, 3) in {W}, radii (k,)) and the turning part's round
        surface (negative: overlap; for the key, its faces), and their angle (k,) rad about the axis in
        the placement frame {Ob} (counter-clockwise about z from x)."""
        T = self.placement.T_world_object
        rel = (np.asarray(centres) - T[:3, 3]) @ T[:3, :3]  # in {Ob}
        d = np.hypot(rel[:, 0], rel[:, 1])
        ang = np.arctan2(rel[:, 1], rel[:, 0])
        if self.kind == "key":
            from dextwist.sim.key import key_face_gaps

            gap = key_face_gaps(rel, self.angle(), self.placement.radius, radii)
        else:
            gap = d - self.placement.radius - np.asarray(radii)
        return gap, ang

    def point_velocity(self, point: np.ndarray) -> np.ndarray:
        """Velocity (m/s, {W}) of the turning part's material point at world ``point``."""
        return self.velocity() * np.cross(self.axis, np.asarray(point) - self.origin)

    def before_step(self) -> None:
        """Called by :meth:`SimScene.step` before every physics step (an object with a state-dependent
        drive, the bolt's thread, sets it here); nothing for a plain revolute object."""

    def state(self) -> dict[str, float]:
        """Extra per-frame figures the episode records as ``object_<name>`` (none here)."""
        return {}


def add_object(
    scene: SimScene,
    cfg: ObjectConfig,
    axis: np.ndarray | None = None,
    origin: np.ndarray | None = None,
    radius: float | None = None,
    placement: Placement | None = None,
    q: np.ndarray | None = None,
) -> SimObject:
    """Add an object: at an explicit ``placement``; or at the hand's current tripod with the given world
    ``axis`` (default: the tripod's own normal, oriented along the palm normal); ``origin`` (a point of
    the axis, {W}) replaces the automatic centre, ``radius`` (m) the automatic size; with ``q`` (n,) the
    tripod is that configuration's (kinematic model, palm at the base's target pose) instead of the
    measured one — the commanded grip, where the fingers and the arm are going, while the servos and
    the base may still lag behind."""
    import dataclasses

    from dextwist.geometry.tripod import TRIPOD_ROLES

    if placement is None:
        if q is None:
            tips = scene.tip_frames_world(TRIPOD_ROLES)
            C, R = scene.tip_spheres_world(TRIPOD_ROLES)
        else:
            tips, C, R = scene.commanded_tips_world(q, TRIPOD_ROLES, palm="target")
        if axis is None:
            n = np.cross(tips[1] - tips[0], tips[2] - tips[0])
            pn = scene.T_world_palm()[:3, :3] @ scene.desc.palm_normal
            axis = n if n @ pn >= 0 else -n
        if radius is not None:
            cfg = dataclasses.replace(cfg, radius=float(radius))
        if origin is not None:
            # the axis through the given point: use it as the tripod centroid
            cfg_c = dataclasses.replace(cfg, centre="centroid")
            o = np.asarray(origin, dtype=float)
            placement = place_at_tripod(cfg_c, axis, tips - tips.mean(axis=0) + o, C, R)
        else:
            placement = place_at_tripod(cfg, axis, tips, C, R)
    if cfg.kind == "key":
        from dextwist.sim.key import KeyObject

        return KeyObject(scene, cfg, placement)
    if cfg.kind == "bolt":
        from dextwist.sim.bolt import BoltObject

        return BoltObject(scene, cfg, placement)
    return SimObject(scene, cfg, placement)


def link_clearance(scene: SimScene, obj: SimObject, within: float = 0.01) -> tuple[float, np.ndarray]:
    """The smallest gap (m; negative: inside) between ``obj`` and the tripod fingers' collision
    geometry other than their tip spheres, and the object-side contact normal there ((3,) in {W}, from
    the hand into the object); ``within`` (m) if nothing is that close."""
    from dextwist.geometry.tripod import TRIPOD_ROLES

    C, R = scene.tip_spheres_world(TRIPOD_ROLES)
    sphere = {scene.tip_sphere[role].link: (C[i], R[i]) for i, role in enumerate(TRIPOD_ROLES)}
    best, normal = within, np.zeros(3)
    for link, role in scene.link_role.items():
        if role not in TRIPOD_ROLES:
            continue
        for c in scene.bc.getClosestPoints(scene.body, obj.body, within, linkIndexA=link, linkIndexB=0):
            if link in sphere:  # a point of the tip sphere itself is the grip, not an obstruction
                centre, r = sphere[link]
                if abs(float(np.linalg.norm(np.asarray(c[5]) - centre)) - r) < 5e-4:
                    continue
            if c[8] < best:
                best, normal = float(c[8]), -np.asarray(c[7], dtype=float)
    return best, normal


def remove_object(scene: SimScene, obj: SimObject) -> None:
    """Take ``obj`` out of the scene (its body and the scene's list)."""
    scene.bc.removeBody(obj.body)
    scene.objects.remove(obj)


def place_clear_of_links(
    scene: SimScene, cfg: ObjectConfig, obj: SimObject, axis: np.ndarray, **kw
) -> SimObject:
    """``obj`` (a cap or knob just added by :func:`add_object` with ``axis`` and ``kw``), lowered along
    its axis until the tripod's non-sphere geometry clears it by ``cfg.link_clearance``
    (:func:`link_clearance`; at most 4 tries, 15 mm in all); the radius is re-sized each time."""
    import dataclasses

    if cfg.kind == "key" or cfg.link_clearance <= 0.0:
        return obj
    lowered = 0.0
    for _ in range(4):
        gap, _ = link_clearance(scene, obj, cfg.link_clearance + 0.005)
        if gap >= cfg.link_clearance or lowered >= 0.015:
            break
        lowered = min(0.015, lowered + cfg.link_clearance - gap)
        remove_object(scene, obj)
        obj = add_object(
            scene, dataclasses.replace(cfg, top_margin=cfg.top_margin - lowered), axis=axis, **kw
        )
    return obj
