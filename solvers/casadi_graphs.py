"""CasADi graphs of the ``casadi`` backend's Gauss-Newton loop (design §4): one trial, and the whole
loop in one Function.

Both are MX graphs over the (compiled) residual ``fr`` (x, p) → r and Jacobian ``fj`` (x, p) → (r, J)
Functions and a CasADi ``conic`` box-QP plugin. The loop Function runs exactly the iteration of
``gn_qp`` (the same step QP, damping rule, acceptance test and stopping rule) with no Python between
trials: every trial slot is a ``Function.conditional`` that is skipped once the loop is done.
"""

from __future__ import annotations

from typing import Any

try:  # optional dependency (extra "casadi")
    import casadi as ca
except ModuleNotFoundError:  # pragma: no cover - exercised only without casadi
    ca = None

RETRIES = 4  # trials per iteration before the loop stalls (λ grows ×10 after each rejected one)
# status codes of the loop Function
NONFINITE, CONVERGED, STALLED, MAX_ITER, AT_MINIMUM = 1, 2, 3, 4, 5
STATUS = {
    NONFINITE: "nonfinite",
    CONVERGED: "converged",
    STALLED: "stalled",
    MAX_ITER: "max_iter",
    AT_MINIMUM: "converged",  # a rejected step below tol: x is kept
}


def qp_options(plugin: str) -> dict[str, Any]:
    """Quiet options of a conic plugin that reports failure through its result, not an exception."""
    opts: dict[str, Any] = {"error_on_fail": False}
    if plugin == "qrqp":
        opts.update({"print_iter": False, "print_header": False, "print_info": False})
    elif plugin == "osqp":
        opts["osqp"] = {"verbose": False}
    elif plugin == "qpoases":
        opts["printLevel"] = "none"
    return opts


def normal_equations_function(fj: Any) -> Any:
    """(x, p, λ) → (cost ‖r‖², H = JᵀJ + λI, g = Jᵀr) of a Jacobian Function ``fj`` (x, p) → (r, J),
    built in the same symbol type (SX graphs are inlined, so the products can be compiled with them)."""
    S = ca.SX if fj.is_a("SXFunction") else ca.MX
    n, n_p = fj.size1_in(0), fj.size1_in(1)
    x, p, lam = S.sym("x", n), S.sym("p", n_p), S.sym("lam")
    r, J = fj(x, p)
    outs = [ca.dot(r, r), ca.mtimes(J.T, J) + lam * S.eye(n), ca.mtimes(J.T, r)]
    return ca.Function(f"{fj.name()}_normal", [x, p, lam], outs, ["x", "p", "lam"], ["cost", "H", "g"])


def trial_function(fr: Any, fn: Any, n: int, n_p: int, qp_solver: str) -> Any:
    """One trial over the residual ``fr`` (x, p) → r and the normal equations ``fn``
    (:func:`normal_equations_function`): (x, p, λ, lo, hi, sm) → (cost ‖r(x)‖², cost_new ‖r(x + d)‖²,
    d), where d minimises ½‖J d + r‖² + ½ λ‖d‖² within max(lo − x, −sm) ≤ d ≤ min(hi − x, sm)."""
    x, p, lam = ca.MX.sym("x", n), ca.MX.sym("p", n_p), ca.MX.sym("lam")
    lo, hi, sm = ca.MX.sym("lo", n), ca.MX.sym("hi", n), ca.MX.sym("sm", n)
    cost, H, g = fn(x, p, lam)
    lbd = ca.fmax(lo - x, -sm)
    ubd = ca.fmin(hi - x, sm)
    shapes = {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity(0, n)}
    qp = ca.conic(f"box_qp_{qp_solver}_{n}", qp_solver, shapes, qp_options(qp_solver))
    d = ca.fmin(ca.fmax(qp(h=H, g=g, lbx=lbd, ubx=ubd)["x"], lbd), ubd)
    r_new = fr(x + d, p)
    return ca.Function(
        "gn_trial",
        [x, p, lam, lo, hi, sm],
        [cost, ca.dot(r_new, r_new), d],
        ["x", "p", "lam", "lo", "hi", "sm"],
        ["cost", "cost_new", "d"],
    )


