"""Drawing primitives for Meshcat: the robot's URDF visuals, arrows, text, thin segments.

The robot hand is drawn from the visual geometry of its URDF, read through Pinocchio
(``pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL)``): boxes, cylinders, spheres, capsules
and meshes: STL/OBJ/DAE files as meshcat reads them, any other format Pinocchio's loader reads (.glb)
from the triangles it loaded. Relative and ``package://`` mesh paths resolve against the URDF's folder
(:func:`package_dirs`); a visual that cannot be read is left out with a warning that names it. Each
visual is placed by forward kinematics.

Meshcat's cylinders run along their local y axis; URDF cylinders and everything this package draws
along an axis (arrows, bones, segments) use z, so a fixed rotation ``Y_TO_Z`` is applied inside each
such node.
"""

from __future__ import annotations

import uuid
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dextwist.geometry.tripod import cross
from dextwist.robot.meshes import package_dirs, resolved_urdf  # noqa: F401 (package_dirs re-exported)

try:
    import meshcat.geometry as mg
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("dextwist.viz needs meshcat: pip install 'dextwist[viz]'") from e

# rotation taking meshcat's cylinder axis (+y) onto +z
Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def fresh(*elements) -> None:
    """Give meshcat scene elements random (uuid4) identifiers instead of meshcat's uuid1, which embed
    the host's hardware address into exported HTML files."""
    for e in elements:
        if e is not None:
            e.uuid = str(uuid.uuid4())


def phong(color: int, opacity: float = 1.0, **kw) -> mg.MeshPhongMaterial:
    m = mg.MeshPhongMaterial(color=color, opacity=opacity, **kw)
    fresh(m)
    return m


def mesh(geometry, material) -> mg.Mesh:
    """A mesh object with fresh identifiers for itself and its parts."""
    fresh(geometry, getattr(material, "map", None))
    obj = mg.Mesh(geometry, material)
    fresh(obj)
    return obj


class Plane(mg.Geometry):
    """A rectangle in the local x–y plane, facing +z (three.js PlaneGeometry)."""

    def __init__(self, width: float, height: float) -> None:
        super().__init__()
        self.width = float(width)
        self.height = float(height)

    def lower(self, object_data):
        return {
            "uuid": self.uuid,
            "type": "PlaneGeometry",
            "width": self.width,
            "height": self.height,
            "widthSegments": 1,
            "heightSegments": 1,
        }


class TextTexture(mg.Texture):
    """Text drawn by the viewer on a 256×256 canvas (meshcat's ``_text`` texture type)."""

    def __init__(self, text: str, font_size: int = 40, font_face: str = "sans-serif") -> None:
        super().__init__()
        self.text = text
        self.font_size = int(font_size)
        self.font_face = font_face

    def lower(self, object_data):
        return {
            "uuid": self.uuid,
            "type": "_text",
            "text": self.text,
            "font_size": self.font_size,
            "font_face": self.font_face,
        }


def text_object(text: str, width: float = 0.12, font_size: int = 28) -> mg.Mesh:
    """A square plane (``width`` m) showing ``text``, facing its local +z, reading along local +x."""
    tex = TextTexture(text, font_size=font_size)
    # alphaTest discards the canvas' transparent pixels, so overlapping text planes do not hide each other
    mat = mg.MeshBasicMaterial(map=tex, transparent=True, side=2, alphaTest=0.3)
    fresh(mat)
    return mesh(Plane(width, width), mat)


def cylinder_z(length: float, radius: float, radius_top: float | None = None):
    """A cylinder (or cone with ``radius_top`` = 0) of ``length`` along the node's local y axis."""
    if radius_top is None:
        return mg.Cylinder(length, radius)
    return mg.Cylinder(length, radiusTop=radius_top, radiusBottom=radius)


def translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def frame_along(z: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(4, 4) pose at ``origin`` whose z axis is the unit of ``z`` (x, y completed arbitrarily)."""
    z = np.asarray(z, float)
    n = float(np.linalg.norm(z))
    T = translation(origin)
    if not np.isfinite(n) or n < 1e-12:
        return T
    z = z / n
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = cross(helper, z)
    x /= np.linalg.norm(x)
    T[:3, :3] = np.column_stack([x, cross(z, x), z])
    return T


def segment_pose(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose and scale for a unit-length z-segment node so that it spans a → b.

    The node holds a unit segment from z = 0 to z = 1; the returned scale (3,) stretches z to |b − a|
    (a zero-length segment gets a tiny scale, not a singular matrix).
    """
    d = np.asarray(b, float) - np.asarray(a, float)
    L = float(np.linalg.norm(d))
    if not np.isfinite(L):
        return translation(np.zeros(3)), np.array([1e-6, 1e-6, 1e-6])
    return frame_along(d if L > 1e-12 else np.array([0.0, 0.0, 1.0]), a), np.array([1.0, 1.0, max(L, 1e-6)])


@dataclass(frozen=True)
class Visual:
    """One visual primitive of the robot: its meshcat object, the frame it rides on and its offset."""

    name: str
    parent_joint: int
    placement: np.ndarray  # (4, 4) pose of the primitive in its parent joint's frame (URDF convention)
    obj: mg.Mesh
    local: np.ndarray  # (4, 4) fixed transform inside the node (axis fix and mesh scale)


def robot_visuals(model, urdf: str | Path, colors: dict[str, int] | None = None) -> list[Visual]:
    """The URDF's visual primitives as meshcat objects, via Pinocchio's visual GeometryModel.

    ``colors`` may give ``link`` (boxes, cylinders, capsules, meshes) and ``tip`` (spheres) colours;
    without it the URDF's material colours are used.
    """
    import pinocchio as pin

    text, dropped = resolved_urdf(urdf)
    gmodel = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL)
    out: list[Visual] = []
    for g in gmodel.geometryObjects:
        geo = g.geometry
        kind = type(geo).__name__
        local = np.eye(4)
        if kind == "Box":
            shape = mg.Box((2.0 * np.asarray(geo.halfSide)).tolist())
        elif kind == "Sphere":
            shape = mg.Sphere(float(geo.radius))
        elif kind == "Cylinder":
            shape = mg.Cylinder(2.0 * float(geo.halfLength), float(geo.radius))
            local = Y_TO_Z
        elif kind == "Capsule":  # drawn as its cylinder part
            shape = mg.Cylinder(2.0 * float(geo.halfLength) + 2 * float(geo.radius), float(geo.radius))
            local = Y_TO_Z
        else:
            path = Path(str(getattr(g, "meshPath", "")))
            loaders = {".stl": mg.StlMeshGeometry, ".obj": mg.ObjMeshGeometry, ".dae": mg.DaeMeshGeometry}
            if path.suffix.lower() in loaders and path.is_file():  # the file itself, as meshcat reads it
                shape = loaders[path.suffix.lower()].from_file(str(path))
                local = np.diag([*np.asarray(g.meshScale, float), 1.0])
            elif hasattr(geo, "num_tris") and geo.num_tris > 0:  # .glb and others: Pinocchio's loaded mesh
                shape = triangles_of(geo)  # (its vertices are scaled already)
            else:
                dropped.append(f"{g.name} ({path.name or kind})")
                continue
        rgba = np.asarray(g.meshColor, float)
        role = "tip" if kind == "Sphere" else "link"
        if colors and role in colors:
            color, opacity = colors[role], 1.0
        else:
            color = (
                int(np.clip(rgba[0], 0, 1) * 255) << 16
                | int(np.clip(rgba[1], 0, 1) * 255) << 8
                | int(np.clip(rgba[2], 0, 1) * 255)
            )
            opacity = float(np.clip(rgba[3], 0.05, 1.0))
        out.append(
            Visual(
                name=str(g.name),
                parent_joint=int(g.parentJoint),
                placement=np.asarray(g.placement.homogeneous, float).copy(),
                obj=mesh(shape, phong(color, opacity)),
                local=local,
            )
        )
    if dropped:
        warnings.warn(
            f"{Path(urdf).name}: {len(dropped)} visual(s) not drawn, their mesh is missing or unreadable: "
            f"{', '.join(dropped[:6])}{' ...' if len(dropped) > 6 else ''}",
            stacklevel=2,
        )
    return out


