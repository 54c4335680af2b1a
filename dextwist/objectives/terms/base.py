"""Residual terms and their stack (the shape of pink's and mink's ``tasks/``).

A :class:`Term` owns a block of rows of a least-squares residual over the variables x (n_x,): its
numpy residual, its Jacobian, its CasADi form and its parameters, side by side (and, optionally, a
residual of many x at once for derivative-free backends). A :class:`TermStack` concatenates terms in
order. The variables are the joints q (the vector stage) or a refinement δ of some of them about a
nominal pose (the twist stage); the objective maps x to q and evaluates the robot's kinematics once
per call, shared by every term: frame positions P (F, 3), their Jacobians JP (F, 3, n_x) with respect
to x when needed, and the oriented tripod of the first three frames when the objective has one
(:class:`Kinematics`; :class:`BatchKinematics` and :class:`SymbolicKinematics` are its batched and
CasADi twins).

The CasADi form of a term maps the symbolic kinematics and x to its rows, reading its own slice of
the stack's parameter vector (:meth:`Term.params` fills the numeric slice in the same order), so the
stack's graph and its parameter layout are assembled from the terms (no offsets kept by hand).
Adding a term is one module with one :class:`Term` subclass, listed in
:data:`dextwist.objectives.terms.TERMS`.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple

import numpy as np

from dextwist.geometry.symbolic import sym_dot

__all__ = [
    "BatchKinematics",
    "Kinematics",
    "SymbolicKinematics",
    "Term",
    "TermStack",
    "TripodKinematics",
    "sym_dot",
]


class TripodKinematics(NamedTuple):
    """The tripod of the first three frames (thumb, index, middle tips), oriented by a latched sign.

    Attributes:
        tri: the :class:`dextwist.geometry.tripod.Tripod` (its ``jac`` with respect to the 9 stacked
            tip coordinates when the Jacobians were asked for).
        a: (3,) the normal times the sign; R: (3, 3) the tool frame oriented the same way.
        J: (9, n_x) the stacked tips' Jacobian with respect to x, or None.
    """

    tri: Any
    a: np.ndarray
    R: np.ndarray
    J: np.ndarray | None = None


class Kinematics(NamedTuple):
    """Frame positions P (F, 3) in the palm frame (m), their Jacobians JP (F, 3, n_x) with respect to
    the variables x (or None), and the oriented tripod (or None when the objective has none)."""

    P: np.ndarray
    JP: np.ndarray | None = None
    tripod: TripodKinematics | None = None


class BatchKinematics(NamedTuple):
    """:class:`Kinematics` of B variable vectors: frame positions P (B, F, 3) and the oriented tripods
    (centroid (B, 3), normal (B, 3), closure (B, 3), tool frame (B, 3, 3), degenerate (B,)) or None."""

    P: np.ndarray
    tripod: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None


class SymbolicKinematics(NamedTuple):
    """The CasADi twin of :class:`Kinematics`: frame positions P (F expressions (3, 1)) and the
    oriented tripod as a dict of expressions (``c``, ``a``, ``e`` (3, 1), ``R`` (3, 3)) or None."""

    P: list[Any]
    tripod: dict[str, Any] | None = None


class Term:
    """One block of residual rows. Subclasses set ``name``, ``n_rows`` and ``n_params`` and implement
    :meth:`residual`, :meth:`jacobian`, :meth:`params` and :meth:`symbolic` (and :meth:`residual_batch`
    to serve derivative-free backends in one pass). ``needs_tripod``: the term reads ``kin.tripod``."""

    name: str = ""
    n_rows: int = 0
    n_params: int = 0
    needs_tripod: bool = False
    registry: ClassVar[list[type[Term]]] = []  # every concrete subclass, in definition order

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.name:
            Term.registry.append(cls)

    def residual(self, kin: Kinematics, x: np.ndarray, r: np.ndarray) -> None:
        """Write the term's rows r (n_rows,) at x (n_x,)."""
        raise NotImplementedError

    def jacobian(self, kin: Kinematics, x: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        """Write the rows r (n_rows,) and their Jacobian J (n_rows, n_x) at x (``kin.JP`` and the
        tripod's ``J`` are given)."""
        raise NotImplementedError

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray, r: np.ndarray) -> None:
        """Write the rows r (B, n_rows) of B variable vectors X (B, n_x) (optional)."""
        raise NotImplementedError

    def params(self, p: np.ndarray) -> None:
        """Write the term's numeric parameters p (n_params,), in the order :meth:`symbolic` reads."""

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        """The rows (n_rows, 1) as a CasADi expression of the symbolic kinematics, the variables x
        (n_x, 1) and the term's parameters p (n_params, 1)."""
        raise NotImplementedError

    @classmethod
    def has_batch(cls) -> bool:
        """The term implements :meth:`residual_batch`."""
        return cls.residual_batch is not Term.residual_batch

    def structure(self) -> tuple:
        """What the CasADi graph depends on besides the parameters (frames used, sizes): graphs are
        cached per structure."""
        return (self.name, self.n_rows, self.n_params)