def loop_function(trial: Any, n: int, n_p: int, max_iter: int, tol: float, damping: float) -> Any:
    """The Gauss-Newton/LM loop over ``trial`` (:func:`trial_function`): (x, p, lo, hi, sm) →
    (x_opt, cost, iters, status); x is clipped into [lo, hi] first, and so is x_opt.

    State per slot: x, cost, λ, accepted iterations, retries in this iteration, first, done, status.
    A trial is accepted when ‖r(x + d)‖² ≤ ‖r(x)‖² (then λ ← max(0.3 λ, damping)), else λ ←
    max(10 λ, 1e-4) and it is retried, at most :data:`RETRIES` times (then ``stalled``; a rejected
    step with max|d| < tol ends it as ``converged`` at once, x unchanged). The loop is
    ``converged`` when max|d| < tol or the decrease ≤ tol · max(cost, 1e-12), and stops at
    ``max_iter`` accepted steps; a non-finite first cost stops it at once (``nonfinite``, x unchanged).
    After the loop ends, the remaining trial slots cost one skipped dispatch in all.
    """
    sizes = [("x", n), ("cost", 1), ("lam", 1), ("iters", 1), ("retries", 1), ("first", 1), ("done", 1)]
    x, cost, lam, iters, retries, first, done = (ca.MX.sym(s, k) for s, k in sizes)
    status = ca.MX.sym("status")
    p, lo, hi, sm = ca.MX.sym("p", n_p), ca.MX.sym("lo", n), ca.MX.sym("hi", n), ca.MX.sym("sm", n)
    out = trial(x=x, p=p, lam=lam, lo=lo, hi=hi, sm=sm)
    c_x, c_new, d = out["cost"], out["cost_new"], out["d"]
    cost0 = ca.if_else(first, c_x, cost)
    nonfinite = ca.logic_and(first, ca.logic_not(c_x < ca.inf))  # NaN or inf (a cost is ≥ 0)
    accept = c_new <= cost0  # false for NaN (a failed QP, a non-finite residual)
    decrease = cost0 - c_new
    iters1 = iters + accept
    retries1 = ca.if_else(accept, 0, retries + 1)
    d_small = ca.mmax(ca.fabs(d)) < tol
    conv = ca.logic_and(accept, ca.logic_or(d_small, decrease <= tol * ca.fmax(c_new, 1e-12)))
    tiny = ca.logic_and(ca.logic_not(accept), d_small)  # no decrease, at the minimum
    stalled = ca.logic_and(ca.logic_and(ca.logic_not(accept), ca.logic_not(tiny)), retries1 >= RETRIES)
    maxed = ca.logic_and(ca.logic_and(accept, ca.logic_not(conv)), iters1 >= max_iter)
    code = ca.if_else(
        nonfinite,
        NONFINITE,
        ca.if_else(
            conv,
            CONVERGED,
            ca.if_else(tiny, AT_MINIMUM, ca.if_else(stalled, STALLED, ca.if_else(maxed, MAX_ITER, 0))),
        ),
    )
    state = [x, cost, lam, iters, retries, first, done, status]
    ins = [*state, p, lo, hi, sm]
    step = ca.Function(
        "gn_slot",
        ins,
        [
            ca.if_else(accept, x + d, x),
            ca.if_else(accept, c_new, cost0),
            ca.if_else(accept, ca.fmax(0.3 * lam, damping), ca.fmax(10.0 * lam, 1e-4)),
            iters1,
            retries1,
            ca.MX(0),
            code > 0,
            code,
        ],
    )
    skip = ca.Function("gn_skip", ins, state)
    # run_k: a trial from a running state, then, unless that ended the loop, run_{k-1}; nested rather
    # than chained, so that a loop that ends early skips the remaining slots in one dispatch
    run = step
    for k in range(2, RETRIES * max_iter + 1):  # enough trials for every iteration's retries
        s1 = step(*ins)
        rest = ca.Function.conditional(f"gn_rest_{k - 1}", [run], skip)(s1[6], *s1, p, lo, hi, sm)
        run = ca.Function(f"gn_run_{k}", ins, rest)

    x0, p0, lo0, hi0, sm0 = (
        ca.MX.sym(s, k) for s, k in [("x", n), ("p", n_p), ("lo", n), ("hi", n), ("sm", n)]
    )
    x_in = ca.fmin(ca.fmax(x0, lo0), hi0)  # the start and the result inside the bounds
    st = run(
        x_in, ca.MX(0), ca.MX(damping), ca.MX(0), ca.MX(0), ca.MX(1), ca.MX(0), ca.MX(0), p0, lo0, hi0, sm0
    )
    return ca.Function(
        "gn_loop",
        [x0, p0, lo0, hi0, sm0],
        [ca.fmin(ca.fmax(st[0], lo0), hi0), st[1], st[3], st[7]],
        ["x", "p", "lo", "hi", "sm"],
        ["x_opt", "cost", "iters", "status"],
    )


