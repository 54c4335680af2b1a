"""Rotations about an axis and the rigidity of poses (re-exported from :mod:`dextwist.geometry.se3`,
the rigid-motion layer)."""

from dextwist.geometry.se3 import (
    MAX_TRANSLATION,
    ORTHONORMALISE_TOL,
    RIGID_TOL,
    Rows,
    is_rigid,
    rigid_or_none,
    rigidity_error,
    rotation_about,
    rotation_rows,
)

__all__ = [
    "MAX_TRANSLATION",
    "ORTHONORMALISE_TOL",
    "RIGID_TOL",
    "Rows",
    "is_rigid",
    "rigid_or_none",
    "rigidity_error",
    "rotation_about",
    "rotation_rows",
]
