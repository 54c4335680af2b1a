"""``gn_qp``: Gauss-Newton / Levenberg-Marquardt with each step a box-constrained QP via qpsolvers.

Step d minimises ½‖J d + r‖² + ½ λ‖d‖² subject to max(lower − x, −step_max) ≤ d ≤
min(upper − x, step_max); it is accepted when it lowers ‖r‖², otherwise λ grows and the step is
retried. Stops after ``max_iter`` iterations or when the step or the relative cost decrease falls
under ``tol``. The QP solver (``qp_solver``) is any name qpsolvers knows: daqp (default), osqp,
proxqp, quadprog, clarabel, ...

Where r and J come from (``evaluate``): with ``"auto"`` (default), through the problem's compiled
CasADi form when CasADi is installed and the problem has a symbolic form (``problem.symbolic``: the
objective's terms' CasADi forms), else the problem's numpy ``residual_jacobian``; ``"compiled"``
insists on the compiled form (a SolverError without CasADi or a symbolic form), ``"numpy"`` never uses
it. The compiled form is one C function of (x, p, λ, bounds, a guessed active set) → (‖r‖², JᵀJ,
Jᵀr, and the step's box QP solved for the guess, none, and the bounds the unconstrained minimiser
crosses, each verified by its KKT conditions), built once per problem structure (the problem's
symbolic key) and cached in the process and on disk (:mod:`dextwist.solvers.casadi_graphs`,
:mod:`~dextwist.solvers.casadi_codegen`); a frame only sets its parameters p. So one call per trial
evaluates the new point and proposes its next step. When no guess verifies, the QP is solved in
Python (:class:`dextwist.solvers.box_qp.BoxQP`: the same guesses, then qpsolvers); the numpy form
always takes that path. The QP is strictly convex, so both give its solution (to rounding). A start
where the compiled residual is not finite (a degenerate tripod, say) is solved with the numpy form,
which defines the residual there.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
import qpsolvers

from dextwist.errors import SolverError
from dextwist.solvers import casadi_codegen as codegen  # (imports CasADi only when it is installed)
from dextwist.solvers.base import LeastSquaresProblem, Solver, SolveResult, SolveStatus, clip_box
from dextwist.solvers.box_qp import BoxQP

EVALUATE = ("auto", "compiled", "numpy")


class _NumpyStep:
    """(‖r(x)‖², JᵀJ, Jᵀr) at x from a problem's numpy ``residual_jacobian``; it proposes no step (the
    interface of :class:`dextwist.solvers.casadi_codegen.GaussNewtonStep`)."""

    compiled = proposes = False

    def __init__(self, residual_jacobian) -> None:
        self._rj = residual_jacobian
        self.JtJ = self.Jtr = None

    def __call__(self, x: np.ndarray, lam: float) -> tuple[float, bool]:
        r, J = self._rj(x)
        self.JtJ, self.Jtr = J.T @ J, J.T @ r
        return float(r @ r), False

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """JᵀJ and Jᵀr of the last call."""
        return self.JtJ, self.Jtr


class GaussNewtonQPSolver(Solver):
    """Options: max_iter (3), tol (1e-6), damping λ (1e-6), qp_solver ("daqp"), evaluate ("auto":
    see the module docstring)."""

    name: ClassVar[str] = "gn_qp"
    needs_jacobian: ClassVar[bool] = True
    option_ranges: ClassVar[dict] = {"max_iter": (1, None), "tol": (0.0, None), "damping": (0.0, None)}
    option_choices: ClassVar[dict] = {"qp_solver": lambda: qpsolvers.available_solvers, "evaluate": EVALUATE}

    def __init__(
        self,
        max_iter: int = 3,
        tol: float = 1e-6,
        damping: float = 1e-6,
        qp_solver: str = "daqp",
        evaluate: str = "auto",
        **options: Any,
    ) -> None:
        super().__init__(**options)
        if evaluate not in EVALUATE:
            raise SolverError(f"gn_qp option evaluate must be one of {list(EVALUATE)}, not {evaluate!r}")
        if qp_solver not in qpsolvers.available_solvers:
            raise SolverError(
                f"QP solver {qp_solver!r} is not installed; available: {sorted(qpsolvers.available_solvers)}"
            )
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.damping = float(damping)
        self.qp_solver = qp_solver
        self.evaluate = evaluate
        self._last_step: dict[str, np.ndarray] = {}
        self.box_qp = BoxQP(qp_solver)
        self._compiled: dict[str, Any] = {}  # symbolic key → GaussNewtonStep
        self._active: dict[str, tuple[np.ndarray, np.ndarray]] = {}  # key → the last step's active set
        self._eye: dict[int, np.ndarray] = {}
        self.compiled: bool | None = None  # whether the last solve evaluated through compiled code

    def reset(self) -> None:
        self._last_step.clear()
        self._active.clear()
        self.box_qp.reset()

    def _evaluator(self, problem: LeastSquaresProblem) -> Any:
        """The evaluator of (‖r‖², JᵀJ, Jᵀr) for this problem: compiled or numpy (``evaluate``)."""
        if self.evaluate != "numpy" and problem.symbolic is not None:
            ev = self._compiled_step(problem)
            if ev is not None:
                return ev
        if self.evaluate == "compiled":
            raise SolverError("gn_qp evaluate='compiled' needs CasADi and a problem with a symbolic form")
        if problem.residual_jacobian is None:
            raise SolverError("gn_qp needs a problem with residual_jacobian")
        return _NumpyStep(problem.residual_jacobian)

    def _compiled_step(self, problem: LeastSquaresProblem) -> Any:
        """The compiled step of this problem's structure with its parameters and bounds set, or None
        without CasADi."""
        if codegen.ca is None:
            if self.evaluate == "compiled":
                raise SolverError("gn_qp evaluate='compiled' needs CasADi: pip install 'dextwist[casadi]'")
            return None
        try:
            sym = problem.symbolic() if callable(problem.symbolic) else problem.symbolic
        except TypeError:  # an objective without a symbolic form (not a stack of terms)
            if self.evaluate == "compiled":
                raise
            return None
        ev = self._compiled.get(sym.key)
        if ev is None:
            fun, compiled = codegen.compiled_step(sym, "auto", ("-O1",), codegen.default_cache_dir())
            ev = self._compiled[sym.key] = codegen.GaussNewtonStep(fun, sym.n_x, len(sym.params), compiled)
        ev.p[:] = sym.params
        ev.lo[:] = problem.lower
        ev.hi[:] = problem.upper
        ev.sm[:] = problem.step_max
        last = self._active.get(problem.key)
        if last is not None and len(last[0]) == sym.n_x:
            ev.m_lo[:], ev.m_hi[:] = last
        else:
            ev.m_lo[:] = ev.m_hi[:] = 0.0
        return ev

    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        x = clip_box(np.asarray(problem.x0, dtype=float).copy(), problem.lower, problem.upper)
        ev = self._evaluator(problem)
        lam = self.damping
        cost, ok = ev(x, lam)
        if ev.compiled and not math.isfinite(cost):  # the numpy form defines the residual there
            ev = _NumpyStep(problem.residual_jacobian)
            cost, ok = ev(x, lam)
        self.compiled = ev.compiled
        JtJ, Jtr = ev.take()
        step = self._proposal(ev) if ok else None
        step_max = problem.step_max  # a scalar broadcasts; an array must be (n,)
        step_max = float(step_max) if np.ndim(step_max) == 0 else np.asarray(step_max, dtype=float)
        n = len(x)
        eye = self._eye.get(n)
        if eye is None:
            eye = self._eye[n] = np.eye(n)
        key = problem.key
        masks = None
        it = 0
        status = SolveStatus.MAX_ITER
        for it in range(1, self.max_iter + 1):  # noqa: B007
            accepted = tiny = False
            for _ in range(4):
                if step is None:  # the box QP in Python: guesses, then qpsolvers
                    lb = np.maximum(problem.lower - x, -step_max)
                    ub = np.minimum(problem.upper - x, step_max)
                    d = self.box_qp.solve(JtJ + lam * eye, Jtr, lb, ub, self._last_step.get(key), key)
                    if d is None:
                        lam = max(10.0 * lam, 1e-4)
                        continue
                    if ev.proposes:  # its active set: the compiled step's next guess
                        masks = (d <= lb + 1e-9).astype(float), (d >= ub - 1e-9).astype(float)
                else:  # the compiled step's verified solution
                    d, masks = step
                if ev.proposes:
                    ev.m_lo[:], ev.m_hi[:] = masks
                x_new = x + d
                lam_next = max(lam * 0.3, self.damping)  # λ if this step is accepted
                c_new, ok = ev(x_new, lam_next)
                if math.isfinite(c_new) and c_new <= cost:
                    accepted = True
                    break
                if abs(d).max() < self.tol:  # a step this small and no decrease: at the minimum
                    tiny = True
                    break
                lam = max(10.0 * lam, 1e-4)
                step = None
                if ev.proposes:  # the step at x for the larger λ (and x's JᵀJ, Jᵀr back)
                    _, ok = ev(x, lam)
                    JtJ, Jtr = ev.take()
                    step = self._proposal(ev) if ok else None
            if not accepted:
                status = SolveStatus.CONVERGED if tiny else SolveStatus.STALLED
                break
            decrease = cost - c_new
            x, cost, lam = x_new, c_new, lam_next
            JtJ, Jtr = ev.take()
            step = self._proposal(ev) if ok else None
            self._last_step[key] = d
            if ev.proposes:
                self._active[key] = masks
            if abs(d).max() < self.tol or decrease <= self.tol * max(cost, 1e-12):
                status = SolveStatus.CONVERGED
                break
        return SolveResult(x=x, cost=cost, iterations=it, status=status, info={"compiled": self.compiled})

    @staticmethod
    def _proposal(ev: Any) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """The compiled step's verified d and its active set (copies)."""
        return ev.d.copy(), (ev.at_lo.copy(), ev.at_hi.copy())
