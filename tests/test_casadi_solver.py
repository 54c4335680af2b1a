"""The ``casadi`` solver backend against ``gn_qp`` and ``fd`` on bounded least-squares problems.

Run as a script for the per-call timings of docs/solvers_casadi.md:
``python tests/test_casadi_solver.py [robot]``.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

import dextwist.solvers.casadi_solver as mod  # noqa: E402
from dextwist.errors import ConfigError, DegenerateTripodError, SolverError  # noqa: E402
from dextwist.geometry.tripod import TRIPOD_ROLES  # noqa: E402
from dextwist.objectives import TwistObjective, TwistWeights, VectorObjective  # noqa: E402
from dextwist.objectives.base import build_problem  # noqa: E402
from dextwist.objectives.symbolic import SymbolicResidual  # noqa: E402
from dextwist.robot.model import RobotHand  # noqa: E402
from dextwist.solvers import LeastSquaresProblem, available, get_solver_class, make_solver  # noqa: E402

# well-conditioned twist weights for the comparison with plain gradient descent (fd)
FD_WEIGHTS = TwistWeights(w_rot=1.0, w_conn=20.0, w_axis=1.0, w_pos=20.0, w_reg=0.1)


# ------------------------------------------------------------------------------------ problems
def vector_problem(
    hand: RobotHand,
    obj: VectorObjective,
    rng: np.random.Generator,
    box: float | None = None,
    step_max: float = 0.6,
) -> LeastSquaresProblem:
    """Targets from a configuration near a random one, x0 there; ``box`` narrows the bounds around x0."""
    q0 = rng.uniform(hand.q_lower, hand.q_upper)
    qs = hand.clip(q0 + rng.normal(0.0, 0.15, hand.n))
    obj.set_target(obj.vectors(qs) + rng.normal(0.0, 0.005, obj.target.shape), q0)
    lo, hi = hand.q_lower.copy(), hand.q_upper.copy()
    if box is not None:
        lo, hi = np.maximum(lo, q0 - box), np.minimum(hi, q0 + box)
    return build_problem(obj, x0=q0, lower=lo, upper=hi, step_max=step_max, key="vector")


def twist_problem(
    hand: RobotHand,
    obj: TwistObjective,
    rng: np.random.Generator,
    theta: float = 0.4,
    delta_max: float = 0.6,
    step_max: float = 0.25,
) -> LeastSquaresProblem:
    """Latched at a random configuration, a random target twist, δ bounded by limits and delta_max."""
    for _ in range(200):
        q = rng.uniform(hand.q_lower, hand.q_upper)
        try:
            obj.latch(q)
        except DegenerateTripodError:
            continue
        break
    q_nom = hand.clip(q + rng.normal(0.0, 0.03, hand.n))
    obj.set_target(rng.uniform(-theta, theta), q_nom)
    base = q_nom[obj.idx]
    lo = np.maximum(hand.q_lower[obj.idx] - base, -delta_max)
    hi = np.minimum(hand.q_upper[obj.idx] - base, delta_max)
    return build_problem(obj, x0=np.zeros(len(base)), lower=lo, upper=hi, step_max=step_max, key="twist")


@pytest.fixture(scope="module")
def setups():
    out = {}
    for name in ("allegro_right", "leap_right"):
        hand = RobotHand.load(name)
        out[name] = (
            hand,
            VectorObjective(hand, hand.desc.vector_fingers),
            TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES), FD_WEIGHTS),
        )
    return out


def _in_bounds(x: np.ndarray, pr: LeastSquaresProblem) -> bool:
    return bool(np.all(x >= pr.lower) and np.all(x <= pr.upper) and np.all(np.isfinite(x)))


# ------------------------------------------------------------------------------------ registry
def test_registered_by_entry_point():
    assert "casadi" in available()
    cls = get_solver_class("casadi")
    assert cls.name == "casadi" and cls.needs_symbolic
    s = make_solver("casadi", max_iter=5, mode="gn")
    assert s.max_iter == 5 and s.qp_interface == "conic"


def test_bad_options():
    with pytest.raises(
        ConfigError, match=r"option mode of solver 'casadi' must be one of \['gn', 'nlpsol'\]"
    ):
        make_solver("casadi", mode="newton")
    with pytest.raises(SolverError, match="mode"):  # built directly, the constructor still checks
        mod.CasadiSolver(mode="newton")
    with pytest.raises(SolverError, match="conic"):
        make_solver("casadi", qp_solver="nope", qp_interface="conic")
    with pytest.raises(SolverError, match="not installed"):
        make_solver("casadi", qp_solver="nope", qp_interface="qpsolvers")
    with pytest.raises(ConfigError, match="nlp_solver"):
        make_solver("casadi", mode="nlpsol", nlp_solver="snopt")


def test_missing_casadi_is_a_solver_error(monkeypatch):
    monkeypatch.setattr(mod, "ca", None)
    with pytest.raises(SolverError, match="pip install"):
        mod.CasadiSolver()


def test_problem_without_symbolic_form():
    pr = LeastSquaresProblem(residual=lambda x: x, x0=np.zeros(2), lower=-np.ones(2), upper=np.ones(2))
    with pytest.raises(SolverError, match="symbolic"):
        make_solver("casadi", codegen=False).solve(pr)


# ------------------------------------------------------------------------------------ generic problems
def _rosenbrock() -> tuple[SymbolicResidual, LeastSquaresProblem]:
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    r = ca.vertcat(p[0] - x[0], p[1] * (x[1] - x[0] ** 2))
    f = ca.Function("rosen_r", [x, p], [r])
    fj = ca.Function("rosen_rj", [x, p], [r, ca.jacobian(r, x)])
    sym = SymbolicResidual(f, fj, np.array([1.0, 10.0]), "rosenbrock:test")

    def res(z):
        return np.array([1.0 - z[0], 10.0 * (z[1] - z[0] ** 2)])

    def rj(z):
        return res(z), np.array([[-1.0, 0.0], [-20.0 * z[0], 10.0]])

    pr = LeastSquaresProblem(
        residual=res,
        residual_jacobian=rj,
        x0=np.array([-1.2, 0.4]),
        lower=np.array([-2.0, -2.0]),
        upper=np.array([2.0, 0.5]),
        step_max=0.5,
        symbolic=sym,
        key="rosen",
    )
    return sym, pr


def test_bounded_rosenbrock_against_gn_qp():
    """A plain SymbolicResidual (no hand) whose minimum lies on the bound x1 ≤ 0.5 (scipy's as reference)."""
    from scipy.optimize import least_squares

    _, pr = _rosenbrock()
    best = least_squares(
        pr.residual,
        pr.x0,
        jac=lambda z: pr.residual_jacobian(z)[1],
        bounds=(pr.lower, pr.upper),
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    ).x
    assert best[1] == pytest.approx(0.5)
    modes = ({}, {"qp_interface": "qpsolvers"}, {"mode": "nlpsol"}, {"mode": "nlpsol", "nlp_solver": "ipopt"})
    for opts in modes:
        res = make_solver("casadi", max_iter=100, tol=1e-12, codegen=False, **opts).solve(pr)
        assert _in_bounds(res.x, pr)
        np.testing.assert_allclose(res.x, best, atol=1e-6, err_msg=str(opts))
    ref = make_solver("gn_qp", max_iter=100, tol=1e-12).solve(pr)
    res = make_solver("casadi", max_iter=100, tol=1e-12, codegen=False).solve(pr)
    np.testing.assert_allclose(res.x, ref.x, atol=1e-10)
    assert res.cost == pytest.approx(ref.cost, rel=1e-9, abs=1e-14)
    assert res.iterations == ref.iterations


def test_nonfinite_start():
    x, p = ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    r = ca.sqrt(x) - 1.0
    sym = SymbolicResidual(
        ca.Function("s_r", [x, p], [r]),
        ca.Function("s_rj", [x, p], [r, ca.jacobian(r, x)]),
        np.zeros(0),
        "sqrt:test",
    )
    pr = LeastSquaresProblem(
        residual=lambda z: np.sqrt(z) - 1.0,
        x0=np.array([-1.0]),
        lower=np.array([-2.0]),
        upper=np.array([2.0]),
        symbolic=sym,
    )
    with np.errstate(invalid="ignore"):
        res = make_solver("casadi", codegen=False).solve(pr)
    assert res.status == "nonfinite" and np.all(np.isfinite(res.x)) and _in_bounds(res.x, pr)


# ------------------------------------------------------------------------------------ hand problems
@pytest.mark.parametrize("name", ["allegro_right", "leap_right"])
def test_same_minimum_as_gn_qp_and_fd(setups, name):
    hand, vec, tw = setups[name]
    rng = np.random.default_rng(21)
    ca_s = make_solver("casadi", max_iter=100, tol=1e-12, codegen=False)
    gn = make_solver("gn_qp", max_iter=100, tol=1e-12)
    fd = make_solver("fd", iterations=200, lr=1.0)
    for kind in ("vector", "twist"):
        for _ in range(2):
            pr = (
                vector_problem(hand, vec, rng, step_max=0.1)
                if kind == "vector"
                else twist_problem(hand, tw, rng, theta=0.2, step_max=0.1)
            )
            c0 = pr.cost(pr.x0)
            a = ca_s.solve(pr)
            b = gn.solve(pr)
            assert _in_bounds(a.x, pr)
            assert a.cost == pytest.approx(pr.cost(a.x), rel=1e-9, abs=1e-15)  # the numpy cost at x
            np.testing.assert_allclose(a.x, b.x, atol=1e-6, err_msg=kind)
            assert a.cost == pytest.approx(b.cost, rel=1e-8, abs=1e-14)
            c = fd.solve(pr)
            # fd (plain gradient descent) gets within 2% of the possible decrease, never below the minimum
            assert c.cost >= a.cost - 1e-10
            assert c.cost - a.cost <= 0.02 * (c0 - a.cost), (kind, c0, a.cost, c.cost)


@pytest.mark.parametrize("name", ["allegro_right", "leap_right"])
def test_active_bounds_and_default_settings(setups, name):
    """Tight boxes make bounds active; with the pipeline's settings (3 iterations) casadi = gn_qp."""
    hand, vec, _ = setups[name]
    tw = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES))  # the default (stiff) weights
    rng = np.random.default_rng(22)
    ca_s = make_solver("casadi", max_iter=3, codegen=False)
    gn = make_solver("gn_qp", max_iter=3)
    active = 0
    for _ in range(3):
        for pr in (vector_problem(hand, vec, rng, box=0.03), twist_problem(hand, tw, rng, delta_max=0.05)):
            a, b = ca_s.solve(pr), gn.solve(pr)
            assert _in_bounds(a.x, pr)
            active += int(np.sum((a.x <= pr.lower + 1e-12) | (a.x >= pr.upper - 1e-12)))
            np.testing.assert_allclose(a.x, b.x, atol=1e-8)
            # (statuses may differ at a bound-constrained minimum: a round-off tie in "cost lowered?")
            assert a.cost == pytest.approx(b.cost, rel=1e-9, abs=1e-15)
            assert a.cost <= pr.cost(pr.x0)
    assert active > 0