def triangles_of(geo) -> mg.TriangularMeshGeometry:
    """A meshcat mesh from a mesh Pinocchio loaded (a coal BVH model: vertices and triangles)."""
    V = np.asarray(geo.vertices(), dtype=float).reshape(-1, 3)
    F = np.array(
        [[t[0], t[1], t[2]] for t in (geo.tri_indices(i) for i in range(geo.num_tris))], dtype=np.uint32
    )
    return mg.TriangularMeshGeometry(V, F)


def _sphere_template(n_lat: int = 6, n_lon: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere (vertices (V, 3), faces (F, 3)) as a latitude–longitude mesh."""
    verts = [[0.0, 0.0, 1.0]]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            verts.append([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    verts.append([0.0, 0.0, -1.0])
    faces = []
    for j in range(n_lon):
        faces.append([0, 1 + j, 1 + (j + 1) % n_lon])
    for i in range(n_lat - 2):
        a, b = 1 + i * n_lon, 1 + (i + 1) * n_lon
        for j in range(n_lon):
            j2 = (j + 1) % n_lon
            faces += [[a + j, b + j, b + j2], [a + j, b + j2, a + j2]]
    last = len(verts) - 1
    base = 1 + (n_lat - 2) * n_lon
    for j in range(n_lon):
        faces.append([base + j, last, base + (j + 1) % n_lon])
    return np.asarray(verts, float), np.asarray(faces, np.uint32)


def _tube_template(n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Open unit cylinder along z from 0 to 1, radius 1."""
    ang = 2 * np.pi * np.arange(n) / n
    ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros(n)])
    verts = np.vstack([ring, ring + np.array([0.0, 0.0, 1.0])])
    faces = []
    for j in range(n):
        j2 = (j + 1) % n
        faces += [[j, j2, n + j2], [j, n + j2, n + j]]
    return verts, np.asarray(faces, np.uint32)


_SPHERE = _sphere_template()
_TUBE = _tube_template()


def _rgb(color: int) -> np.ndarray:
    return np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], float) / 255.0


def skeleton_mesh(
    points: np.ndarray,
    radii: np.ndarray,
    bones: list[tuple[int, int]],
    bone_radius: float,
    joint_color: int,
    bone_color: int,
) -> mg.TriangularMeshGeometry | None:
    """One triangle mesh of spheres at ``points`` (finite rows) and tubes along ``bones``: the human
    skeleton of the live viewer in a single object (one command per frame instead of one per part)."""
    V, F, C = [], [], []
    n = 0
    sv, sf = _SPHERE
    for p, r in zip(points, radii, strict=True):
        if not np.all(np.isfinite(p)):
            continue
        V.append(sv * r + p)
        F.append(sf + n)
        n += len(sv)
        C.append(np.broadcast_to(_rgb(joint_color), sv.shape))
    tv, tf = _TUBE
    for i, j in bones:
        a, b = points[i], points[j]
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        T, s = segment_pose(a, b)
        local = tv * [bone_radius, bone_radius, s[2]]
        V.append(local @ T[:3, :3].T + T[:3, 3])
        F.append(tf + n)
        n += len(tv)
        C.append(np.broadcast_to(_rgb(bone_color), tv.shape))
    if not V:
        return None
    g = mg.TriangularMeshGeometry(np.vstack(V), np.vstack(F), color=np.vstack(C))
    fresh(g)
    return g
