"""Write the bundled URDFs from the kinematic tables of DESIGN.md §7.

Run from anywhere: ``python robots/_generate.py``. It (re)writes

- ``allegro_right/allegro_right.urdf``
- ``allegro_left/allegro_left.urdf``
- ``leap_right/leap_right.urdf``

next to this script. Plain Python and numpy, no third-party data: the joint origins, rpy, axes and limits
are the §7 tables (the values of the BSD-2 SimLab Allegro description and of the MIT-licensed LEAP
description); the geometry is made of primitive boxes and spheres sized to the hands' envelopes, and every
inertia is computed from those primitives (solid box / cylinder / sphere, combined with the parallel-axis
theorem), so PyBullet can simulate the hands. The role files (``hand.toml``) are written by hand.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

GREY = "dark_grey"
WHITE = "white"
COLOURS = {GREY: (0.2, 0.2, 0.2, 1.0), WHITE: (0.95, 0.95, 0.95, 1.0)}

# A frame-only link (wrist, base, tip frames) carries a tiny but positive inertia (a 0.1 g sphere of
# radius 5 mm) so that every link has a positive mass in PyBullet.
FRAME_MASS = 1e-4
FRAME_RADIUS = 0.005


# ----------------------------------------------------------------------------------------- math helpers
def rpy_matrix(rpy) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Rz @ Ry @ Rx


def matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_matrix` (pitch in [-pi/2, pi/2])."""
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    if abs(np.cos(pitch)) > 1e-9:
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = float(np.arctan2(-R[0, 1], R[1, 1]))
    return roll, pitch, yaw


