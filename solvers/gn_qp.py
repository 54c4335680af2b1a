"""``gn_qp``: Gauss-Newton / Levenberg-Marquardt with each step a box-constrained QP via qpsolvers.

Step d minimises ½‖J d + r‖² + ½ λ‖d‖² subject to max(lower − x, −step_max) ≤ d ≤
min(upper − x, step_max); it is accepted when it lowers ‖r‖², otherwise λ grows and the step is
retried. Stops after ``max_iter`` iterations or when the step or the relative cost decrease falls
under ``tol``. The QP solver (``qp_solver``) is any name qpsolvers knows: daqp (default), osqp,
proxqp, quadprog, clarabel, ...
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import qpsolvers
import scipy.sparse

from dextwist.errors import SolverError
from dextwist.solvers.base import LeastSquaresProblem, Solver, SolveResult, SolveStatus, clip_box

# QP solvers whose qpsolvers interface accepts an initial guess
_WARM = {"daqp", "osqp", "proxqp", "qpalm", "highs", "piqp", "scs"}
# QP solvers that want the Hessian as a sparse matrix
_SPARSE = {"osqp", "clarabel", "scs", "highs", "qpalm", "piqp"}


class GaussNewtonQPSolver(Solver):
    """Options: max_iter (3), tol (1e-6), damping λ (1e-6), qp_solver ("daqp")."""

    name: ClassVar[str] = "gn_qp"
    needs_jacobian: ClassVar[bool] = True
    option_ranges: ClassVar[dict] = {"max_iter": (1, None), "tol": (0.0, None), "damping": (0.0, None)}

    def __init__(
        self,
        max_iter: int = 3,
        tol: float = 1e-6,
        damping: float = 1e-6,
        qp_solver: str = "daqp",
        **options: Any,
    ) -> None:
        super().__init__(**options)
        if qp_solver not in qpsolvers.available_solvers:
            raise SolverError(
                f"QP solver {qp_solver!r} is not installed; available: {sorted(qpsolvers.available_solvers)}"
            )
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.damping = float(damping)
        self.qp_solver = qp_solver
        self._last_step: dict[str, np.ndarray] = {}
        self._last_active: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def reset(self) -> None:
        self._last_step.clear()
        self._last_active.clear()

    @staticmethod
    def _kkt_guess(
        P: np.ndarray, q: np.ndarray, lb: np.ndarray, ub: np.ndarray, at_lo: np.ndarray, at_hi: np.ndarray
    ) -> np.ndarray | None:
        """The box QP's solution if the guessed active set (at_lo, at_hi masks) is the right one.

        With the active coordinates fixed at their bounds, the free ones solve P_FF d_F = −(q + P d)_F;
        the guess is right exactly when d_F lies inside its bounds and the multipliers g = P d + q have
        the KKT signs (g ≥ 0 at a lower bound, g ≤ 0 at an upper one). Otherwise None.
        """
        fixed = at_lo | at_hi
        try:
            if not fixed.any():  # no active bound: the unconstrained minimiser
                d = np.linalg.solve(P, -q)
                return d if (d >= lb - 1e-12).all() and (d <= ub + 1e-12).all() else None
            d = lb * at_lo + ub * at_hi
            F = np.flatnonzero(~fixed)
            if len(F):
                d[F] = np.linalg.solve(P[F][:, F], -(q[F] + P[F] @ d))
        except np.linalg.LinAlgError:
            return None
        if (d < lb - 1e-12).any() or (d > ub + 1e-12).any():
            return None
        g = P @ d + q
        if (g[at_lo] < -1e-9).any() or (g[at_hi] > 1e-9).any():
            return None
        return d

    def _qp(
        self,
        JtJ: np.ndarray,
        Jtr: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        lam: float,
        init: np.ndarray | None,
        key: str = "",
    ) -> np.ndarray | None:
        P = JtJ + lam * np.eye(len(Jtr))
        # The box QP's solution can be verified cheaply for a guessed active set (KKT): first the
        # active set of this problem stream's last step, then none. The QP solver runs only when both
        # guesses fail, and its active set becomes the next guess.
        none = np.zeros(len(Jtr), dtype=bool)
        guesses = [(none, none)]
        if key in self._last_active and len(self._last_active[key][0]) == len(Jtr):
            guesses.insert(0, self._last_active[key])
        for at_lo, at_hi in guesses:
            d = self._kkt_guess(P, Jtr, lb, ub, at_lo, at_hi)
            if d is not None:
                self._last_active[key] = (at_lo, at_hi)
                return d
        kw: dict[str, Any] = {}
        if init is not None and self.qp_solver in _WARM:
            kw["initvals"] = init
        if self.qp_solver in _SPARSE:  # these take sparse matrices (a dense one is converted)
            P = scipy.sparse.csc_matrix(P)
        prob = qpsolvers.Problem(P, Jtr, lb=lb, ub=ub)
        sol = qpsolvers.solve_problem(prob, solver=self.qp_solver, **kw)
        if not sol.found or sol.x is None or not np.all(np.isfinite(sol.x)):
            return None
        d = clip_box(np.asarray(sol.x), lb, ub)
        self._last_active[key] = (d <= lb + 1e-9, d >= ub - 1e-9)
        return d

    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        if problem.residual_jacobian is None:
            raise SolverError("gn_qp needs a problem with residual_jacobian")
        x = clip_box(np.asarray(problem.x0, dtype=float).copy(), problem.lower, problem.upper)
        step_max = np.broadcast_to(np.asarray(problem.step_max, dtype=float), x.shape)
        r, J = problem.residual_jacobian(x)
        cost = float(r @ r)
        lam = self.damping
        it = 0
        status = SolveStatus.MAX_ITER
        for it in range(1, self.max_iter + 1):  # noqa: B007
            lb = np.maximum(problem.lower - x, -step_max)
            ub = np.minimum(problem.upper - x, step_max)
            JtJ = J.T @ J
            Jtr = J.T @ r
            accepted = tiny = False
            for _ in range(4):
                d = self._qp(JtJ, Jtr, lb, ub, lam, self._last_step.get(problem.key), problem.key)
                if d is None:
                    lam = max(10.0 * lam, 1e-4)
                    continue
                x_new = x + d
                r_new, J_new = problem.residual_jacobian(x_new)
                c_new = float(r_new @ r_new)
                if np.isfinite(c_new) and c_new <= cost:
                    accepted = True
                    break
                if np.max(np.abs(d)) < self.tol:  # a step this small and no decrease: at the minimum
                    tiny = True
                    break
                lam = max(10.0 * lam, 1e-4)
            if not accepted:
                status = SolveStatus.CONVERGED if tiny else SolveStatus.STALLED
                break
            decrease = cost - c_new
            x, r, J, cost = x_new, r_new, J_new, c_new
            self._last_step[problem.key] = d
            lam = max(lam * 0.3, self.damping)
            if np.max(np.abs(d)) < self.tol or decrease <= self.tol * max(cost, 1e-12):
                status = SolveStatus.CONVERGED
                break
        return SolveResult(x=x, cost=cost, iterations=it, status=status)
