"""Every residual term on its own (dextwist.objectives.terms.TERMS, each registered term): its
Jacobian against central differences, its CasADi form against its numpy form, its batched form (when
it has one) against the single one, and the stack's concatenation.

A term is evaluated in the context of the objective it belongs to (the vector stage's terms over the
joints q, the twist stage's over the refinement δ with a latched tripod), which gives its kinematics
in numpy and in CasADi. A new term needs an example here (a test fails until it has one).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pytest
from _helpers import fd_jacobian, grip_q, random_q

from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.terms import (
    TERMS,
    BatchKinematics,
    PinchPairs,
    RegraspClearance,
    RegraspPlace,
    Smoothing,
    Term,
    TermStack,
    TipVectors,
)
from dextwist.objectives.twist import TwistObjective, TwistWeights
from dextwist.objectives.vector import VectorObjective
from dextwist.robot.model import RobotHand


@pytest.fixture(scope="module")
def hand():
    return RobotHand.load("allegro_right")


class Case(NamedTuple):
    """A term with parameters that make its branches active near x0, in its objective's context."""

    term: Term
    context: Any  # the objective giving kinematics(x, jacobian), symbolic_kinematics, context_params
    x0: np.ndarray


def _vector_context(hand) -> VectorObjective:
    pairs = (("thumb", "index"), ("thumb", "middle"), ("index", "middle"))
    return VectorObjective(hand, hand.desc.vector_fingers, pinch_pairs=pairs)


def _vector_case(hand, rng, make: Callable) -> Case:
    ctx = _vector_context(hand)
    q = random_q(hand, rng)
    return Case(make(ctx, ctx.kinematics(q).P, q), ctx, q)


def _twist_case(hand, rng, pick: Callable) -> Case:
    ctx = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES), TwistWeights(squeeze=0.9))
    q = grip_q(hand)
    ctx.latch(q)
    ctx.ref.e_ref = ctx.ref.e_ref * rng.uniform(0.9, 1.1, 3)
    ctx.set_target(rng.uniform(-0.5, 0.5), hand.clip(q + rng.normal(0.0, 0.03, hand.n)))
    return Case(pick(ctx), ctx, rng.normal(0.0, 0.05, ctx.n_var))


def _tips(ctx, P, q, rng):
    k = len(ctx.roles)
    t = TipVectors(k, 0.02)
    t.target = (P[:k] - P[k]) + rng.normal(0.0, 0.03, (k, 3))  # some vectors below δ, some above
    return t


def _pinch(ctx, P, q, rng):
    t = PinchPairs(np.array([0, 0, 1]), np.array([1, 2, 2]))
    t.target, t.weight = rng.normal(0.0, 0.03, (3, 3)), 30.0
    return t


def _unit(rng):
    a = rng.normal(size=3)
    return a / np.linalg.norm(a)


def _place(ctx, P, q, rng):
    t = RegraspPlace(ctx._tri)
    t.axis, t.target, t.weight = _unit(rng), P[ctx._tri].mean(axis=0) + rng.normal(0, 0.01, 3), 30.0
    return t


def _clearance(ctx, P, q, rng):
    t = RegraspClearance(ctx._tri)
    a, o = _unit(rng), P[ctx._tri].mean(axis=0)
    rho = np.linalg.norm((P[ctx._tri] - o) - np.outer((P[ctx._tri] - o) @ a, a), axis=1)
    t.axis, t.point, t.radius, t.weight = a, o, float(rho.max()) + 0.01, 300.0  # some tips inside
    return t


def _smoothing(ctx, P, q, rng):
    return Smoothing(len(q), 4e-3, ctx.hand.clip(q + rng.normal(0.0, 0.1, len(q))))


VECTOR_TERMS = {"tip_vectors": _tips, "pinch": _pinch, "place": _place, "clearance": _clearance}
VECTOR_TERMS["smoothing"] = _smoothing
TWIST_TERMS = {name: (lambda ctx, n=name: getattr(ctx, n)) for name in ("rotation", "closure", "axis")}
TWIST_TERMS["centroid"] = lambda ctx: ctx.centroid


def example(hand, name: str, rng) -> Case:
    if name in VECTOR_TERMS:
        return _vector_case(hand, rng, lambda ctx, P, q: VECTOR_TERMS[name](ctx, P, q, rng))
    return _twist_case(hand, rng, TWIST_TERMS[name])


NAMES = [t.name for t in TERMS]


def test_every_registered_term_has_an_example():
    assert len(NAMES) == len(set(NAMES)) >= 9
    assert set(NAMES) == set(VECTOR_TERMS) | set(TWIST_TERMS)


def _rows(case: Case, x: np.ndarray) -> np.ndarray:
    r = np.empty(case.term.n_rows)
    case.term.residual(case.context.kinematics(x), x, r)
    return r