def frame_with_z(direction) -> np.ndarray:
    """A rotation whose z axis is ``direction`` (for a box laid along a segment)."""
    z = np.asarray(direction, float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def fmt(v: float) -> str:
    v = float(v)
    if abs(v) < 1e-15:
        return "0"
    return f"{v:.10g}"


def vec(values) -> str:
    return " ".join(fmt(v) for v in values)


# ------------------------------------------------------------------------------------------ primitives
@dataclass
class Shape:
    """A solid primitive in its link's frame: visual and collision geometry, and a mass."""

    kind: str  # "box" (size = x, y, z), "cylinder" (radius, length along z), "sphere" (radius,)
    size: tuple[float, ...]
    xyz: tuple[float, float, float]
    mass: float
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    colour: str = GREY

    def inertia_at_centre(self) -> np.ndarray:
        """Solid-body inertia about the shape's centre, in the link frame."""
        m = self.mass
        if self.kind == "box":
            a, b, c = self.size
            I = m / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        elif self.kind == "cylinder":
            r, h = self.size
            side = m * (3.0 * r * r + h * h) / 12.0
            I = np.diag([side, side, 0.5 * m * r * r])
        elif self.kind == "sphere":
            (r,) = self.size
            I = 0.4 * m * r * r * np.eye(3)
        else:
            raise ValueError(self.kind)
        R = rpy_matrix(self.rpy)
        return R @ I @ R.T

    def geometry_xml(self) -> str:
        if self.kind == "box":
            return f'<box size="{vec(self.size)}"/>'
        if self.kind == "cylinder":
            return f'<cylinder radius="{fmt(self.size[0])}" length="{fmt(self.size[1])}"/>'
        return f'<sphere radius="{fmt(self.size[0])}"/>'


def segment_box(start, end, mass: float, width: float, depth: float | None = None) -> Shape:
    """A box laid along the segment start → end (both in the link frame)."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    d = end - start
    length = max(float(np.linalg.norm(d)), width)
    R = frame_with_z(d)
    return Shape(
        "box",
        (width, depth if depth is not None else width, length),
        tuple((start + end) / 2.0),
        mass,
        rpy=matrix_rpy(R),
    )


def combine(shapes: list[Shape]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about the centre of mass (link axes) of a set of solids."""
    M = sum(s.mass for s in shapes)
    com = sum(s.mass * np.asarray(s.xyz, float) for s in shapes) / M
    I = np.zeros((3, 3))
    for s in shapes:
        d = np.asarray(s.xyz, float) - com
        I += s.inertia_at_centre() + s.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return M, com, I


# --------------------------------------------------------------------------------------- URDF objects
@dataclass
class Link:
    name: str
    shapes: list[Shape] = field(default_factory=list)

    def xml(self, mesh_visuals: list[dict] | None = None) -> str:
        """The link; ``mesh_visuals`` (from meshes/visuals.json) replace the primitives' visuals."""
        lines = [f'  <link name="{self.name}">']
        if self.shapes:
            M, com, I = combine(self.shapes)
        else:
            M = FRAME_MASS
            com = np.zeros(3)
            I = 0.4 * FRAME_MASS * FRAME_RADIUS**2 * np.eye(3)
        lines += [
            "    <inertial>",
            f'      <origin xyz="{vec(com)}" rpy="0 0 0"/>',
            f'      <mass value="{fmt(M)}"/>',
            f'      <inertia ixx="{I[0, 0]:.8g}" ixy="{I[0, 1]:.8g}" ixz="{I[0, 2]:.8g}" '
            f'iyy="{I[1, 1]:.8g}" iyz="{I[1, 2]:.8g}" izz="{I[2, 2]:.8g}"/>',
            "    </inertial>",
        ]
        for v in mesh_visuals or []:
            lines += [
                "    <visual>",
                f'      <origin xyz="{vec(v["xyz"])}" rpy="{vec(v["rpy"])}"/>',
                f'      <geometry><mesh filename="{v["mesh"]}"/></geometry>',
                f'      <material name="{v["mesh"]}"><color rgba="{vec(v["rgba"])}"/></material>',
                "    </visual>",
            ]
        for s in self.shapes:
            origin = f'<origin xyz="{vec(s.xyz)}" rpy="{vec(s.rpy)}"/>'
            if mesh_visuals is None:
                lines += [
                    "    <visual>",
                    f"      {origin}",
                    f"      <geometry>{s.geometry_xml()}</geometry>",
                    f'      <material name="{s.colour}"/>',
                    "    </visual>",
                ]
            lines += [
                "    <collision>",
                f"      {origin}",
                f"      <geometry>{s.geometry_xml()}</geometry>",
                "    </collision>",
            ]
        lines.append("  </link>")
        return "\n".join(lines)


@dataclass
class Joint:
    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] | None = None  # None: a fixed joint
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0

    def xml(self) -> str:
        kind = "fixed" if self.axis is None else "revolute"
        lines = [
            f'  <joint name="{self.name}" type="{kind}">',
            f'    <parent link="{self.parent}"/>',
            f'    <child link="{self.child}"/>',
            f'    <origin xyz="{vec(self.xyz)}" rpy="{vec(self.rpy)}"/>',
        ]
        if self.axis is not None:
            lines += [
                f'    <axis xyz="{vec(self.axis)}"/>',
                f'    <limit lower="{fmt(self.lower)}" upper="{fmt(self.upper)}" '
                f'effort="{fmt(self.effort)}" velocity="{fmt(self.velocity)}"/>',
            ]
        lines.append("  </joint>")
        return "\n".join(lines)


def mesh_manifest(robot: str) -> dict | None:
    """``robots/<robot>/meshes/visuals.json`` (written by _meshes.py), or None."""
    path = HERE / robot / "meshes" / "visuals.json"
    return json.loads(path.read_text()) if path.is_file() else None


def urdf_xml(robot: str, comment: str, links: list[Link], joints: list[Joint], meshes: bool = True) -> str:
    """The URDF text; ``meshes`` False: the primitives as visuals too (no mesh files needed)."""
    manifest = mesh_manifest(robot) if meshes else None
    if manifest is not None:
        comment += (
            f" Visuals: the meshes of {manifest['source']} (simplified, see meshes/LICENSE); collisions: "
            "the primitives (boxes, spheres), which PyBullet's contacts handle better than the meshes."
        )
    out = ['<?xml version="1.0"?>', f"<!-- {comment} -->", f'<robot name="{robot}">']
    for name, rgba in COLOURS.items():
        out.append(f'  <material name="{name}"><color rgba="{vec(rgba)}"/></material>')
    vis = None if manifest is None else manifest["visuals"]
    out += [link.xml(None if vis is None else vis.get(link.name, [])) for link in links]
    out += [joint.xml() for joint in joints]
    out.append("</robot>")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- Allegro (DESIGN.md §7)
