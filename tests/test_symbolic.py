"""Symbolic (CasADi) kinematics and objective residuals against Pinocchio and the numpy objectives.

dextwist.robot.symbolic rebuilds the forward kinematics from the Pinocchio model; its positions must match
Pinocchio's at random q on every bundled robot. dextwist.objectives.symbolic must give the numpy
objectives' residual vectors, and its AD Jacobians must match central differences and the analytic
``residual_jacobian``.
"""

from __future__ import annotations

import numpy as np
import pytest

ca = pytest.importorskip("casadi")
pin = pytest.importorskip("pinocchio")

from dextwist.errors import DegenerateTripodError, RobotDescriptionError  # noqa: E402
from dextwist.geometry.tripod import TRIPOD_ROLES  # noqa: E402
from dextwist.objectives import TwistObjective, TwistWeights, VectorObjective  # noqa: E402
from dextwist.objectives.base import Objective  # noqa: E402
from dextwist.objectives.symbolic import SymbolicResidual, log3_sym, symbolic_form  # noqa: E402
from dextwist.robot.model import RobotHand  # noqa: E402
from dextwist.robot.symbolic import SymbolicKinematics, hand_kinematics  # noqa: E402

HANDS = ["allegro_right", "allegro_left", "leap_right"]


@pytest.fixture(scope="module")
def hands() -> dict[str, RobotHand]:
    return {name: RobotHand.load(name) for name in HANDS}


def _random_q(hand: RobotHand, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(hand.q_lower, hand.q_upper)


# ------------------------------------------------------------------------------------ kinematics
@pytest.mark.parametrize("name", HANDS)
def test_fk_matches_pinocchio(hands, name):
    hand = hands[name]
    fids = list(range(hand.model.nframes))
    kin = hand_kinematics(hand)
    q = ca.SX.sym("q", hand.n)
    poses = kin.frame_poses(q, fids)
    f = ca.Function("fk", [q], [ca.horzcat(*[p for _, p in poses]), ca.horzcat(*[R for R, _ in poses])])
    rng = np.random.default_rng(0)
    for _ in range(10):
        qv = _random_q(hand, rng)
        P, R = (np.asarray(a) for a in f(qv))
        np.testing.assert_allclose(P.T, hand.frame_positions(qv, fids), atol=1e-9, rtol=0)
        for j, fid in enumerate(fids):
            T = hand.T_frame_to_palm(qv, hand.model.frames[fid].name)
            np.testing.assert_allclose(R[:, 3 * j : 3 * j + 3], T[:3, :3], atol=1e-9, rtol=0)


def test_fk_function_and_mx(hands):
    hand = hands["leap_right"]
    fids = [hand.tip_fids[r] for r in TRIPOD_ROLES]
    rng = np.random.default_rng(1)
    qv = _random_q(hand, rng)
    kin = hand_kinematics(hand)
    for sym in ("SX", "MX"):
        P = np.asarray(kin.function(fids, sym)(qv)).T
        np.testing.assert_allclose(P, hand.frame_positions(qv, fids), atol=1e-9, rtol=0)


def _chain_model() -> pin.Model:
    """Every supported joint type in one chain, with arbitrary placements and an unaligned axis."""
    model = pin.Model()
    rng = np.random.default_rng(3)
    joints = [
        pin.JointModelRX(),
        pin.JointModelRY(),
        pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, -1.0])),  # a URDF axis "0 0 -1"
        pin.JointModelRevoluteUnaligned(np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])),
        pin.JointModelPX(),
        pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(np.array([0.6, 0.0, 0.8])),
    ]
    parent = 0
    for i, jm in enumerate(joints):
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.05, size=3))
        parent = model.addJoint(parent, jm, placement, f"j{i}")
        model.addJointFrame(parent)
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
        model.addFrame(
            pin.Frame(
                f"tip{i}",
                parent,
                pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.03, size=3)),
                pin.FrameType.OP_FRAME,
            )
        )
    return model


def test_fk_all_joint_types_and_palm_transform():
    model = _chain_model()
    data = model.createData()
    T_palm = pin.SE3(pin.exp3(np.array([0.3, -0.2, 0.1])), np.array([0.01, 0.02, 0.09])).homogeneous
    kin = SymbolicKinematics(model, T_palm)
    fids = list(range(model.nframes))
    q = ca.SX.sym("q", model.nq)
    poses = kin.frame_poses(q, fids)
    f = ca.Function("fk", [q], [ca.horzcat(*[p for _, p in poses]), ca.horzcat(*[R for R, _ in poses])])
    rng = np.random.default_rng(4)
    Rp, op = T_palm[:3, :3], T_palm[:3, 3]
    for _ in range(10):
        qv = rng.uniform(-2.0, 2.0, model.nq)
        pin.framesForwardKinematics(model, data, qv)
        P, R = (np.asarray(a) for a in f(qv))
        for j in range(len(fids)):
            M = data.oMf[fids[j]]
            np.testing.assert_allclose(P[:, j], Rp.T @ (M.translation - op), atol=1e-9, rtol=0)
            np.testing.assert_allclose(R[:, 3 * j : 3 * j + 3], Rp.T @ M.rotation, atol=1e-9, rtol=0)