@pytest.mark.parametrize("name", NAMES)
def test_term_jacobian_matches_finite_differences(hand, name):
    rng = np.random.default_rng(10 + NAMES.index(name))
    for _ in range(3):
        case = example(hand, name, rng)
        t, x = case.term, case.x0
        r, J = np.empty(t.n_rows), np.empty((t.n_rows, len(x)))
        t.jacobian(case.context.kinematics(x, True), x, r, J)
        np.testing.assert_array_equal(r, _rows(case, x))
        J_fd = fd_jacobian(lambda y, c=case: _rows(c, y), x)
        np.testing.assert_allclose(J, J_fd, atol=2e-6, err_msg=name)
        assert np.abs(J).max() > 0, name  # the example exercises the term


@pytest.mark.parametrize("name", NAMES)
def test_term_casadi_form_equals_numpy(hand, name):
    ca = pytest.importorskip("casadi")
    from dextwist.robot.symbolic import hand_kinematics

    rng = np.random.default_rng(20 + NAMES.index(name))
    for _ in range(3):
        case = example(hand, name, rng)
        t, ctx, x = case.term, case.context, case.x0
        p_ctx = ctx.context_params()
        x_sym = ca.SX.sym("x", len(x))
        p_sym = ca.SX.sym("p", len(p_ctx) + t.n_params)
        fids = tuple(int(f) for f in ctx._fids)
        frames = lambda q, f=fids: hand_kinematics(hand).frame_positions(q, f)  # noqa: E731
        kin = ctx.symbolic_kinematics(x_sym, p_sym[: len(p_ctx)], frames)
        f = ca.Function("f", [x_sym, p_sym], [t.symbolic(kin, x_sym, p_sym[len(p_ctx) :])])
        p = np.empty(t.n_params)
        t.params(p)
        got = np.asarray(f(x, np.concatenate([p_ctx, p]))).ravel()
        np.testing.assert_allclose(got, _rows(case, x), atol=1e-12, err_msg=name)


@pytest.mark.parametrize("name", [t.name for t in TERMS if t.has_batch()])
def test_term_batch_form_equals_single(hand, name):
    rng = np.random.default_rng(30 + NAMES.index(name))
    case = example(hand, name, rng)
    ctx = case.context
    X = case.x0 + rng.normal(0.0, 0.02, (4, len(case.x0)))
    if isinstance(ctx, TwistObjective):  # the objective's batched kinematics, through its full stack
        R = ctx.residual_batch(X)
        i = ctx.stack.terms.index(case.term)
        row = sum(t.n_rows for t in ctx.stack.terms[:i])
        got = R[:, row : row + case.term.n_rows]
    else:
        P = np.array([ctx.kinematics(x).P for x in X])
        got = np.empty((len(X), case.term.n_rows))
        case.term.residual_batch(BatchKinematics(P), X, got)
    np.testing.assert_allclose(got, np.array([_rows(case, x) for x in X]), atol=1e-12, err_msg=name)


def test_stack_concatenates_rows_jacobians_and_params(hand):
    rng = np.random.default_rng(3)
    cases = [example(hand, n, rng) for n in VECTOR_TERMS]
    ctx, q = cases[0].context, cases[0].x0
    terms = [c.term for c in cases]
    stack = TermStack(terms, hand.n)
    assert stack.n_rows == sum(t.n_rows for t in terms)
    r, J = stack.residual_jacobian(ctx.kinematics(q, True), q)
    np.testing.assert_array_equal(r, stack.residual(ctx.kinematics(q), q))
    row = 0
    for t in terms:
        r_t, J_t = np.empty(t.n_rows), np.empty((t.n_rows, hand.n))
        t.jacobian(ctx.kinematics(q, True), q, r_t, J_t)
        np.testing.assert_array_equal(r[row : row + t.n_rows], r_t)
        np.testing.assert_array_equal(J[row : row + t.n_rows], J_t)
        row += t.n_rows
    p = stack.params()
    assert p.size == stack.n_params == sum(t.n_params for t in terms)
    np.testing.assert_array_equal(p[-hand.n - 1 : -1], terms[-1].q_prev)  # the smoothing term's q_prev


def test_twist_objective_is_its_stack(hand):
    """The twist objective's rows are its terms' rows in order."""
    rng = np.random.default_rng(4)
    case = example(hand, "rotation", rng)
    obj, d = case.context, case.x0
    names = [t.name for t in obj.stack.terms]
    assert names == ["rotation", "closure", "axis", "centroid", "smoothing"]
    r, J = obj.residual_jacobian(d)
    assert r.shape == (10 + obj.n_var,) and J.shape == (10 + obj.n_var, obj.n_var)
    np.testing.assert_array_equal(r[-obj.n_var :], np.sqrt(obj.weights.w_reg) * d)
    assert r[0] == pytest.approx(np.sqrt(obj.weights.w_rot) * (obj.theta(obj.q_of(d)) - obj.theta_target))