ALLEGRO_EFFORT = 15.0
ALLEGRO_VELOCITY = 7.0
ALLEGRO_WRIST_TO_PALM = 0.095  # the wrist frame is 0.095 m below the palm root along -z
ALLEGRO_TIP_RADIUS = 0.012

# one finger: joint limits of the four joints (abduction z, then three flexions about y)
ALLEGRO_FINGER_LIMITS = [(-0.47, 0.47), (-0.196, 1.61), (-0.174, 1.709), (-0.227, 1.618)]
ALLEGRO_FINGER_OFFSETS = [0.0164, 0.054, 0.0384]  # z offsets of joints 1, 2, 3 in the previous link
ALLEGRO_FINGER_TIP = 0.0267  # sphere centre along z of the last link (surface: + 0.012 = 0.0387)
ALLEGRO_FINGER_BASES = {  # first joint of a finger: origin xyz and rpy in the palm frame
    0: ((0.0, 0.0435, -0.001542), (-0.08727, 0.0, 0.0)),
    4: ((0.0, 0.0, 0.0007), (0.0, 0.0, 0.0)),
    8: ((0.0, -0.0435, -0.001542), (0.08727, 0.0, 0.0)),
}
ALLEGRO_THUMB_LIMITS = [(0.263, 1.396), (-0.105, 1.163), (-0.189, 1.644), (-0.162, 1.719)]
ALLEGRO_THUMB_TIP = 0.0423  # sphere centre along z of link 15 (surface: 0.0543)

# primitive envelope (box sizes x, y, z) and masses (kg); total ≈ 0.955 kg with the palm 0.415
ALLEGRO_PALM_BOX = ((0.0408, 0.111, 0.095), (-0.0093, 0.0, -0.0475), 0.415)
ALLEGRO_PHALANX_SECTION = (0.0196, 0.0275)
ALLEGRO_FINGER_MASSES = [0.0119, 0.065, 0.0355, 0.0096]  # links 0, 1, 2, 3 (boxes)
ALLEGRO_THUMB_MASSES = [0.0176, 0.0119, 0.038, 0.0388]  # links 12, 13, 14, 15 (boxes)
ALLEGRO_TIP_MASS = 0.0168  # each fingertip sphere
ALLEGRO_THUMB_BASE_BOX = ((0.0358, 0.034, 0.0455), (-0.0179, 0.009, 0.0145))  # link 12, right hand


def _phalanx(length: float, mass: float) -> Shape:
    return Shape("box", (*ALLEGRO_PHALANX_SECTION, length), (0.0, 0.0, length / 2.0), mass)


def _tip_sphere(z: float) -> Shape:
    return Shape("sphere", (ALLEGRO_TIP_RADIUS,), (0.0, 0.0, z), ALLEGRO_TIP_MASS, colour=WHITE)