def test_fk_unsupported_joint():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(RobotDescriptionError, match="Spherical"):
        SymbolicKinematics(model)


# ------------------------------------------------------------------------------------ SO(3) log
def test_log3_sym_matches_pinocchio_and_is_smooth_at_identity():
    w = ca.SX.sym("w", 3)
    R0 = ca.SX.sym("R0", 3, 3)
    # R = exp(w) R0 through Rodrigues, so log(R R0ᵀ) = w: exercises the whole formula and its AD
    th = ca.sqrt(ca.dot(w, w) + 1e-300)
    K = ca.skew(w / th)
    R = ca.mtimes(ca.SX.eye(3) + ca.sin(th) * K + (1 - ca.cos(th)) * ca.mtimes(K, K), R0)
    v = log3_sym(ca.mtimes(R, R0.T))
    f = ca.Function("log", [w, R0], [v, ca.jacobian(v, w)])
    rng = np.random.default_rng(5)
    for ang in [1e-9, 1e-6, 9e-5, 1.1e-4, 1e-3, 0.1, 1.0, 2.0, 3.0, 3.1]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        Rr = pin.exp3(rng.normal(size=3))
        val, jac = (np.asarray(a) for a in f(ang * axis, Rr))
        np.testing.assert_allclose(val.ravel(), ang * axis, atol=1e-12, rtol=0)
        Rn = pin.exp3(ang * axis)
        np.testing.assert_allclose(val.ravel(), pin.log3(Rn), atol=1e-10, rtol=0)
        assert np.all(np.isfinite(jac))
        if ang < 1e-3:
            np.testing.assert_allclose(jac, np.eye(3), atol=1e-6)
    # exactly the identity: value 0 and derivative the identity (no NaN from the masked branch)
    R_id = ca.SX.sym("R", 3, 3)
    v_id = log3_sym(R_id)
    g = ca.Function("g", [R_id], [v_id, ca.jacobian(v_id, R_id)])
    val, jac = (np.asarray(a) for a in g(np.eye(3)))
    assert np.all(val == 0.0) and np.all(np.isfinite(jac))


# ------------------------------------------------------------------------------------ residuals
def _vector_state(hand: RobotHand, obj: VectorObjective, rng: np.random.Generator, noise: float) -> None:
    q = _random_q(hand, rng)
    obj.set_target(
        obj.vectors(q) + rng.normal(0.0, noise, obj.target.shape), hand.clip(q + rng.normal(0.0, 0.1, hand.n))
    )


def _twist_state(hand: RobotHand, obj: TwistObjective, rng: np.random.Generator) -> None:
    for _ in range(200):
        q = _random_q(hand, rng)
        try:
            obj.latch(q)
        except DegenerateTripodError:
            continue
        obj.set_target(rng.uniform(-0.6, 0.6), hand.clip(q + rng.normal(0.0, 0.05, hand.n)))
        return
    raise AssertionError("no non-degenerate tripod found")


