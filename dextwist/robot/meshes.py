"""Mesh files of a URDF: where relative and ``package://`` paths point, and URDF texts that other
tools can load (absolute mesh paths; visuals whose mesh is missing, or that a tool cannot read, left
out and named). Used by the viewer (all formats Pinocchio reads) and the simulation (PyBullet reads
.obj, .stl and .dae only).
"""

from __future__ import annotations

import hashlib
import os
import xml.etree.ElementTree as ET
from pathlib import Path


def resolve_mesh(filename: str, urdf: str | Path) -> Path | None:
    """A URDF mesh filename as a file: relative to the URDF's folder, ``package://NAME/...`` under one
    of :func:`package_dirs`, ``file://`` or absolute; None when no such file exists."""
    folder = Path(urdf).resolve().parent
    if filename.startswith("package://"):
        rel = filename[len("package://") :]
        cands = [Path(d) / rel for d in package_dirs(urdf)]
        cands.append(folder / rel.split("/", 1)[-1])  # package://NAME/x beside the URDF as x
    elif filename.startswith("file://"):
        cands = [Path(filename[len("file://") :])]
    else:
        cands = [Path(filename) if Path(filename).is_absolute() else folder / filename]
    return next((c.resolve() for c in cands if c.is_file()), None)


def resolved_urdf(urdf: str | Path, formats: tuple[str, ...] | None = None) -> tuple[str, list[str]]:
    """The URDF's text with every mesh path made absolute, and the visuals left out because their
    file does not exist or (``formats``: the suffixes a tool reads) has another format, named as
    "link (filename)". A missing collision mesh is left as it is (the loader then names it)."""
    tree = ET.parse(urdf)
    for m in tree.getroot().iterfind(".//collision/geometry/mesh"):
        path = resolve_mesh(m.get("filename", ""), urdf)
        if path is not None:
            m.set("filename", str(path))
    dropped = []
    for link in tree.getroot().iter("link"):
        for vis in link.findall("visual"):
            m = vis.find("geometry/mesh")
            if m is None:
                continue
            path = resolve_mesh(m.get("filename", ""), urdf)
            if path is None or (formats is not None and path.suffix.lower() not in formats):
                dropped.append(f"{link.get('name')} ({m.get('filename')})")
                link.remove(vis)
            else:
                m.set("filename", str(path))
    return ET.tostring(tree.getroot(), encoding="unicode"), dropped


def package_dirs(urdf: str | Path) -> list[str]:
    """Where Pinocchio looks for mesh files: the URDF's folder (relative paths) and its ancestors
    (``package://NAME/...`` resolves to ``<dir>/NAME/...``)."""
    folder = Path(urdf).resolve().parent
    return [str(d) for d in (folder, *list(folder.parents)[:3])]


PYBULLET_FORMATS = (".obj", ".stl", ".dae")


#: the inertial (kg, kg·m²) given to a link the URDF gives none: massless in URDF, but PyBullet gives
#: such a link 1 kg and a unit inertia (a tip frame added as a bare ``<link>``: 6 kg of hand)
MASSLESS_KG, MASSLESS_INERTIA = 1e-5, 1e-10


def _massless_inertials(text: str) -> tuple[str, int]:
    """``text`` with an :data:`MASSLESS_KG` inertial in every link that has none, and how many."""
    root = ET.fromstring(text)
    bare = [link for link in root.iter("link") if link.find("inertial") is None]
    for link in bare:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "mass", value=f"{MASSLESS_KG:g}")
        i = f"{MASSLESS_INERTIA:g}"
        ET.SubElement(inertial, "inertia", ixx=i, iyy=i, izz=i, ixy="0", ixz="0", iyz="0")
    return (ET.tostring(root, encoding="unicode") if bare else text), len(bare)


def pybullet_urdf(urdf: str | Path) -> tuple[Path, list[str]]:
    """A URDF PyBullet can load: ``urdf`` itself when every mesh is in a format PyBullet reads, its
    paths resolve as PyBullet looks for them (relative to the URDF) and every link has an inertial,
    else a copy in the cache (``$DEXTWIST_CACHE`` or ``~/.cache/dextwist/urdf``) with absolute mesh
    paths, the unreadable visuals left out (visuals only: the contacts use the collision geometry) and
    a negligible inertial (:data:`MASSLESS_KG`) in each link without one. Also returns those visuals."""
    text, dropped = resolved_urdf(urdf, PYBULLET_FORMATS)
    text, bare = _massless_inertials(text)
    plain = all(
        not m.get("filename", "").startswith("package://") for m in ET.parse(urdf).getroot().iter("mesh")
    )
    if not dropped and plain and not bare:
        return Path(urdf), []
    return cached_urdf(text, Path(urdf).stem), dropped


def cached_urdf(text: str, stem: str) -> Path:
    """A URDF text as a file in the cache (``$DEXTWIST_CACHE`` or ``~/.cache/dextwist``, ``urdf/``),
    named by ``stem`` and a hash of the text; written once (atomically: parallel workers may ask for
    the same file). Its mesh paths must be absolute."""
    cache = Path(os.environ.get("DEXTWIST_CACHE", "~/.cache/dextwist")).expanduser() / "urdf"
    cache.mkdir(parents=True, exist_ok=True)
    out = cache / f"{stem}_{hashlib.sha1(text.encode()).hexdigest()[:12]}.urdf"
    if not out.is_file():
        tmp = out.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        tmp.replace(out)
    return out
