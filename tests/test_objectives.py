import numpy as np
import pytest
from _helpers import fd_jacobian, grip_q, random_q

from dextwist.errors import DegenerateTripodError
from dextwist.objectives import TwistObjective, TwistWeights, VectorObjective, smooth_l1


def _vector(hand, rng):
    obj = VectorObjective(hand, hand.desc.vector_fingers)
    q_t = random_q(hand, rng)
    target = obj.vectors(q_t) + rng.normal(scale=0.03, size=(len(obj.roles), 3))
    obj.set_target(target, random_q(hand, rng))
    return obj


def test_vector_residual_is_the_anyteleop_loss(any_robot, rng):
    obj = _vector(any_robot, rng)
    q = random_q(any_robot, rng)
    r = obj.residual(q)
    k = len(obj.roles)
    loss = smooth_l1(np.linalg.norm(obj.vectors(q) - obj.target, axis=1), obj.delta).mean()
    assert np.isclose(r[: 3 * k] @ r[: 3 * k], loss)
    assert np.isclose(r @ r, loss + obj.beta * np.sum((q - obj.q_prev) ** 2))
    assert np.isclose(obj.vector_loss(q), loss)


def test_vector_jacobian_matches_finite_differences(any_robot, rng):
    obj = _vector(any_robot, rng)
    for _ in range(3):
        q = random_q(any_robot, rng)
        r, J = obj.residual_jacobian(q)
        assert np.allclose(r, obj.residual(q))
        assert np.allclose(J, fd_jacobian(obj.residual, q), atol=1e-6)


def _twist(hand, rng, theta=0.3):
    idx = hand.finger_joints(["thumb", "index", "middle"])
    obj = TwistObjective(hand, idx, TwistWeights(squeeze=0.9))
    q0 = grip_q(hand)
    obj.latch(q0)
    obj.set_target(theta, q0 + rng.normal(scale=0.05, size=hand.n))
    return obj


def test_twist_residual_is_zero_turning_at_the_reference(allegro, rng):
    obj = _twist(allegro, rng)
    q0 = grip_q(allegro)
    assert obj.theta(q0) == pytest.approx(0.0, abs=1e-12)
    assert obj.axis_deviation(q0) == pytest.approx(0.0, abs=1e-7)
    assert obj.ref.a_ref @ allegro.desc.palm_normal >= 0


def test_twist_jacobian_matches_finite_differences(any_robot, rng):
    obj = _twist(any_robot, rng)
    for _ in range(3):
        d = rng.normal(scale=0.05, size=obj.n_var)
        r, J = obj.residual_jacobian(d)
        assert np.allclose(r, obj.residual(d))
        assert np.allclose(J, fd_jacobian(obj.residual, d), atol=1e-6)


def test_latch_refuses_a_degenerate_tripod(allegro):
    idx = allegro.finger_joints(["thumb", "index", "middle"])
    obj = TwistObjective(allegro, idx)
    q = grip_q(allegro)
    obj.latch(q)
    # coincident tips cannot be reached on the Allegro, so feed the latch a collapsed tripod
    obj.tripod = lambda q, jacobian=False: (  # type: ignore[method-assign]
        __import__("dextwist.geometry", fromlist=["tripod_geometry"]).tripod_geometry(
            np.zeros(3), np.zeros(3), np.ones(3) * 0.01
        ),
        None,
    )
    with pytest.raises(DegenerateTripodError):
        obj.latch(q)


def test_twist_batch_residuals_equal_single_ones(any_robot, rng):
    obj = _twist(any_robot, rng)
    D = rng.normal(scale=0.05, size=(7, obj.n_var))
    R = obj.residual_batch(D)
    assert np.allclose(R, np.array([obj.residual(d) for d in D]), atol=1e-12)