def test_nlpsol_modes_reach_the_gn_minimum(setups):
    hand, vec, tw = setups["allegro_right"]
    rng = np.random.default_rng(23)
    for pr in (vector_problem(hand, vec, rng, step_max=0.1), twist_problem(hand, tw, rng, theta=0.2)):
        ref = make_solver("casadi", max_iter=100, tol=1e-12, codegen=False).solve(pr)
        for nlp, opts in (("sqpmethod", {"hessian_approximation": "limited-memory"}), ("ipopt", {})):
            res = make_solver(
                "casadi", mode="nlpsol", nlp_solver=nlp, max_iter=300, tol=1e-10, nlp_options=opts
            ).solve(pr)
            assert _in_bounds(res.x, pr)
            assert res.cost == pytest.approx(ref.cost, rel=1e-5, abs=1e-10), nlp
            assert res.info["mode"] == "nlpsol"


def test_qpsolvers_interface_matches_conic(setups):
    hand, vec, tw = setups["leap_right"]
    rng = np.random.default_rng(24)
    conic = make_solver("casadi", max_iter=5, codegen=False)
    qps = make_solver("casadi", max_iter=5, codegen=False, qp_interface="qpsolvers")
    for pr in (vector_problem(hand, vec, rng, box=0.05), twist_problem(hand, tw, rng)):
        a, b = conic.solve(pr), qps.solve(pr)
        np.testing.assert_allclose(a.x, b.x, atol=1e-7)
        assert b.info["qp"] == "qpsolvers:daqp"


