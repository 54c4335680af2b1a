"""Solver backends of DexTwist (installed as ``dextwist.solvers``) and their registry."""

from dextwist.solvers.base import LeastSquaresProblem, Solver, SolveResult, SolveStatus, clip_box
from dextwist.solvers.registry import available, get_solver_class, make_solver, register, unregister

__all__ = [
    "LeastSquaresProblem",
    "SolveResult",
    "SolveStatus",
    "Solver",
    "available",
    "clip_box",
    "get_solver_class",
    "make_solver",
    "register",
    "unregister",
]
