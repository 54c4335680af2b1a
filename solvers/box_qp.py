"""The box QP of a Gauss-Newton step: minimise ½ dᵀP d + qᵀd subject to lb ≤ d ≤ ub, P symmetric
positive definite (n small).

The QP is strictly convex, so a point that satisfies its KKT conditions is its solution. Such a point
is cheap to verify for a guessed active set (which coordinates sit at which bound): fix those at
their bounds, solve the free ones' linear system, and check the bounds and the multipliers' signs.
:class:`BoxQP` tries, in order, the active set of the stream's last step, none (the unconstrained
minimiser), and the bounds the unconstrained minimiser crosses; only when all fail does it call a QP
solver through qpsolvers (daqp by default), whose active set becomes the next guess.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import qpsolvers
import scipy.sparse
from scipy.linalg import lapack

from dextwist.solvers.base import clip_box

# QP solvers whose qpsolvers interface accepts an initial guess
WARM = {"daqp", "osqp", "proxqp", "qpalm", "highs", "piqp", "scs"}
# QP solvers that want the Hessian as a sparse matrix
SPARSE = {"osqp", "clarabel", "scs", "highs", "qpalm", "piqp"}
_gesv = lapack.dgesv  # LU with partial pivoting: numpy.linalg.solve's routine without its per-call checks


class ActiveSet(NamedTuple):
    """Coordinates at their lower bound, at their upper bound (lists of indices) and the free ones
    (int array)."""

    lower: list[int]
    upper: list[int]
    free: np.ndarray

    @classmethod
    def of(cls, at_lo: np.ndarray, at_hi: np.ndarray) -> ActiveSet:
        """From boolean masks (n,) (a coordinate in both counts as at its lower bound)."""
        at_hi = at_hi & ~at_lo
        return cls(
            np.flatnonzero(at_lo).tolist(), np.flatnonzero(at_hi).tolist(), np.flatnonzero(~(at_lo | at_hi))
        )

    @property
    def n(self) -> int:
        return len(self.lower) + len(self.upper) + len(self.free)


def inside(d: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> bool:
    """lb − 1e-12 ≤ d ≤ ub + 1e-12 everywhere (NaN is outside), on Python floats (n is small)."""
    return all(lo - 1e-12 <= v <= hi + 1e-12 for v, lo, hi in zip(d.tolist(), lb.tolist(), ub.tolist()))


def kkt_solution(
    P: np.ndarray, q: np.ndarray, lb: np.ndarray, ub: np.ndarray, active: ActiveSet
) -> np.ndarray | None:
    """The box QP's solution d (n,) if ``active`` is its active set, else None.

    With the active coordinates fixed at their bounds, the free ones solve P_FF d_F = −(q + P d)_F;
    the guess is right exactly when d_F lies inside its bounds and the multipliers g = P d + q have the
    KKT signs (g ≥ 0 at a lower bound, g ≤ 0 at an upper one)."""
    d = np.zeros(len(q))
    if active.lower:
        d[active.lower] = lb[active.lower]
    if active.upper:
        d[active.upper] = ub[active.upper]
    F = active.free
    if len(F):
        P_F = P[F]
        d_F, info = _gesv(P_F[:, F], -(q[F] + P_F @ d))[2:]
        if info != 0:  # singular
            return None
        d[F] = d_F
    if not inside(d, lb, ub):
        return None
    g = (P @ d + q).tolist()
    if any(g[i] < -1e-9 for i in active.lower) or any(g[i] > 1e-9 for i in active.upper):
        return None
    return d


class BoxQP:
    """Box QPs of problem streams (a stream per key keeps its last active set as the first guess).

    Args:
        qp_solver: the qpsolvers name of the solver for QPs no guess solves.
    """

    def __init__(self, qp_solver: str = "daqp") -> None:
        self.qp_solver = qp_solver
        self._last: dict[str, ActiveSet] = {}
        self.calls = self.solver_calls = 0  # QPs solved, and how many of them by the QP solver

    def reset(self) -> None:
        self._last.clear()

    def solve(
        self,
        P: np.ndarray,
        q: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        init: np.ndarray | None = None,
        key: str = "",
    ) -> np.ndarray | None:
        """The solution d (n,) of the box QP (None when the QP solver fails); ``init``: a warm start
        for the QP solver."""
        self.calls += 1
        n = len(q)
        last = self._last.get(key)
        if last is not None and last.n == n and (last.lower or last.upper):
            d = kkt_solution(P, q, lb, ub, last)
            if d is not None:
                return d
        d0, info = _gesv(P, -q)[2:]  # the unconstrained minimiser
        if info == 0:
            if inside(d0, lb, ub):
                self._last[key] = ActiveSet([], [], np.arange(n))
                return d0
            crossed = ActiveSet.of(d0 < lb, d0 > ub)  # the bounds it crosses, as the next guess
            d = kkt_solution(P, q, lb, ub, crossed)
            if d is not None:
                self._last[key] = crossed
                return d
        return self._qpsolvers(P, q, lb, ub, init, key)

    def _qpsolvers(
        self, P: np.ndarray, q: np.ndarray, lb: np.ndarray, ub: np.ndarray, init: np.ndarray | None, key: str
    ) -> np.ndarray | None:
        self.solver_calls += 1
        kw: dict[str, Any] = {}
        if init is not None and self.qp_solver in WARM:
            kw["initvals"] = init
        if self.qp_solver in SPARSE:  # these take sparse matrices (a dense one is converted)
            P = scipy.sparse.csc_matrix(P)
        sol = qpsolvers.solve_problem(qpsolvers.Problem(P, q, lb=lb, ub=ub), solver=self.qp_solver, **kw)
        if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
            return None
        d = clip_box(np.asarray(sol.x), lb, ub)
        self._last[key] = ActiveSet.of(d <= lb + 1e-9, d >= ub - 1e-9)
        return d