def _central(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = eps
        cols.append((f(x + e) - f(x - e)) / (2 * eps))
    return np.array(cols).T


@pytest.mark.parametrize("name", ["allegro_right", "leap_right"])
@pytest.mark.parametrize("pinch", [False, True])
def test_vector_residual_and_jacobian(hands, name, pinch):
    hand = hands[name]
    pairs = (("thumb", "index"), ("thumb", "middle"), ("index", "middle")) if pinch else ()
    obj = VectorObjective(hand, hand.desc.vector_fingers, pinch_pairs=pairs)
    rng = np.random.default_rng(10)
    for trial in range(8):
        # small noise: errors below δ (quadratic branch); large: above (linear branch)
        _vector_state(hand, obj, rng, noise=0.004 if trial % 2 else 0.04)
        if pinch:
            obj.pinch_target = rng.normal(0, 0.03, (3, 3))
            obj.pinch_weight = float(rng.uniform(0, 50))
            if obj.has_grip_rows and trial % 4 != 3:
                # re-grasp rows: place and clearance (a radius that puts some tips inside)
                tips = obj.vectors(obj.q_prev)[obj._tri] + hand.frame_positions(obj.q_prev, [hand.origin_fid])
                a = rng.normal(size=3)
                a /= np.linalg.norm(a)
                o = tips.mean(axis=0) + rng.normal(0, 0.01, 3)
                rho = float(np.linalg.norm(np.cross(tips - o, a), axis=1).mean())
                obj.set_grip_terms((a, o + rng.normal(0, 0.01, 3), 30.0), (a, o, rho, 300.0))
            elif obj.has_grip_rows:
                obj.set_grip_terms(None, None)
        sym = obj.symbolic()
        assert isinstance(sym, SymbolicResidual)
        for _ in range(3):
            q = _random_q(hand, rng) if trial >= 4 else obj.q_prev + rng.normal(0, 0.02, hand.n)
            r = obj.residual(q)
            rs = sym.residual(q)
            assert rs.shape == r.shape
            np.testing.assert_allclose(rs, r, atol=1e-9, rtol=0)
            r2, J = sym.residual_jacobian(q)
            np.testing.assert_allclose(r2, r, atol=1e-9, rtol=0)
            _, J_np = obj.residual_jacobian(q)
            np.testing.assert_allclose(J, J_np, atol=1e-8, rtol=0)
            np.testing.assert_allclose(J, _central(obj.residual, q), atol=1e-6, rtol=0)


@pytest.mark.parametrize("name", ["allegro_right", "leap_right"])
def test_twist_residual_and_jacobian(hands, name):
    hand = hands[name]
    idx = hand.finger_joints(TRIPOD_ROLES)
    obj = TwistObjective(hand, idx, TwistWeights(squeeze=0.9))
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(8):
        _twist_state(hand, obj, rng)
        sym = obj.symbolic()
        for _ in range(3):
            d = rng.normal(0.0, 0.15, len(idx))
            tri, _ = obj.tripod(obj.q_of(d))
            if tri.degenerate:
                continue
            checked += 1
            r = obj.residual(d)
            np.testing.assert_allclose(sym.residual(d), r, atol=1e-9, rtol=0)
            r2, J = sym.residual_jacobian(d)
            np.testing.assert_allclose(r2, r, atol=1e-9, rtol=0)
            _, J_np = obj.residual_jacobian(d)
            np.testing.assert_allclose(J, J_np, atol=1e-7, rtol=0)
            np.testing.assert_allclose(J, _central(obj.residual, d), atol=1e-5, rtol=0)
        # θ_r itself (the rotation row) against the objective's theta()
        th = sym.residual(np.zeros(len(idx)))[0] / np.sqrt(obj.weights.w_rot) + obj.theta_target
        assert th == pytest.approx(obj.theta(obj.q_nominal), abs=1e-9)
    assert checked >= 12


def test_twist_both_signs_allegro(hands):
    """Flip the latched orientation by hand: the symbolic form must follow ``ref.sign``."""
    hand = hands["allegro_right"]
    obj = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES))
    rng = np.random.default_rng(12)
    _twist_state(hand, obj, rng)
    from dextwist.objectives.twist import TwistReference, oriented

    tri, _ = obj.tripod(obj.q_nominal)
    for sign in (1.0, -1.0):
        a, R = oriented(tri, sign)
        obj.ref = TwistReference(R, a, tri.closure, tri.centroid, sign)
        d = rng.normal(0, 0.1, obj.n_var)
        np.testing.assert_allclose(obj.symbolic().residual(d), obj.residual(d), atol=1e-9, rtol=0)


def test_graph_is_cached_and_params_follow_state(hands):
    hand = hands["allegro_right"]
    obj = VectorObjective(hand, hand.desc.vector_fingers)
    other = VectorObjective(hand, hand.desc.vector_fingers)
    rng = np.random.default_rng(13)
    _vector_state(hand, obj, rng, 0.01)
    s1 = obj.symbolic()
    p1 = s1.params.copy()
    _vector_state(hand, obj, rng, 0.01)
    s2 = obj.symbolic()
    assert s2.function is s1.function and s2.jacobian is s1.jacobian and s2.key == s1.key
    assert not np.allclose(s2.params, p1)
    assert other.symbolic().function is s1.function  # same robot and structure: same graph
    tw = TwistObjective(hand, hand.finger_joints(TRIPOD_ROLES))
    _twist_state(hand, tw, rng)
    assert tw.symbolic().key != s1.key
    assert (s1.n_x, s1.n_r) == (hand.n, 3 * len(hand.desc.vector_fingers) + hand.n)


def test_unknown_objective_type(hands):
    class Other(Objective):
        n_var = 1

        def residual(self, x):
            return x

        def residual_jacobian(self, x):
            return x, np.eye(1)

    with pytest.raises(TypeError, match="Other"):
        symbolic_form(Other())
    with pytest.raises(RuntimeError, match="latch"):
        TwistObjective(hands["allegro_right"], np.arange(3)).symbolic()