class ReferenceTerm(Term):
    """A term of the twist objective: rows scaled by √``weight`` against the grip's latched reference
    ``ref`` (set by the objective at activation; None before)."""

    def __init__(self, weight: float) -> None:
        self.weight = float(weight)
        self.sw = math.sqrt(self.weight)
        self.ref: Any = None


class TermStack:
    """Terms concatenated in order: rows, Jacobian rows and parameters.

    Args:
        terms: the terms, in row order.
        n: the number of variables x.
    """

    def __init__(self, terms: list[Term], n: int) -> None:
        self.terms = list(terms)
        self.n = n
        self.n_rows = sum(t.n_rows for t in self.terms)
        self.n_params = sum(t.n_params for t in self.terms)
        self._rows, self._prm = [], []
        r0 = p0 = 0
        for t in self.terms:
            self._rows.append(slice(r0, r0 + t.n_rows))
            self._prm.append(slice(p0, p0 + t.n_params))
            r0, p0 = r0 + t.n_rows, p0 + t.n_params
        self._J = np.zeros((self.n_rows, n))

    @property
    def has_batch(self) -> bool:
        """Every term implements :meth:`Term.residual_batch`."""
        return all(t.has_batch() for t in self.terms)

    @property
    def needs_tripod(self) -> bool:
        """Some term reads the oriented tripod."""
        return any(t.needs_tripod for t in self.terms)

    def residual(self, kin: Kinematics, x: np.ndarray) -> np.ndarray:
        """r (m,) at x (n_x,)."""
        r = np.empty(self.n_rows)
        for t, rows in zip(self.terms, self._rows):
            t.residual(kin, x, r[rows])
        return r

    def residual_jacobian(self, kin: Kinematics, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r (m,) and J (m, n_x) at x (``kin.JP`` is given)."""
        r = np.empty(self.n_rows)
        J = self._J
        for t, rows in zip(self.terms, self._rows):
            t.jacobian(kin, x, r[rows], J[rows])
        return r, J.copy()

    def residual_batch(self, kin: BatchKinematics, X: np.ndarray) -> np.ndarray:
        """R (B, m) of B variable vectors X (B, n_x) (every term must have a batched form)."""
        r = np.empty((len(X), self.n_rows))
        for t, rows in zip(self.terms, self._rows):
            t.residual_batch(kin, X, r[:, rows])
        return r

    def params(self) -> np.ndarray:
        """The parameter vector p (n_params,) of the terms' current state."""
        p = np.empty(self.n_params)
        for t, sl in zip(self.terms, self._prm):
            t.params(p[sl])
        return p

    def symbolic(self, kin: SymbolicKinematics, x: Any, p: Any) -> Any:
        """The stacked rows as a CasADi expression (see :meth:`Term.symbolic`)."""
        import casadi as ca

        blocks = [t.symbolic(kin, x, p[sl]) for t, sl in zip(self.terms, self._prm) if t.n_rows]
        return ca.vertcat(*blocks)

    def structure(self) -> tuple:
        return tuple(t.structure() for t in self.terms)