def test_codegen_cached_on_disk(setups, tmp_path):
    hand, vec, _ = setups["allegro_right"]
    rng = np.random.default_rng(25)
    pr = vector_problem(hand, vec, rng)
    compiled = make_solver("casadi", codegen=True, cache_dir=tmp_path)
    a = compiled.solve(pr)
    assert a.info["compiled"] is True
    # with CasADi's daqp headers and static library at hand, the whole loop (the QP included) is C
    assert a.info["loop_compiled"] is (mod.qp_link_arguments("daqp") is not None)
    libs = list(tmp_path.glob("*.so"))
    assert len(libs) == 1
    mtime = libs[0].stat().st_mtime_ns
    b = make_solver("casadi", codegen=False).solve(pr)
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)
    assert b.info["compiled"] is False and b.info["loop_compiled"] is False
    again = make_solver("casadi", codegen=True, cache_dir=tmp_path).solve(pr)  # new instance: same library
    np.testing.assert_allclose(again.x, a.x, atol=0)
    assert [p.stat().st_mtime_ns for p in tmp_path.glob("*.so")] == [mtime]
    # as in a new process: the in-memory caches forgotten, the library is found on disk by the
    # functions' serialization (no C generated, nothing compiled); another loop gets its own library
    mod._LOOP_CACHE.clear()
    mod._JAC_CACHE.clear()
    fresh = make_solver("casadi", codegen=True, cache_dir=tmp_path).solve(pr)
    np.testing.assert_allclose(fresh.x, a.x, atol=0)
    assert [p.stat().st_mtime_ns for p in tmp_path.glob("*.so")] == [mtime]
    make_solver("casadi", codegen=True, cache_dir=tmp_path, max_iter=4).solve(pr)
    assert len(list(tmp_path.glob("*.so"))) == 2


