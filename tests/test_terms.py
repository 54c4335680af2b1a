"""Every residual term on its own (dextwist.objectives.terms): its Jacobian against central
differences, its CasADi form against its numpy form, and the stack's concatenation."""

import numpy as np
import pytest
from _helpers import fd_jacobian, random_q

from dextwist.geometry.tripod import TRIPOD_ROLES
from dextwist.objectives.terms import (
    Kinematics,
    PinchPairs,
    RegraspClearance,
    RegraspPlace,
    Smoothing,
    TermStack,
    TipVectors,
)
from dextwist.robot.model import RobotHand


@pytest.fixture(scope="module")
def hand():
    return RobotHand.load("allegro_right")


def _frames(hand):
    roles = hand.desc.vector_fingers
    return roles, [hand.tip_fids[r] for r in roles] + [hand.origin_fid]


def _terms(hand, rng, q):
    """One of each term, with parameters that make every branch active near q."""
    roles, fids = _frames(hand)
    P = hand.frame_positions(q, fids)
    k = len(roles)
    tri = np.array([roles.index(r) for r in TRIPOD_ROLES])
    tips = TipVectors(k, 0.02)
    tips.target = (P[:k] - P[k]) + rng.normal(0.0, 0.03, (k, 3))  # some vectors below δ, some above
    pinch = PinchPairs(np.array([0, 0, 1]), np.array([1, 2, 2]))
    pinch.target, pinch.weight = rng.normal(0.0, 0.03, (3, 3)), 30.0
    a = rng.normal(size=3)
    a /= np.linalg.norm(a)
    place = RegraspPlace(tri)
    place.axis, place.target, place.weight = a, P[tri].mean(axis=0) + rng.normal(0, 0.01, 3), 30.0
    clear = RegraspClearance(tri)
    o = P[tri].mean(axis=0)
    rho = np.linalg.norm((P[tri] - o) - np.outer((P[tri] - o) @ a, a), axis=1)
    clear.axis, clear.point, clear.radius, clear.weight = a, o, float(rho.max()) + 0.01, 300.0
    smooth = Smoothing(hand.n, 4e-3, hand.clip(q + rng.normal(0.0, 0.1, hand.n)))
    return fids, [tips, pinch, place, clear, smooth]


def _numpy_rows(hand, fids, term, q):
    r = np.empty(term.n_rows)
    term.residual(Kinematics(hand.frame_positions(q, fids)), q, r)
    return r


@pytest.mark.parametrize("which", range(5))
def test_term_jacobian_matches_finite_differences(hand, which):
    rng = np.random.default_rng(10 + which)
    for _ in range(3):
        q = random_q(hand, rng)
        fids, terms = _terms(hand, rng, q)
        term = terms[which]
        P, JP = hand.frame_jacobians(q, fids)
        r, J = np.empty(term.n_rows), np.empty((term.n_rows, hand.n))
        term.jacobian(Kinematics(P, JP), q, r, J)
        np.testing.assert_array_equal(r, _numpy_rows(hand, fids, term, q))
        J_fd = fd_jacobian(lambda x, t=term, f=fids: _numpy_rows(hand, f, t, x), q)
        np.testing.assert_allclose(J, J_fd, atol=2e-6, err_msg=term.name)


@pytest.mark.parametrize("which", range(5))
def test_term_casadi_form_equals_numpy(hand, which):
    ca = pytest.importorskip("casadi")
    from dextwist.robot.symbolic import hand_kinematics

    rng = np.random.default_rng(20 + which)
    q_sym = ca.SX.sym("q", hand.n)
    for _ in range(3):
        q = random_q(hand, rng)
        fids, terms = _terms(hand, rng, q)
        term = terms[which]
        p_sym = ca.SX.sym("p", term.n_params)
        P_sym = hand_kinematics(hand).frame_positions(q_sym, tuple(fids))
        f = ca.Function("f", [q_sym, p_sym], [term.symbolic(P_sym, q_sym, p_sym)])
        p = np.empty(term.n_params)
        term.params(p)
        np.testing.assert_allclose(
            np.asarray(f(q, p)).ravel(), _numpy_rows(hand, fids, term, q), atol=1e-12, err_msg=term.name
        )


def test_stack_concatenates_rows_jacobians_and_params(hand):
    rng = np.random.default_rng(3)
    q = random_q(hand, rng)
    fids, terms = _terms(hand, rng, q)
    stack = TermStack(terms, hand.n)
    assert stack.n_rows == sum(t.n_rows for t in terms)
    P, JP = hand.frame_jacobians(q, fids)
    r, J = stack.residual_jacobian(Kinematics(P, JP), q)
    np.testing.assert_array_equal(r, stack.residual(Kinematics(P), q))
    row = 0
    for t in terms:
        np.testing.assert_array_equal(r[row : row + t.n_rows], _numpy_rows(hand, fids, t, q))
        r_t, J_t = np.empty(t.n_rows), np.empty((t.n_rows, hand.n))
        t.jacobian(Kinematics(P, JP), q, r_t, J_t)
        np.testing.assert_array_equal(J[row : row + t.n_rows], J_t)
        row += t.n_rows
    p = stack.params()
    assert p.size == stack.n_params == sum(t.n_params for t in terms)
    np.testing.assert_array_equal(p[-hand.n - 1 : -1], terms[-1].q_prev)  # the smoothing term's q_prev
