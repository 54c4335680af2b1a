"""gn_qp's two ways of evaluating residuals and Jacobians (compiled CasADi forms, numpy) and its box
QP (active-set guesses verified by KKT, qpsolvers otherwise)."""

from __future__ import annotations

import numpy as np
import pytest
from _helpers import random_q, twist_problem

from dextwist.errors import ConfigError, SolverError
from dextwist.objectives import VectorObjective
from dextwist.objectives.base import Objective, build_problem
from dextwist.solvers import LeastSquaresProblem, make_solver
from dextwist.solvers.box_qp import ActiveSet, BoxQP, kkt_solution


def _vector_problem(hand, rng):
    pairs = (("thumb", "index"), ("thumb", "middle"), ("index", "middle"))
    obj = VectorObjective(hand, hand.desc.vector_fingers, pinch_pairs=pairs)
    q_t = random_q(hand, rng, 0.2)
    V = obj.vectors(q_t) + rng.normal(scale=0.01, size=(len(obj.roles), 3))
    obj.set_target(V, q_t, obj.pair_vectors(V), 20.0)
    return build_problem(obj, random_q(hand, rng, 0.3), hand.q_lower, hand.q_upper, 0.05, "test_vector")


def _twist_problem(hand, rng):
    return twist_problem(hand, rng, 0.2, 0.05, "test_twist")


@pytest.mark.parametrize("kind", ["vector", "twist"])
def test_compiled_and_numpy_evaluation_reach_the_same_solution(allegro, kind):
    pytest.importorskip("casadi")
    for seed in range(3):
        rng = np.random.default_rng(seed)
        prob = (_vector_problem if kind == "vector" else _twist_problem)(allegro, rng)
        a = make_solver("gn_qp", max_iter=8, evaluate="compiled").solve(prob)
        b = make_solver("gn_qp", max_iter=8, evaluate="numpy").solve(prob)
        assert a.info["compiled"] is True and b.info["compiled"] is False
        assert a.status == b.status and a.iterations == b.iterations
        np.testing.assert_allclose(a.x, b.x, atol=1e-9)
        assert a.cost == pytest.approx(b.cost, rel=1e-9, abs=1e-15)
        assert a.cost < prob.cost(prob.x0)


def test_auto_uses_the_compiled_form_when_there_is_one(allegro):
    pytest.importorskip("casadi")
    prob = _vector_problem(allegro, np.random.default_rng(4))
    assert make_solver("gn_qp").solve(prob).info["compiled"] is True
    bare = LeastSquaresProblem(
        residual=prob.residual, residual_jacobian=prob.residual_jacobian, x0=prob.x0, lower=prob.lower,
        upper=prob.upper, step_max=prob.step_max, key="no_symbolic",
    )  # fmt: skip
    assert make_solver("gn_qp").solve(bare).info["compiled"] is False
    with pytest.raises(SolverError, match="compiled"):
        make_solver("gn_qp", evaluate="compiled").solve(bare)
    with pytest.raises(ConfigError, match=r"option evaluate of solver 'gn_qp' must be one of \['auto'"):
        make_solver("gn_qp", evaluate="fast")

    class Plain(Objective):  # an objective that is not a stack of terms: no symbolic form
        n_var = 2

        def residual(self, x):
            return x - 1.0

        def residual_jacobian(self, x):
            return x - 1.0, np.eye(2)

    plain = build_problem(Plain(), np.zeros(2), -np.ones(2) * 5, np.ones(2) * 5, 1.0, "plain")
    res = make_solver("gn_qp").solve(plain)
    assert res.info["compiled"] is False
    np.testing.assert_allclose(res.x, 1.0, atol=1e-9)


def test_a_start_the_compiled_form_cannot_evaluate_is_solved_with_numpy():
    ca = pytest.importorskip("casadi")
    from dextwist.objectives.symbolic import SymbolicResidual

    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 0)
    r = ca.vertcat(ca.sqrt(x[0]) - 1.0, x[1] - 2.0)  # NaN for x0 < 0 (the numpy form is defined there)
    f = ca.Function("nan_start", [x, p], [r])
    fj = ca.Function("nan_start_jac", [x, p], [r, ca.jacobian(r, x)])
    sym = SymbolicResidual(f, fj, np.zeros(0), "nan_start_test")

    def rj(v):
        s = np.sqrt(max(v[0], 1e-12))
        return np.array([s - 1.0, v[1] - 2.0]), np.array([[0.5 / s, 0.0], [0.0, 1.0]])

    prob = LeastSquaresProblem(
        residual=lambda v: rj(v)[0], residual_jacobian=rj, x0=np.array([-0.5, 0.0]),
        lower=np.array([-1.0, -5.0]), upper=np.array([4.0, 5.0]), step_max=1.0, symbolic=sym,
        key="nan_start",
    )  # fmt: skip
    res = make_solver("gn_qp", max_iter=20).solve(prob)
    assert res.info["compiled"] is False and np.isfinite(res.cost)
    np.testing.assert_allclose(res.x[1], 2.0, atol=1e-6)


