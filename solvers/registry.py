"""Registry of solver backends: built-ins and third-party plugins via entry points.

Backends register under the entry-point group ``dextwist.solvers`` (name → ``module:Class``), the same
way a third-party package would; :func:`register` adds one at run time (tests, notebooks).
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any

from dextwist.errors import UnknownSolverError
from dextwist.solvers.base import Solver

GROUP = "dextwist.solvers"
_runtime: dict[str, type[Solver]] = {}


def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def available() -> list[str]:
    """Names of all registered backends (entry points and run-time registrations)."""
    return sorted(set(_entry_points()) | set(_runtime))


def register(name: str, cls: type[Solver]) -> None:
    """Register a backend class under ``name`` for this process."""
    if not (isinstance(cls, type) and issubclass(cls, Solver)):
        raise TypeError(f"{cls!r} is not a dextwist.solvers.Solver subclass")
    _runtime[name] = cls


def unregister(name: str) -> None:
    """Remove a run-time registration."""
    _runtime.pop(name, None)


def get_solver_class(name: str) -> type[Solver]:
    """The backend class called ``name``; unknown names raise UnknownSolverError with the known ones."""
    if name in _runtime:
        return _runtime[name]
    eps = _entry_points()
    if name not in eps:
        raise UnknownSolverError(f"unknown solver {name!r}; registered solvers: {available()}")
    cls = eps[name].load()
    if not (isinstance(cls, type) and issubclass(cls, Solver)):
        raise UnknownSolverError(f"entry point {name!r} does not name a Solver subclass")
    return cls


def make_solver(name: str, **options: Any) -> Solver:
    """An instance of backend ``name`` with its options (checked: :meth:`Solver.check_options`)."""
    cls = get_solver_class(name)
    cls.check_options(options)
    return cls(**options)