def cholesky_solve(A: Any, b: Any) -> Any:
    """x (n, 1) with A x = b for a symmetric positive definite SX matrix A (n, n): an explicit
    Cholesky factorisation A = L Lᵀ and two triangular solves (backward stable; a non-positive pivot
    gives NaN). About n³/6 multiplications: 2k nodes at n = 16."""
    n = A.size1()
    L: list[list[Any]] = [[None] * n for _ in range(n)]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s = s - L[j][k] * L[j][k]
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t = t - L[i][k] * L[j][k]
            L[i][j] = t / L[j][j]
    y: list[Any] = [None] * n
    for i in range(n):
        t = b[i]
        for k in range(i):
            t = t - L[i][k] * y[k]
        y[i] = t / L[i][i]
    x: list[Any] = [None] * n
    for i in reversed(range(n)):
        t = y[i]
        for k in range(i + 1, n):
            t = t - L[k][i] * x[k]
        x[i] = t / L[i][i]
    return ca.vertcat(*x)


def _kkt_candidate(H: Any, g: Any, lb: Any, ub: Any, m_lo: Any, m_hi: Any) -> tuple[Any, Any]:
    """The box QP's KKT point for the active set m_lo, m_hi (0/1; lower wins) and whether it is one:
    the fixed coordinates at their bounds, the free ones from the reduced normal equations."""
    at_hi = m_hi * (1 - m_lo)
    fixed = m_lo + at_hi
    free = 1 - fixed
    d_fix = m_lo * lb + at_hi * ub
    A = H * ca.mtimes(free, free.T) + ca.diag(fixed)
    d = cholesky_solve(A, free * (-(g + ca.mtimes(H, d_fix))) + d_fix)
    mult = ca.mtimes(H, d) + g
    total = ca.sum1(d) + ca.sum1(mult)
    ok = total == total  # (false for NaN: a failed factorisation or a non-finite residual)
    for c in (
        ca.mmin(d - lb + 1e-12) >= 0,
        ca.mmin(ub + 1e-12 - d) >= 0,
        ca.mmin(m_lo * mult + 1e-9) >= 0,
        ca.mmax(at_hi * mult - 1e-9) <= 0,
    ):
        ok = ca.logic_and(ok, c)
    return d, ok


def gn_step_function(fn: Any) -> Any:
    """``gn_qp``'s evaluation and step at x in one Function, over the normal equations ``fn``
    (:func:`normal_equations_function`):

    (x, p, λ, lo, hi, sm, m_lo, m_hi) → (cost ‖r(x)‖², JtJ, Jtr, d, ok, at_lo, at_hi).

    d solves the step's box QP (½ dᵀ(JᵀJ + λI)d + (Jᵀr)ᵀd within max(lo − x, −sm) ≤ d ≤ min(hi − x,
    sm)) when ``ok`` is 1: it is the first of three active-set guesses whose KKT conditions hold
    (inside the bounds to 1e-12, multipliers of the right sign to 1e-9, finite), the guess m_lo, m_hi
    (0/1 per coordinate), none, and the bounds the unconstrained minimiser crosses (the QP is strictly
    convex, so such a point is its solution). ``ok`` 0: no guess holds, the caller solves the QP.
    at_lo, at_hi: d's own active set (within 1e-9), the next guess.
    """
    n, n_p = fn.size1_in(0), fn.size1_in(1)
    S = ca.SX
    x, p, lam = S.sym("x", n), S.sym("p", n_p), S.sym("lam")
    lo, hi, sm, m_lo, m_hi = (S.sym(s, n) for s in ("lo", "hi", "sm", "m_lo", "m_hi"))
    cost, JtJ, g = fn(x, p, 0.0)
    H = JtJ + lam * S.eye(n)
    lb, ub = ca.fmax(lo - x, -sm), ca.fmin(hi - x, sm)
    d1, ok1 = _kkt_candidate(H, g, lb, ub, m_lo, m_hi)
    zero = S.zeros(n)
    d2, ok2 = _kkt_candidate(H, g, lb, ub, zero, zero)
    d3, ok3 = _kkt_candidate(H, g, lb, ub, d2 < lb, d2 > ub)
    d = ca.if_else(ok1, d1, ca.if_else(ok2, d2, d3))
    ok = ca.logic_or(ok1, ca.logic_or(ok2, ok3))
    return ca.Function(
        "gn_step",
        [x, p, lam, lo, hi, sm, m_lo, m_hi],
        [cost, JtJ, g, d, ok, d <= lb + 1e-9, d >= ub - 1e-9],
        ["x", "p", "lam", "lo", "hi", "sm", "m_lo", "m_hi"],
        ["cost", "JtJ", "Jtr", "d", "ok", "at_lo", "at_hi"],
    )
