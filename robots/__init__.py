"""Bundled robot descriptions (installed as ``dextwist.robots``).

Each hand is a folder holding its URDF and a role file ``hand.toml`` (format: docs/robot_description.md).
The URDFs are generated from the kinematic tables of the design by ``_generate.py`` in this folder.
"""

from __future__ import annotations

from pathlib import Path

from dextwist.errors import RobotDescriptionError

__all__ = ["ROLE_FILE", "bundled_robots", "robot_dir"]

ROLE_FILE = "hand.toml"
_HERE = Path(__file__).resolve().parent


def bundled_robots() -> list[str]:
    """Names of the bundled hands (the folders beside this module that hold a ``hand.toml``), sorted."""
    return sorted(
        p.name
        for p in _HERE.iterdir()
        if p.is_dir() and not p.name.startswith(("_", ".")) and (p / ROLE_FILE).is_file()
    )


def robot_dir(name: str) -> Path:
    """The folder of the bundled hand ``name``; :class:`RobotDescriptionError` for an unknown name."""
    known = bundled_robots()
    if name not in known:
        raise RobotDescriptionError(f"unknown robot {name!r}; bundled robots: {', '.join(known) or '(none)'}")
    return _HERE / name
