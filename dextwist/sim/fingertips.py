"""The simulated fingertip's collision shape (``hand.fingertip``).

The bundled descriptions (``robots/_generate.py``) give each distal link a box from its joint to the
tip sphere's centre and the sphere on its end: a bounding box of the finger, not its shape. The
Allegro's box is 27.5 mm wide over a 24 mm sphere, so its edges stand 1.75 mm out of the sphere at
the equator and its corners up to 4.9 mm; the LEAP's 18 × 18 mm box over a 9 mm sphere stands out
3.7 mm at its edges. A finger pressing a rim sideways then holds it with a box corner the grip's
geometry (which places spheres) does not know. The real fingertips are rounded elastomer pads.

``fingertip = "capsule"`` (the default) replaces such a box by a capsule on the same segment (the
box's long axis, from its far end to the sphere's centre), :data:`RECESS` thinner than the sphere: the
finger's side is the sphere swept along the link, with no edge or corner, and the tip is the sphere
alone. (A capsule of the sphere's own radius ends in a copy of the sphere: both shapes touch at the
same point and Bullet counts the contact twice, measured 40–50 kN/m for the pad's 25.3.) ``"urdf"``
keeps the description's shapes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from dextwist.robot.meshes import cached_urdf, resolve_mesh

#: the sphere's centre must lie this close (m) to the end of the box's long axis
_ON_AXIS = 1e-4
#: m: the capsule's radius is the tip sphere's less this
RECESS = 0.001


def _origin(collision: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,), rotation (3, 3)) of a ``<collision>``'s origin in its link's frame."""
    o = collision.find("origin")
    xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return xyz, pin.rpy.rpyToMatrix(*rpy)


def _capsule_link(link: ET.Element) -> int:
    """Replace, in one ``<link>``, each box whose long axis ends at a sphere's centre by the capsule
    :data:`RECESS` thinner than that sphere on the same axis. Returns how many were replaced."""
    spheres = []
    for col in link.findall("collision"):
        s = col.find("geometry/sphere")
        if s is not None:
            spheres.append((_origin(col)[0], float(s.get("radius"))))
    n = 0
    for col in link.findall("collision"):
        geom = col.find("geometry")
        box = geom.find("box") if geom is not None else None
        if box is None:
            continue
        size = [float(v) for v in box.get("size").split()]
        c, R = _origin(col)
        end = c + R[:, 2] * size[2] / 2.0  # the box's +z end (the sphere's side)
        for centre, radius in spheres:
            if np.linalg.norm(end - centre) < _ON_AXIS:
                geom.remove(box)
                ET.SubElement(geom, "capsule", radius=f"{radius - RECESS:.6g}", length=f"{size[2]:.9g}")
                n += 1
                break
    return n


def capsule_fingertips(urdf: str | Path) -> tuple[Path, int]:
    """A copy of ``urdf`` in the URDF cache (:func:`~dextwist.robot.meshes.cached_urdf`, its mesh
    paths made absolute) whose fingertip boxes are capsules (module doc), and how many were replaced;
    ``urdf`` itself when none is."""
    urdf = Path(urdf)
    root = ET.parse(urdf).getroot()
    n = sum(_capsule_link(link) for link in root.iter("link"))
    if n == 0:
        return urdf, 0
    for m in root.iter("mesh"):
        path = resolve_mesh(m.get("filename", ""), urdf)
        if path is not None:
            m.set("filename", str(path))
    return cached_urdf(ET.tostring(root, encoding="unicode"), f"{urdf.stem}_capsules"), n
