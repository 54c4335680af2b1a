"""Rotations about an axis (re-exported from :mod:`dextwist.geometry.se3`, the rigid-motion layer)."""

from dextwist.geometry.se3 import Rows, rotation_about, rotation_rows

__all__ = ["Rows", "rotation_about", "rotation_rows"]