def test_compiled_loop_equals_the_virtual_machine(setups, tmp_path):
    """The whole loop as generated C (QP solver linked in) against the same loop in CasADi's virtual
    machine over compiled pieces, and against gn_qp, on both problem types of both hands."""
    if mod.qp_link_arguments("daqp") is None:
        pytest.skip("this casadi build ships no daqp headers/static library")
    for name in ("allegro_right", "leap_right"):
        hand, vec, tw = setups[name]
        rng = np.random.default_rng(27)
        whole = make_solver("casadi", cache_dir=tmp_path)
        for pr in (vector_problem(hand, vec, rng, box=0.05), twist_problem(hand, tw, rng)):
            a = whole.solve(pr)
            assert a.info["loop_compiled"] is True
            b = make_solver("casadi", codegen=False).solve(pr)
            np.testing.assert_allclose(a.x, b.x, atol=1e-12)
            assert (a.iterations, a.status) == (b.iterations, b.status)
            np.testing.assert_allclose(a.x, make_solver("gn_qp").solve(pr).x, atol=1e-8)


def test_in_the_retargeter_stream(setups):
    """Two streams (vector and twist keys) through one instance, repeatedly: warm data stays per key."""
    hand, vec, tw = setups["allegro_right"]
    rng = np.random.default_rng(26)
    s = make_solver("casadi", codegen=False)
    gn = make_solver("gn_qp")
    for _ in range(4):
        for pr in (vector_problem(hand, vec, rng), twist_problem(hand, tw, rng)):
            np.testing.assert_allclose(s.solve(pr).x, gn.solve(pr).x, atol=1e-8)
    s.reset()


# ------------------------------------------------------------------------------------ benchmark
def _median_us(solver, problems, reps: int = 5) -> float:
    for pr in problems:  # warm-up: graphs, compilation, caches
        solver.solve(pr)
    ts = []
    for _ in range(reps):
        for pr in problems:
            t = time.perf_counter()
            solver.solve(pr)
            ts.append(time.perf_counter() - t)
    return float(np.median(ts) * 1e6)


def benchmark(robot: str = "allegro_right", n: int = 30) -> None:
    """Median per-call times (µs) with the pipeline's settings (3 iterations, its bounds and steps)."""
    hand = RobotHand.load(robot)
    rng = np.random.default_rng(0)
    probs: dict[str, list[LeastSquaresProblem]] = {"vector": [], "twist": []}
    for _ in range(n):  # one objective per problem, so that each keeps its own state
        probs["vector"].append(vector_problem(hand, VectorObjective(hand, hand.desc.vector_fingers), rng))
        tw = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES))
        probs["twist"].append(twist_problem(hand, tw, rng, theta=0.4))
    variants = {
        "gn_qp (numpy/Pinocchio Jacobians, qpsolvers daqp)": make_solver("gn_qp", max_iter=3),
        "casadi gn, the whole loop compiled, daqp linked in (default)": make_solver("casadi", max_iter=3),
        "casadi gn, loop in the VM over compiled pieces, conic daqp": make_solver(
            "casadi", max_iter=3, compile_loop=False
        ),
        "casadi gn, SX virtual machine, conic daqp": make_solver("casadi", max_iter=3, codegen=False),
        "casadi gn, compiled, qpsolvers daqp": make_solver("casadi", max_iter=3, qp_interface="qpsolvers"),
        "casadi gn, compiled, conic qrqp": make_solver("casadi", max_iter=3, qp_solver="qrqp"),
        "casadi nlpsol sqpmethod + daqp, exact Hessian (3 its)": make_solver(
            "casadi", mode="nlpsol", max_iter=3
        ),
        "casadi nlpsol sqpmethod + daqp, L-BFGS (3 its)": make_solver(
            "casadi", mode="nlpsol", max_iter=3, nlp_options={"hessian_approximation": "limited-memory"}
        ),
        "casadi nlpsol ipopt (10 iterations)": make_solver(
            "casadi", mode="nlpsol", nlp_solver="ipopt", max_iter=10
        ),
    }
    print(f"robot {robot}, {n} problems per kind, median µs per solve() call")
    print(f"{'variant':55s} {'vector':>9s} {'twist':>9s}")
    for label, s in variants.items():
        tv = _median_us(s, probs["vector"])
        tt = _median_us(s, probs["twist"])
        costs = [s.solve(pr).cost for pr in probs["twist"]]
        print(f"{label:55s} {tv:9.0f} {tt:9.0f}   (mean twist cost {np.mean(costs):.4g})")


if __name__ == "__main__":
    import sys

    benchmark(sys.argv[1] if len(sys.argv) > 1 else "allegro_right")
