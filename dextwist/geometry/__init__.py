"""Geometry shared by the human and the robot side: the fingertip tripod and SO(3) helpers."""

from dextwist.geometry.so3 import inplane_rotation, log3, project_twist
from dextwist.geometry.tripod import Tripod, TripodJacobians, tripod_from_stack, tripod_geometry

__all__ = [
    "Tripod",
    "TripodJacobians",
    "inplane_rotation",
    "log3",
    "project_twist",
    "tripod_from_stack",
    "tripod_geometry",
]