def allegro(side: str, meshes: bool = True) -> str:
    """The Allegro hand v4; ``side`` is "right" or "left" (the left mirrors the thumb, §7)."""
    assert side in ("right", "left")
    s = 1.0 if side == "right" else -1.0
    links: list[Link] = [
        Link("wrist"),
        Link("palm", [Shape("box", ALLEGRO_PALM_BOX[0], ALLEGRO_PALM_BOX[1], ALLEGRO_PALM_BOX[2])]),
    ]
    joints: list[Joint] = [Joint("wrist_to_palm", "wrist", "palm", (0.0, 0.0, ALLEGRO_WRIST_TO_PALM))]

    def revolute(i: int, parent: str, xyz, rpy, axis, limits) -> None:
        joints.append(
            Joint(
                f"joint_{i}.0",
                parent,
                f"link_{i}.0",
                xyz,
                rpy,
                axis,
                *limits,
                ALLEGRO_EFFORT,
                ALLEGRO_VELOCITY,
            )
        )

    def tip_frames(last: int, centre: float, surface_name: str) -> None:
        for name, z in ((f"link_{last}.0_tip", centre), (surface_name, centre + ALLEGRO_TIP_RADIUS)):
            links.append(Link(name))
            joints.append(Joint(f"{name}_joint", f"link_{last}.0", name, (0.0, 0.0, z)))

    # Fingers: identical on both hands (the bases keep their places). On the right hand joints 0-3 are the
    # index and 8-11 the ring; on the left hand the finger next to the thumb (joints 8-11) is the index.
    roles = {0: "index", 4: "middle", 8: "ring"} if side == "right" else {0: "ring", 4: "middle", 8: "index"}
    for first, (xyz, rpy) in ALLEGRO_FINGER_BASES.items():
        offsets = [
            xyz,
            (0.0, 0.0, ALLEGRO_FINGER_OFFSETS[0]),
            (0.0, 0.0, ALLEGRO_FINGER_OFFSETS[1]),
            (0.0, 0.0, ALLEGRO_FINGER_OFFSETS[2]),
        ]
        lengths = [*ALLEGRO_FINGER_OFFSETS, ALLEGRO_FINGER_TIP]
        for k in range(4):
            i = first + k
            parent = "palm" if k == 0 else f"link_{i - 1}.0"
            revolute(
                i,
                parent,
                offsets[k],
                rpy if k == 0 else (0.0, 0.0, 0.0),
                (0.0, 0.0, 1.0) if k == 0 else (0.0, 1.0, 0.0),
                ALLEGRO_FINGER_LIMITS[k],
            )
            shapes = [_phalanx(lengths[k], ALLEGRO_FINGER_MASSES[k])]
            if k == 3:
                shapes.append(_tip_sphere(ALLEGRO_FINGER_TIP))
            links.append(Link(f"link_{i}.0", shapes))
        tip_frames(first + 3, ALLEGRO_FINGER_TIP, f"{roles[first]}_tip")

    # Thumb. The left thumb is the exact mirror of the right one through the palm's y = 0 plane: with the
    # mirror M = diag(1, -1, 1), every left thumb frame is M R M of the right one, so joint 12 moves to
    # y = -0.019333 with yaw +pi/2, joint 13's origin has its y negated, and the axes become +x (joint 12),
    # -z (joint 13), +y (joints 14, 15): equal joint angles then give mirrored positions.
    (bx, by, bz), (cx, cy, cz) = ALLEGRO_THUMB_BASE_BOX
    thumb = [
        ((-0.0182, s * 0.019333, -0.045987), (0.0, -1.65806, -s * 1.570796), (-s, 0.0, 0.0)),
        ((-0.027, s * 0.005, 0.0399), (0.0, 0.0, 0.0), (0.0, 0.0, s)),
        ((0.0, 0.0, 0.0177), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
        ((0.0, 0.0, 0.0514), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ]
    thumb_shapes = [
        [Shape("box", (bx, by, bz), (cx, s * cy, cz), ALLEGRO_THUMB_MASSES[0])],
        [_phalanx(0.0177, ALLEGRO_THUMB_MASSES[1])],
        [_phalanx(0.0514, ALLEGRO_THUMB_MASSES[2])],
        [_phalanx(ALLEGRO_THUMB_TIP, ALLEGRO_THUMB_MASSES[3]), _tip_sphere(ALLEGRO_THUMB_TIP)],
    ]
    for k, (xyz, rpy, axis) in enumerate(thumb):
        i = 12 + k
        revolute(i, "palm" if k == 0 else f"link_{i - 1}.0", xyz, rpy, axis, ALLEGRO_THUMB_LIMITS[k])
        links.append(Link(f"link_{i}.0", thumb_shapes[k]))
    tip_frames(15, ALLEGRO_THUMB_TIP, "thumb_tip")

    comment = (
        f"Allegro Hand v4, {side} hand. Generated by robots/_generate.py from DESIGN.md section 7 "
        "(kinematics of the BSD-2 SimLab description); primitive geometry; do not edit by hand."
    )
    return urdf_xml(f"allegro_{side}", comment, links, joints, meshes)


# ------------------------------------------------------------------------------ LEAP (DESIGN.md §7)
HALF_PI = 1.57079
LEAP_EFFORT = 0.95
LEAP_VELOCITY = 8.48
LEAP_AXIS = (0.0, 0.0, -1.0)
LEAP_BASE_TO_PALM_LOWER = ((0.0, 0.038, 0.098), (0.0, -HALF_PI, 0.0))
# the role file's palm frame: on base's z axis at the height of palm_lower's origin, axes parallel to base
LEAP_PALM = ((0.0, -0.038, 0.0), (0.0, HALF_PI, 0.0))  # in palm_lower
LEAP_FINGER_LIMITS = {
    "flex": (-0.314, 2.23),
    "side": (-1.047, 1.047),
    "pip": (-0.506, 1.885),
    "dip": (-0.366, 2.042),
}
LEAP_THUMB_LIMITS = [(-0.349, 2.094), (-0.47, 2.443), (-1.20, 1.90), (-1.34, 1.88)]
LEAP_FINGER_TIP = (0.0, -0.048, 0.015)
LEAP_THUMB_TIP = (0.0, -0.06, -0.015)
# (role, joint names in chain order, link names, MCP flexion origin in palm_lower, DIP → fingertip y)
LEAP_FINGERS = [
    (
        "index",
        ["1", "0", "2", "3"],
        ["mcp_joint", "pip", "dip", "fingertip"],
        (-0.0070, 0.0230, -0.0187),
        -0.0361,
    ),
    (
        "middle",
        ["5", "4", "6", "7"],
        ["mcp_joint_2", "pip_2", "dip_2", "fingertip_2"],
        (-0.0071, -0.0224, -0.0187),
        -0.0361,
    ),
    (
        "ring",
        ["9", "8", "10", "11"],
        ["mcp_joint_3", "pip_3", "dip_3", "fingertip_3"],
        (-0.00709, -0.0678, -0.0187),
        -0.03609,
    ),
]
LEAP_THUMB = [  # joint, child link, origin xyz, rpy (parent of the first: palm_lower)
    ("12", "thumb_temp_base", (-0.0693, -0.0012, -0.0216), (0.0, HALF_PI, 0.0)),
    ("13", "thumb_pip", (0.0, 0.0143, -0.013), (HALF_PI, -HALF_PI, 0.0)),
    ("14", "thumb_dip", (0.0, 0.0145, -0.017), (-HALF_PI, 0.0, 0.0)),
    ("15", "thumb_fingertip", (0.0, 0.0466, 0.0002), (0.0, 0.0, 3.14159)),
]
# masses (kg), close to the public description's: palm 0.237, finger links 0.044/0.032/0.037/0.016,
# thumb links 0.032/0.003/0.038/0.049
LEAP_FINGER_MASSES = [0.044, 0.032, 0.037, 0.016]
LEAP_THUMB_MASSES = [0.032, 0.003, 0.038, 0.049]
LEAP_PALM_MASS = 0.237
LEAP_LINK_WIDTH = 0.018
LEAP_TIP_RADIUS = 0.009
LEAP_TIP_SPHERE_MASS = 0.004  # part of the fingertip link's mass, in the white pad


def _leap_pad_centre(tip) -> tuple[float, float, float]:
    """The fingertip sphere's centre (in the distal link), :data:`LEAP_TIP_RADIUS` behind the tip frame."""
    end = np.asarray(tip, float)
    return tuple(float(v) for v in np.round(end - LEAP_TIP_RADIUS * end / np.linalg.norm(end), 9))


def _leap_chain_link(name: str, child_origin, mass: float, tip: bool = False) -> Link:
    """A link drawn as a box from its origin to the next joint (or the tip frame)."""
    end = np.asarray(child_origin, float)
    if not tip:
        return Link(name, [segment_box(np.zeros(3), end, mass, LEAP_LINK_WIDTH)])
    d = end / np.linalg.norm(end)
    centre = end - LEAP_TIP_RADIUS * d  # the sphere touches the tip frame
    return Link(
        name,
        [
            segment_box(np.zeros(3), centre, mass - LEAP_TIP_SPHERE_MASS, LEAP_LINK_WIDTH),
            Shape("sphere", (LEAP_TIP_RADIUS,), tuple(centre), LEAP_TIP_SPHERE_MASS, colour=WHITE),
        ],
    )


def _leap_palm_shapes() -> list[Shape]:
    """Two boxes, laid out in base coordinates and mapped into palm_lower."""
    (t, rpy) = LEAP_BASE_TO_PALM_LOWER
    R = rpy_matrix(rpy)
    t = np.asarray(t)
    # base-frame boxes (min corner, max corner): the upper palm spans the finger row, the lower palm
    # stays clear of the thumb (which sits low on the +y side)
    boxes = [((-0.012, -0.052, 0.030), (0.028, 0.072, 0.082)), ((-0.012, -0.052, 0.0), (0.028, 0.030, 0.030))]
    volumes = [float(np.prod(np.subtract(hi, lo))) for lo, hi in boxes]
    shapes = []
    for (lo, hi), v in zip(boxes, volumes, strict=True):
        lo, hi = np.asarray(lo), np.asarray(hi)
        centre_base = (lo + hi) / 2.0
        centre = R.T @ (centre_base - t)
        size_base = hi - lo
        # palm_lower axes in base: x = base z, y = base y, z = -base x
        size = (size_base[2], size_base[1], size_base[0])
        shapes.append(Shape("box", size, tuple(np.round(centre, 6)), LEAP_PALM_MASS * v / sum(volumes)))
    return shapes


def leap_right(meshes: bool = True) -> str:
    links: list[Link] = [Link("base"), Link("palm_lower", _leap_palm_shapes()), Link("palm")]
    joints: list[Joint] = [
        Joint("base_to_palm_lower", "base", "palm_lower", *LEAP_BASE_TO_PALM_LOWER),
        Joint("palm_lower_to_palm", "palm_lower", "palm", *LEAP_PALM),
    ]

    def revolute(name: str, parent: str, child: str, xyz, rpy, limits) -> None:
        joints.append(Joint(name, parent, child, xyz, rpy, LEAP_AXIS, *limits, LEAP_EFFORT, LEAP_VELOCITY))

    rest = [
        ((-0.0122, 0.0381, 0.0145), (-HALF_PI, 0.0, HALF_PI)),
        ((0.015, 0.0143, -0.013), (HALF_PI, -HALF_PI, 0.0)),
    ]
    for role, names, link_names, mcp, dip_y in LEAP_FINGERS:
        origins = [(mcp, (HALF_PI, HALF_PI, 0.0)), *rest, ((0.0, dip_y, 0.0002), (0.0, 0.0, 0.0))]
        limits = [LEAP_FINGER_LIMITS[k] for k in ("flex", "side", "pip", "dip")]
        for k in range(4):
            parent = "palm_lower" if k == 0 else link_names[k - 1]
            revolute(names[k], parent, link_names[k], *origins[k], limits[k])
            child_origin = origins[k + 1][0] if k < 3 else LEAP_FINGER_TIP
            links.append(_leap_chain_link(link_names[k], child_origin, LEAP_FINGER_MASSES[k], tip=k == 3))
        links.append(Link(f"{role}_tip_head"))
        joints.append(Joint(f"{role}_tip", link_names[3], f"{role}_tip_head", LEAP_FINGER_TIP))
        links.append(Link(f"{role}_tip_centre"))
        joints.append(
            Joint(
                f"{role}_tip_centre", link_names[3], f"{role}_tip_centre", _leap_pad_centre(LEAP_FINGER_TIP)
            )
        )

    for k, (name, child, xyz, rpy) in enumerate(LEAP_THUMB):
        parent = "palm_lower" if k == 0 else LEAP_THUMB[k - 1][1]
        revolute(name, parent, child, xyz, rpy, LEAP_THUMB_LIMITS[k])
        child_origin = LEAP_THUMB[k + 1][2] if k < 3 else LEAP_THUMB_TIP
        links.append(_leap_chain_link(child, child_origin, LEAP_THUMB_MASSES[k], tip=k == 3))
    links.append(Link("thumb_tip_head"))
    joints.append(Joint("thumb_tip", "thumb_fingertip", "thumb_tip_head", LEAP_THUMB_TIP))
    links.append(Link("thumb_tip_centre"))
    joints.append(
        Joint("thumb_tip_centre", "thumb_fingertip", "thumb_tip_centre", _leap_pad_centre(LEAP_THUMB_TIP))
    )

    comment = (
        "LEAP Hand, right. Generated by robots/_generate.py from DESIGN.md section 7 (kinematics of the "
        "MIT-licensed public LEAP description); primitive geometry; do not edit by hand."
    )
    return urdf_xml("leap_right", comment, links, joints, meshes)


def main() -> None:
    outputs = {
        HERE / "allegro_right" / "allegro_right.urdf": allegro("right"),
        HERE / "allegro_left" / "allegro_left.urdf": allegro("left"),
        HERE / "leap_right" / "leap_right.urdf": leap_right(),
    }
    for path, text in outputs.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path.relative_to(HERE.parent)}")


if __name__ == "__main__":
    main()
