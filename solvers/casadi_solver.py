"""``casadi``: bounded least squares with exact derivatives from CasADi (design §4).

The backend calls ``problem.symbolic()`` (a :class:`dextwist.objectives.symbolic.SymbolicResidual`:
casadi Functions (x, p) → r and (x, p) → (r, J), the current parameters p and a structure key) and
solves minimise ‖r(x)‖² subject to lower ≤ x ≤ upper. Two modes:

- ``mode="gn"`` (default): the Gauss-Newton / Levenberg-Marquardt loop of ``gn_qp`` — step d minimises
  ½‖J d + r‖² + ½ λ‖d‖² within max(lower − x, −step_max) ≤ d ≤ min(upper − x, step_max), accepted when
  it lowers ‖r‖², else λ grows and the step is retried — with r and J exact (AD). One trial (J at x,
  the box QP, r at x + d) is a single CasADi Function call: an MX graph over the residual and Jacobian
  Functions and a CasADi ``conic`` QP plugin (``qp_solver="daqp"``). With ``qp_interface="qpsolvers"``
  the QP goes through qpsolvers instead (any solver it knows), as in ``gn_qp``.
  By default (``codegen="auto"``) the residual and Jacobian are compiled: C code from CasADi's code
  generator, built with the C compiler (``$CC`` or ``cc``, flags ``cflags``) into a shared library
  cached on disk under a hash of the code (``cache_dir``, default ``$DEXTWIST_CACHE_DIR/casadi`` or
  ``~/.cache/dextwist/casadi``), loaded with ``casadi.external``; without a compiler the SX virtual
  machine is used (``codegen=False`` forces that, ``True`` makes a failed build an error). Every
  Function is called through ``Function.buffer()`` on preallocated numpy arrays: CasADi's ordinary
  Python call converts each argument for ~45 µs on the reference machine, more than the whole trial.
- ``mode="nlpsol"``: the problem handed to ``casadi.nlpsol`` (``nlp_solver="sqpmethod"`` with the QP
  plugin, or ``"ipopt"``), built once per structure; ``max_iter`` caps the NLP iterations and
  ``step_max`` becomes a trust box x0 ± max_iter·step_max (the reach of max_iter clipped steps).

Options: mode ("gn"), max_iter (3), tol (1e-6), damping λ (1e-6), qp_solver ("daqp"), qp_interface
("conic" or "qpsolvers"; default conic when CasADi has the plugin), codegen ("auto"), cache_dir,
cflags (("-O1",)), nlp_solver ("sqpmethod"), nlp_options (dict merged into the nlpsol options),
compile_loop (True: generate the whole loop as C when the QP plugin can be linked in).
The first solve of a structure builds the graphs (~0.1 s) and, once per machine, compiles them
(~1–2 s); later processes load the cached library. Measured per-call times: docs/solvers_casadi.md.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from dextwist.errors import SolverError

from .base import LeastSquaresProblem, Solver, SolveResult, clip_box  # dextwist.solvers.base
from .casadi_codegen import (
    _JAC_CACHE,  # noqa: F401 - the pieces' cache (tests clear it)
    Buffered,
    ResidualEvaluator,
    _dense_pieces,
    compile_functions,
    compiled_pieces,
    default_cache_dir,
    qp_link_arguments,
)
from .casadi_graphs import AT_MINIMUM, STALLED, STATUS, loop_function, qp_options, trial_function

try:  # optional dependency (extra "casadi")
    import casadi as ca
except ModuleNotFoundError:  # pragma: no cover - exercised only without casadi
    ca = None

__all__ = ["CasadiSolver", "compile_functions", "default_cache_dir", "qp_link_arguments"]
MODES = ("gn", "nlpsol")
_NLP_SOLVERS = ("sqpmethod", "ipopt")

# shared by all instances, keyed by structure key and build options (the pieces' cache, _JAC_CACHE,
# is casadi_codegen's):
_LOOP_CACHE: dict[tuple, tuple[Any, Any]] = {}  # → (Gauss-Newton loop Function, how it is compiled)
# nlpsol instances: (structure key, solver, options repr) → Function
_NLP_CACHE: dict[tuple, Any] = {}
_SYMBOLIC_TYPES: set[type] = set()  # types of symbolic forms that have every attribute needed


class _Loop:
    """The whole Gauss-Newton loop as one buffered call: (x0, p, lower, upper, step_max) →
    (x, ‖r(x)‖², iterations, status code) (see :func:`loop_function`)."""

    def __init__(self, fun: Any, n: int, n_p: int) -> None:
        self.x, self.p, self.lo, self.hi, self.sm = (
            np.zeros(n),
            np.zeros(n_p),
            np.zeros(n),
            np.zeros(n),
            np.zeros(n),
        )
        self.x_opt, self.cost, self.iters, self.status = np.zeros(n), np.zeros(1), np.zeros(1), np.zeros(1)
        self.compiled = self.whole = False
        self._call = Buffered(
            fun,
            {"x": self.x, "p": self.p, "lo": self.lo, "hi": self.hi, "sm": self.sm},
            {"x_opt": self.x_opt, "cost": self.cost, "iters": self.iters, "status": self.status},
        )

    def __call__(self) -> None:
        self._call()


class CasadiSolver(Solver):
    """Exact-derivative backend over a problem's symbolic form (options: see the module docstring)."""

    name: ClassVar[str] = "casadi"
    needs_symbolic: ClassVar[bool] = True
    option_ranges: ClassVar[dict] = {"max_iter": (1, None), "tol": (0.0, None), "damping": (0.0, None)}
    option_choices: ClassVar[dict] = {"mode": MODES, "nlp_solver": _NLP_SOLVERS}

    def __init__(
        self,
        mode: str = "gn",
        max_iter: int = 3,
        tol: float = 1e-6,
        damping: float = 1e-6,
        qp_solver: str = "daqp",
        qp_interface: str | None = None,
        codegen: bool | str = "auto",
        cache_dir: str | os.PathLike | None = None,
        cflags: Sequence[str] = ("-O1",),
        nlp_solver: str = "sqpmethod",
        nlp_options: dict[str, Any] | None = None,
        compile_loop: bool = True,
        **options: Any,
    ) -> None:
        super().__init__(**options)
        if ca is None:
            raise SolverError("the casadi solver needs CasADi: pip install 'dextwist[casadi]' (casadi>=3.6)")
        if mode not in MODES:
            raise SolverError(f"casadi solver mode {mode!r} is unknown; modes: {list(MODES)}")
        if codegen not in (True, False, "auto"):
            raise SolverError(f"codegen must be True, False or 'auto', not {codegen!r}")
        if mode == "nlpsol" and nlp_solver not in _NLP_SOLVERS:
            raise SolverError(f"nlp_solver {nlp_solver!r} is not supported; use one of {list(_NLP_SOLVERS)}")
        self.mode = mode
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.damping = float(damping)
        self.qp_solver = qp_solver
        self.codegen = codegen
        self.cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
        self.cflags = tuple(cflags)
        self.nlp_solver = nlp_solver
        self.nlp_options = dict(nlp_options or {})
        self.compile_loop = bool(compile_loop)
        if qp_interface is None:
            qp_interface = "conic" if ca.has_conic(qp_solver) else "qpsolvers"
        if qp_interface == "conic":
            if not ca.has_conic(qp_solver):
                raise SolverError(f"CasADi has no conic (QP) plugin {qp_solver!r}")
        elif qp_interface == "qpsolvers":
            from .gn_qp import GaussNewtonQPSolver  # the same loop, over the compiled evaluator

            self._gn_qp = GaussNewtonQPSolver(
                max_iter=max_iter, tol=tol, damping=damping, qp_solver=qp_solver
            )
        else:
            raise SolverError(f"qp_interface must be 'conic' or 'qpsolvers', not {qp_interface!r}")
        self.qp_interface = qp_interface
        self._loops: dict[str, _Loop] = {}
        self._evals: dict[str, ResidualEvaluator] = {}
        self._last_step: dict[str, np.ndarray] = {}
        self.compiled: bool | None = None  # whether the last structure solved used compiled code
        self.loop_compiled: bool | None = None  # ... for the whole loop, QP solver included

    def reset(self) -> None:
        self._last_step.clear()
        if self.qp_interface == "qpsolvers":
            self._gn_qp.reset()

    # ---- building blocks -----------------------------------------------------------------------
    @staticmethod
    def _symbolic(problem: LeastSquaresProblem) -> Any:
        sym = problem.symbolic
        if sym is None:
            raise SolverError("the casadi solver needs a problem with a symbolic form (problem.symbolic)")
        if callable(sym):
            sym = sym()
        if type(sym) not in _SYMBOLIC_TYPES:  # checked once per type
            for attr in ("function", "jacobian", "params", "key"):
                if not hasattr(sym, attr):
                    raise SolverError(f"problem.symbolic gave {type(sym).__name__}, not a SymbolicResidual")
            if not isinstance(sym, type):  # a class passed as the form is checked every time
                _SYMBOLIC_TYPES.add(type(sym))
        return sym

    def _functions(self, sym: Any) -> tuple[Any, Any, Any, bool]:
        """Residual, Jacobian and normal-equation Functions (dense outputs) for this structure,
        compiled if possible."""
        return compiled_pieces(sym, self.codegen, self.cflags, self.cache_dir)

    def _loop(self, sym: Any) -> _Loop:
        lp = self._loops.get(sym.key)
        if lp is None:
            fun, compiled = self._loop_function(sym)
            lp = _Loop(fun, sym.n_x, len(sym.params))
            lp.compiled, lp.whole = bool(compiled), compiled == "loop"
            self._loops[sym.key] = lp
        self.compiled, self.loop_compiled = lp.compiled, lp.whole
        return lp

    def _loop_function(self, sym: Any) -> tuple[Any, Any]:
        """The loop Function of this structure and whether it runs compiled ("loop": all of it, the QP
        solver included; True: its residual and normal equations; False: the SX virtual machine)."""
        n, n_p = sym.n_x, len(sym.params)
        opts = (self.codegen, self.cflags, str(self.cache_dir), self.qp_solver, self.compile_loop)
        lk = (sym.key, *opts, self.max_iter, self.tol, self.damping)
        hit = _LOOP_CACHE.get(lk)
        if hit is not None:
            return hit

        def loop(fr: Any, fn: Any) -> Any:
            trial = trial_function(fr, fn, n, n_p, self.qp_solver)
            return loop_function(trial, n, n_p, self.max_iter, self.tol, self.damping)

        link = qp_link_arguments(self.qp_solver) if self.codegen and self.compile_loop else None
        if link is not None:  # the whole loop as C: no virtual machine between its nodes
            fr, _, fn = _dense_pieces(sym)
            try:
                (fun,) = compile_functions([loop(fr, fn)], self.cache_dir, self.cflags, link)
                _LOOP_CACHE[lk] = hit = (fun, "loop")
                return hit
            except (SolverError, OSError, RuntimeError) as exc:
                if self.codegen is True:
                    raise SolverError(f"casadi code generation of the loop failed: {exc}") from exc
        fr, _, fn, compiled = self._functions(sym)
        _LOOP_CACHE[lk] = hit = (loop(fr, fn), compiled)
        return hit

    def _evaluator(self, sym: Any) -> ResidualEvaluator:
        ev = self._evals.get(sym.key)
        if ev is None:
            _, fj, _, compiled = self._functions(sym)
            ev = ResidualEvaluator(fj, sym.n_x, sym.n_r, len(sym.params))
            ev.compiled = compiled
            self._evals[sym.key] = ev
        self.compiled = ev.compiled
        return ev

    # ---- solve ---------------------------------------------------------------------------------
    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        sym = self._symbolic(problem)
        if self.mode == "gn" and self.qp_interface == "conic":
            return self._solve_gn_fused(problem, sym)
        x0 = clip_box(np.asarray(problem.x0, dtype=float).copy(), problem.lower, problem.upper)
        if sym.n_x != len(x0):
            raise SolverError(f"the symbolic form has {sym.n_x} variables, the problem {len(x0)}")
        if self.mode == "nlpsol":
            return self._solve_nlp(problem, sym, x0)
        return self._solve_gn_qpsolvers(problem, sym, x0)

    def _nonfinite(self, problem: LeastSquaresProblem, x: np.ndarray) -> SolveResult:
        return SolveResult(
            x=x,
            cost=problem.cost(x),
            iterations=0,
            status="nonfinite",
            info={"mode": self.mode, "compiled": self.compiled},
        )

    def _solve_gn_fused(self, problem: LeastSquaresProblem, sym: Any) -> SolveResult:
        """The whole loop in one call of the loop Function (the hot path: few numpy calls)."""
        lp = self._loops.get(sym.key) or self._loop(sym)
        x0 = problem.x0
        if getattr(x0, "shape", None) != lp.x.shape and np.shape(x0) != lp.x.shape:
            raise SolverError(f"the symbolic form has {sym.n_x} variables, the problem {np.size(problem.x0)}")
        lp.x[:] = x0  # the loop clips it into the bounds, and its result too
        lp.p[:] = sym.params
        lp.lo[:] = problem.lower
        lp.hi[:] = problem.upper
        lp.sm[:] = problem.step_max
        lp()
        self.compiled, self.loop_compiled = lp.compiled, lp.whole
        code = int(lp.status[0])
        status = STATUS.get(code)
        if status is None or status == "nonfinite":
            return self._nonfinite(problem, clip_box(lp.x.copy(), problem.lower, problem.upper))
        return SolveResult(
            x=lp.x_opt.copy(),
            cost=float(lp.cost[0]),
            iterations=int(lp.iters[0]) + (code in (STALLED, AT_MINIMUM)),
            status=status,
            info={"mode": "gn", "qp": self.qp_solver, "compiled": lp.compiled, "loop_compiled": lp.whole},
        )

    def _solve_gn_qpsolvers(self, problem: LeastSquaresProblem, sym: Any, x: np.ndarray) -> SolveResult:
        """The Gauss-Newton loop of ``gn_qp`` (qpsolvers box QPs) over the compiled residual/Jacobian."""
        import dataclasses

        ev = self._evaluator(sym)
        ev.p[:] = sym.params
        r, _ = ev(x)
        if not np.isfinite(float(r @ r)):
            return self._nonfinite(problem, x)
        res = self._gn_qp.solve(dataclasses.replace(problem, residual_jacobian=ev, x0=x))
        res.x = clip_box(res.x, problem.lower, problem.upper)
        res.info.update({"mode": "gn", "qp": f"qpsolvers:{self.qp_solver}", "compiled": self.compiled})
        return res

    def _nlp(self, sym: Any) -> Any:
        if self.nlp_solver == "ipopt":
            opts: dict[str, Any] = {
                "print_time": False,
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": self.max_iter,
                "ipopt.tol": self.tol,
            }
        else:
            qpsol = self.qp_solver if ca.has_conic(self.qp_solver) else "qrqp"
            opts = {
                "print_time": False,
                "print_header": False,
                "print_iteration": False,
                "print_status": False,
                "qpsol": qpsol,
                "qpsol_options": qp_options(qpsol),
                "max_iter": self.max_iter,
                "tol_pr": self.tol,
                "tol_du": self.tol,
                "convexify_strategy": "regularize",
                "max_iter_ls": 10,
                "error_on_fail": False,
            }
        opts.update(self.nlp_options)
        ck = (sym.key, self.nlp_solver, repr(sorted(opts.items())))
        nlp = _NLP_CACHE.get(ck)
        if nlp is None:
            x = ca.SX.sym("x", sym.n_x)
            p = ca.SX.sym("p", len(sym.params))
            nlp = ca.nlpsol(
                f"dextwist_{self.nlp_solver}",
                self.nlp_solver,
                {"x": x, "p": p, "f": ca.sumsqr(sym.function(x, p))},
                opts,
            )
            _NLP_CACHE[ck] = nlp
        return nlp

    def _solve_nlp(self, problem: LeastSquaresProblem, sym: Any, x0: np.ndarray) -> SolveResult:
        nlp = self._nlp(sym)
        reach = self.max_iter * np.broadcast_to(np.asarray(problem.step_max, dtype=float), x0.shape)
        lbx = np.maximum(problem.lower, x0 - reach)
        ubx = np.minimum(problem.upper, x0 + reach)
        sol = nlp(x0=x0, p=sym.params, lbx=lbx, ubx=ubx)
        st = nlp.stats()
        x = np.asarray(sol["x"]).ravel()
        detail = str(st.get("return_status", "failed"))
        status = "converged" if st.get("success", False) else "max_iter" if "Maximum" in detail else "failed"
        if not np.isfinite(x).all():
            x, status = x0, "nonfinite"
        x = clip_box(x, problem.lower, problem.upper)
        r = np.asarray(sym.function(x, sym.params)).ravel()
        cost = float(r @ r)
        if not np.isfinite(cost):
            cost = problem.cost(x)
        return SolveResult(
            x=x,
            cost=cost,
            iterations=int(st.get("iter_count", 0)),
            status=status,
            info={"mode": "nlpsol", "solver": self.nlp_solver, "return_status": st.get("return_status")},
        )
