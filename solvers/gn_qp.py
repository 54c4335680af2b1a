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
it. The compiled form is one C function (x, p) → (‖r‖², JᵀJ, Jᵀr), built once per problem structure
(the problem's symbolic key) and cached in the process and on disk
(:mod:`dextwist.solvers.casadi_codegen`); a frame only sets its parameters p. A start where the
compiled residual is not finite (a degenerate tripod, say) is solved with the numpy form, which
defines the residual there. The QPs are the same either way.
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


class _NumpyNormal:
    """(‖r(x)‖², JᵀJ, Jᵀr) at x from a problem's numpy ``residual_jacobian`` (the interface of
    :class:`dextwist.solvers.casadi_codegen.NormalEquations`)."""

    compiled = False

    def __init__(self, residual_jacobian) -> None:
        self._rj = residual_jacobian
        self.JtJ = self.Jtr = None

    def __call__(self, x: np.ndarray) -> float:
        r, J = self._rj(x)
        self.JtJ, self.Jtr = J.T @ J, J.T @ r
        return float(r @ r)

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """JᵀJ and Jᵀr of the last call."""
        return self.JtJ, self.Jtr


class GaussNewtonQPSolver(Solver):
    """Options: max_iter (3), tol (1e-6), damping λ (1e-6), qp_solver ("daqp"), evaluate ("auto":
    see the module docstring)."""

    name: ClassVar[str] = "gn_qp"
    needs_jacobian: ClassVar[bool] = True
    option_ranges: ClassVar[dict] = {"max_iter": (1, None), "tol": (0.0, None), "damping": (0.0, None)}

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
        self._compiled: dict[str, Any] = {}  # symbolic key → NormalEquations
        self._eye: dict[int, np.ndarray] = {}
        self.compiled: bool | None = None  # whether the last solve evaluated through compiled code

    def reset(self) -> None:
        self._last_step.clear()
        self.box_qp.reset()

    def _normal(self, problem: LeastSquaresProblem) -> Any:
        """The evaluator of (‖r‖², JᵀJ, Jᵀr) for this problem: compiled or numpy (``evaluate``)."""
        if self.evaluate != "numpy" and problem.symbolic is not None:
            ev = self._compiled_normal(problem)
            if ev is not None:
                return ev
        if self.evaluate == "compiled":
            raise SolverError("gn_qp evaluate='compiled' needs CasADi and a problem with a symbolic form")
        if problem.residual_jacobian is None:
            raise SolverError("gn_qp needs a problem with residual_jacobian")
        return _NumpyNormal(problem.residual_jacobian)

    def _compiled_normal(self, problem: LeastSquaresProblem) -> Any:
        """The compiled evaluator of this problem's structure with its parameters set, or None
        without CasADi."""
        if codegen.ca is None:
            if self.evaluate == "compiled":
                raise SolverError("gn_qp evaluate='compiled' needs CasADi: pip install 'dextwist[casadi]'")
            return None
        sym = problem.symbolic() if callable(problem.symbolic) else problem.symbolic
        ev = self._compiled.get(sym.key)
        if ev is None:
            _, _, fn, compiled = codegen.compiled_pieces(sym, "auto", ("-O1",), codegen.default_cache_dir())
            ev = self._compiled[sym.key] = codegen.NormalEquations(fn, sym.n_x, len(sym.params), compiled)
        ev.p[:] = sym.params
        return ev

    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        x = clip_box(np.asarray(problem.x0, dtype=float).copy(), problem.lower, problem.upper)
        normal = self._normal(problem)
        cost = normal(x)
        if normal.compiled and not math.isfinite(cost):  # the numpy form defines the residual there
            normal = _NumpyNormal(problem.residual_jacobian)
            cost = normal(x)
        self.compiled = normal.compiled
        JtJ, Jtr = normal.take()
        step_max = problem.step_max  # a scalar broadcasts; an array must be (n,)
        step_max = float(step_max) if np.ndim(step_max) == 0 else np.asarray(step_max, dtype=float)
        lam = self.damping
        n = len(x)
        eye = self._eye.get(n)
        if eye is None:
            eye = self._eye[n] = np.eye(n)
        it = 0
        status = SolveStatus.MAX_ITER
        for it in range(1, self.max_iter + 1):  # noqa: B007
            lb = np.maximum(problem.lower - x, -step_max)
            ub = np.minimum(problem.upper - x, step_max)
            accepted = tiny = False
            for _ in range(4):
                P = JtJ + lam * eye
                d = self.box_qp.solve(P, Jtr, lb, ub, self._last_step.get(problem.key), problem.key)
                if d is None:
                    lam = max(10.0 * lam, 1e-4)
                    continue
                x_new = x + d
                c_new = normal(x_new)
                if math.isfinite(c_new) and c_new <= cost:
                    accepted = True
                    break
                if abs(d).max() < self.tol:  # a step this small and no decrease: at the minimum
                    tiny = True
                    break
                lam = max(10.0 * lam, 1e-4)
            if not accepted:
                status = SolveStatus.CONVERGED if tiny else SolveStatus.STALLED
                break
            decrease = cost - c_new
            x, cost = x_new, c_new
            JtJ, Jtr = normal.take()
            self._last_step[problem.key] = d
            lam = max(lam * 0.3, self.damping)
            if abs(d).max() < self.tol or decrease <= self.tol * max(cost, 1e-12):
                status = SolveStatus.CONVERGED
                break
        return SolveResult(x=x, cost=cost, iterations=it, status=status, info={"compiled": self.compiled})
