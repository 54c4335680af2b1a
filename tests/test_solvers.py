"""Every registered backend on the same problems; the registry and third-party registration."""

import numpy as np
import pytest
from _helpers import random_q, twist_problem
from conftest import SOLVERS

from dextwist.errors import UnknownSolverError
from dextwist.objectives import VectorObjective
from dextwist.objectives.base import build_problem
from dextwist.solvers import LeastSquaresProblem, Solver, SolveResult, available, make_solver, register
from dextwist.solvers.registry import unregister

OPTIONS = {
    "fd": {"iterations": 300, "lr": 1.0},
    "gn_qp": {"max_iter": 60, "tol": 1e-12},
    "casadi": {"max_iter": 60, "tol": 1e-12},
}


def _problem(obj, x0, lower, upper, step=0.2):
    return build_problem(obj, x0=x0, lower=lower, upper=upper, step_max=step, key=type(obj).__name__)


def _twist_problem(hand, rng):
    return twist_problem(hand, rng, 0.5, 0.1, "TwistObjective")


def _vector_problem(hand, rng):
    obj = VectorObjective(hand, hand.desc.vector_fingers)
    q_t = random_q(hand, rng, 0.2)
    obj.set_target(obj.vectors(q_t) + rng.normal(scale=0.005, size=(len(obj.roles), 3)), q_t)
    return _problem(obj, random_q(hand, rng, 0.3), hand.q_lower, hand.q_upper, 0.3)


def test_registry_lists_builtins_and_refuses_unknown_names():
    assert {"fd", "gn_qp"} <= set(available())
    with pytest.raises(UnknownSolverError, match=r"registered solvers: .*fd"):
        make_solver("newton_raphson_9000")


@pytest.mark.parametrize("name", SOLVERS)
@pytest.mark.parametrize("kind", ["twist", "vector"])
def test_backends_reach_the_same_minimum(name, kind, allegro):
    rng = np.random.default_rng(7)
    costs = {}
    for seed in range(3):
        rng = np.random.default_rng(seed)
        prob = (_twist_problem if kind == "twist" else _vector_problem)(allegro, rng)
        c0 = prob.cost(prob.x0)
        ref = make_solver("gn_qp", **OPTIONS["gn_qp"]).solve(prob)
        res = make_solver(name, **OPTIONS.get(name, {})).solve(prob)
        assert np.all(res.x >= prob.lower - 1e-9) and np.all(res.x <= prob.upper + 1e-9)
        assert res.cost <= c0 + 1e-12
        assert np.isclose(res.cost, prob.cost(res.x), rtol=1e-9, atol=1e-12)
        costs[seed] = (res.cost, ref.cost, c0)
        # same minimum: within 5% of the reduction gn_qp achieves (fd converges slowly)
        assert res.cost - ref.cost <= 0.05 * (c0 - ref.cost) + 1e-9, costs


class _Clamp(Solver):
    """A third-party backend: returns the start clipped into the box."""

    name = "clamp"

    def solve(self, problem: LeastSquaresProblem) -> SolveResult:
        x = np.clip(problem.x0, problem.lower, problem.upper)
        return SolveResult(x=x, cost=problem.cost(x), iterations=0, status="clamped")


def test_a_backend_registered_from_outside_is_used_by_name():
    import dextwist
    from dextwist.pipeline.config import SolverConfig

    register("clamp", _Clamp)
    try:
        assert "clamp" in available()
        cfg = dextwist.load_config("allegro_right").replace(solver=SolverConfig("clamp"))
        rt = dextwist.Retargeter(cfg)
        assert isinstance(rt.twist_solver, _Clamp)
    finally:
        unregister("clamp")
    assert "clamp" not in available()
