"""Residual terms and their stack (the shape of pink's and mink's ``tasks/``).

A :class:`Term` owns a block of rows of a least-squares residual over the joints q (n,): its numpy
residual, its Jacobian, its CasADi form and its parameters, side by side. A :class:`TermStack`
concatenates terms in order; the robot's kinematics (frame positions P (F, 3), and their Jacobians
JP (F, 3, n) when needed) are evaluated once per call and shared by every term (:class:`Kinematics`).

The CasADi form of a term maps the symbolic frame positions and q to its rows, reading its own
slice of the stack's parameter vector (:meth:`Term.params` fills the numeric slice in the same
order), so the stack's graph and its parameter layout are assembled from the terms (no offsets kept
by hand). Adding a term is one module with one :class:`Term` subclass.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np


def sym_dot(a: Any, b: Any) -> Any:
    """a · b of two (3, 1) expressions, summed in index order."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


class Kinematics(NamedTuple):
    """Frame positions P (F, 3) in the palm frame (m) and their Jacobians JP (F, 3, n), or None."""

    P: np.ndarray
    JP: np.ndarray | None = None


class Term:
    """One block of residual rows. Subclasses set ``name``, ``n_rows`` and ``n_params`` and implement
    :meth:`residual`, :meth:`jacobian`, :meth:`params` and :meth:`symbolic`."""

    name: str = ""
    n_rows: int = 0
    n_params: int = 0

    def residual(self, kin: Kinematics, q: np.ndarray, r: np.ndarray) -> None:
        """Write the term's rows r (n_rows,) at q (n,)."""
        raise NotImplementedError

    def jacobian(self, kin: Kinematics, q: np.ndarray, r: np.ndarray, J: np.ndarray) -> None:
        """Write the rows r (n_rows,) and their Jacobian J (n_rows, n) at q (``kin.JP`` is given)."""
        raise NotImplementedError

    def params(self, p: np.ndarray) -> None:
        """Write the term's numeric parameters p (n_params,), in the order :meth:`symbolic` reads."""

    def symbolic(self, P: list[Any], q: Any, p: Any) -> Any:
        """The rows (n_rows, 1) as a CasADi expression of the frame positions P (F expressions (3, 1)),
        the joints q (n, 1) and the term's parameters p (n_params, 1)."""
        raise NotImplementedError

    def structure(self) -> tuple:
        """What the CasADi graph depends on besides the parameters (frames used, sizes): graphs are
        cached per structure."""
        return (self.name, self.n_rows, self.n_params)


class TermStack:
    """Terms concatenated in order: rows, Jacobian rows and parameters.

    Args:
        terms: the terms, in row order.
        n: the number of joints.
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

    def residual(self, kin: Kinematics, q: np.ndarray) -> np.ndarray:
        """r (m,) at q (n,)."""
        r = np.empty(self.n_rows)
        for t, rows in zip(self.terms, self._rows):
            t.residual(kin, q, r[rows])
        return r

    def residual_jacobian(self, kin: Kinematics, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r (m,) and J (m, n) at q (``kin.JP`` is given)."""
        r = np.empty(self.n_rows)
        J = self._J
        for t, rows in zip(self.terms, self._rows):
            t.jacobian(kin, q, r[rows], J[rows])
        return r, J.copy()

    def params(self) -> np.ndarray:
        """The parameter vector p (n_params,) of the terms' current state."""
        p = np.empty(self.n_params)
        for t, sl in zip(self.terms, self._prm):
            t.params(p[sl])
        return p

    def symbolic(self, P: list[Any], q: Any, p: Any) -> Any:
        """The stacked rows as a CasADi expression (see :meth:`Term.symbolic`)."""
        import casadi as ca

        blocks = [t.symbolic(P, q, p[sl]) for t, sl in zip(self.terms, self._prm) if t.n_rows]
        return ca.vertcat(*blocks)

    def structure(self) -> tuple:
        return tuple(t.structure() for t in self.terms)
