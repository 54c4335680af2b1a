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


def pybullet_urdf(urdf: str | Path) -> tuple[Path, list[str]]:
    """A URDF PyBullet can load: ``urdf`` itself when every mesh is in a format PyBullet reads and
    its paths resolve as PyBullet looks for them (relative to the URDF), else a copy in the cache
    (``$DEXTWIST_CACHE`` or ``~/.cache/dextwist/urdf``) with absolute mesh paths and the unreadable
    visuals left out (visuals only: the contacts use the collision geometry). Also returns those."""
    text, dropped = resolved_urdf(urdf, PYBULLET_FORMATS)
    plain = all(
        not m.get("filename", "").startswith("package://") for m in ET.parse(urdf).getroot().iter("mesh")
    )
    if not dropped and plain:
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