def _random_box_qp(rng, n):
    A = rng.normal(size=(n + 3, n))
    P = A.T @ A + 1e-3 * np.eye(n)
    q = rng.normal(size=n) * 3.0
    lb = -rng.uniform(0.05, 1.0, n)
    ub = rng.uniform(0.05, 1.0, n)
    return P, q, lb, ub


def test_box_qp_equals_the_qp_solver_and_calls_it_rarely():
    rng = np.random.default_rng(0)
    box, ref = BoxQP("daqp"), BoxQP("daqp")
    for trial in range(200):
        P, q, lb, ub = _random_box_qp(rng, int(rng.integers(2, 17)))
        d = box.solve(P, q, lb, ub, key=f"k{trial % 3}")
        d_ref = ref._qpsolvers(P, q, lb, ub, None, "ref")
        np.testing.assert_allclose(d, d_ref, atol=1e-7)
        assert (d >= lb - 1e-12).all() and (d <= ub + 1e-12).all()
    assert box.calls == 200 and box.solver_calls < 200


def test_box_qp_of_a_stream_reuses_its_active_set():
    """Slowly changing QPs (a problem stream): the last active set solves nearly all of them."""
    rng = np.random.default_rng(2)
    P, q, lb, ub = _random_box_qp(rng, 12)
    box = BoxQP("daqp")
    for _ in range(50):
        q = q + rng.normal(scale=0.01, size=q.shape)
        d = box.solve(P, q, lb, ub, key="stream")
        np.testing.assert_allclose(d, BoxQP("daqp")._qpsolvers(P, q, lb, ub, None, ""), atol=1e-7)
    assert box.solver_calls <= 5


def test_kkt_solution_refuses_a_wrong_active_set():
    rng = np.random.default_rng(1)
    P, q, lb, ub = _random_box_qp(rng, 6)
    d = BoxQP("daqp")._qpsolvers(P, q, lb, ub, None, "")
    right = ActiveSet.of(d <= lb + 1e-9, d >= ub - 1e-9)
    np.testing.assert_allclose(kkt_solution(P, q, lb, ub, right), d, atol=1e-7)
    free = np.zeros(6, dtype=bool)
    if right.lower or right.upper:  # the unconstrained minimiser leaves the box here
        assert kkt_solution(P, q, lb, ub, ActiveSet.of(free, free)) is None
    flipped = ActiveSet.of(d >= ub - 1e-9, d <= lb + 1e-9)  # every active bound on the wrong side
    if flipped.lower or flipped.upper:
        assert kkt_solution(P, q, lb, ub, flipped) is None


def test_compiled_step_is_the_box_qp_solution_when_it_says_so(allegro):
    """gn_qp's compiled step (one call: ‖r‖², JᵀJ, Jᵀr and the box QP for active-set guesses) against
    the numpy normal equations and the QP solver: the right guess verifies, and whatever verifies is
    the QP's solution (also for wrong guesses)."""
    pytest.importorskip("casadi")
    from dextwist.solvers import casadi_codegen as cg

    rng = np.random.default_rng(5)
    prob = _vector_problem(allegro, rng)
    sym = prob.symbolic()
    fun, _ = cg.compiled_step(sym, "auto", ("-O1",), cg.default_cache_dir())
    st = cg.GaussNewtonStep(fun, sym.n_x, len(sym.params), True)
    st.p[:], st.lo[:], st.hi[:], st.sm[:] = sym.params, prob.lower, prob.upper, prob.step_max
    for trial in range(12):
        x = np.clip(prob.x0 + rng.normal(0.0, 0.05, prob.x0.shape), prob.lower, prob.upper)
        lam = 1e-6 if trial % 2 else 1e-2
        r, J = prob.residual_jacobian(x)
        lb = np.maximum(prob.lower - x, -prob.step_max)
        ub = np.minimum(prob.upper - x, prob.step_max)
        d_ref = BoxQP("daqp")._qpsolvers(J.T @ J + lam * np.eye(sym.n_x), J.T @ r, lb, ub, None, "")
        right = (d_ref <= lb + 1e-9, d_ref >= ub - 1e-9)
        wrong = (rng.random(sym.n_x) < 0.3, rng.random(sym.n_x) < 0.3)
        for guess in (right, wrong):
            st.m_lo[:], st.m_hi[:] = guess
            cost, ok = st(x, lam)
            assert cost == pytest.approx(float(r @ r), rel=1e-10)
            np.testing.assert_allclose(st.JtJ, J.T @ J, atol=1e-9)
            np.testing.assert_allclose(st.Jtr, J.T @ r, atol=1e-9)
            assert ok or guess is wrong
            if ok:
                np.testing.assert_allclose(st.d, d_ref, atol=1e-7)
                np.testing.assert_array_equal(st.at_lo, st.d <= lb + 1e-9)
