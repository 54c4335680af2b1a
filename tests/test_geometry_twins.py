"""The geometry layer's float twins against their batched (numpy) forms: one test per pair, the same
random inputs. Bit for bit where the docstrings promise it (the human stage's single-frame path),
to rounding elsewhere."""

import numpy as np
import pytest

from dextwist.geometry import elementwise as ew
from dextwist.geometry import se3
from dextwist.geometry.batch import log3_batch, tripod_batch
from dextwist.geometry.so3 import log3
from dextwist.geometry.tripod import tripod_geometry


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def _vecs(rng, n=50):
    return rng.normal(size=(n, 3)) * rng.choice([1e-3, 1.0, 30.0], size=(n, 1))


def test_elementwise_float_twins_are_bit_identical(rng):
    A, B = _vecs(rng), _vecs(rng)
    for a, b, ab in zip(A.tolist(), B.tolist(), zip(A, B)):
        assert ew.dot_one(a, b) == ew.dot(*ab)
        assert ew.cross_one(a, b) == tuple(ew.cross(*ab).tolist())
        assert ew.sub_one(a, b) == tuple((ab[0] - ab[1]).tolist())
        assert ew.unit_one(a) == tuple(ew.unit(ab[0]).tolist())
    M = rng.normal(size=(3, 3))
    for u in A:
        assert ew.vecmat_one(u.tolist(), M.tolist()) == tuple(ew.matmul(u[None], M)[0].tolist())
    T1, T2 = rng.normal(size=(4, 4)), rng.normal(size=(4, 4))
    assert ew.matmul_one(T1.tolist(), T2.tolist()) == ew.matmul(T1, T2).tolist()
    # a too-short vector is NaN in both
    assert all(np.isnan(ew.unit_one((1e-12, 0.0, 0.0)))) and np.isnan(ew.unit(np.array([1e-12, 0, 0]))).all()


def test_circumcentre_twins_are_bit_identical(rng):
    P = rng.normal(size=(40, 3, 3)) * 0.03
    batch = ew.circumcentre_offset(P)
    for k in range(len(P)):
        u, v = (P[k, 1] - P[k, 0]).tolist(), (P[k, 2] - P[k, 0]).tolist()
        assert ew.circumcentre_offset_one(u, v) == tuple(batch[k].tolist())
    collinear = np.array([[[0.0, 0, 0], [0.01, 0, 0], [0.03, 0, 0]]])
    assert np.isnan(ew.circumcentre_offset(collinear)).all()
    assert ew.circumcentre_offset_one((0.01, 0.0, 0.0), (0.03, 0.0, 0.0)) is None


def test_rigid_motion_float_forms_match_numpy(rng):
    for _ in range(30):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        point, angle = rng.normal(size=3) * 0.1, float(rng.uniform(-3.0, 3.0))
        np.testing.assert_allclose(
            se3.rotation_about(axis, angle), se3.rotation_about_np(axis, angle), atol=1e-14
        )
        M = se3.T_rotation_about_line(axis, point, angle)
        np.testing.assert_allclose(M, se3.T_rotation_about_line_np(axis, point, angle), atol=1e-14)
        T = se3.T_rotation_about_line_np(rng.normal(size=3), rng.normal(size=3), 1.1)
        np.testing.assert_allclose(se3.then_rotate_about_line(T, axis, point, angle), T @ M, atol=1e-14)
        u = rng.normal(size=(3, 3))
        np.testing.assert_allclose(
            se3.rotate_pair_vectors(u, axis, angle), se3.rotate_pair_vectors_np(u, axis, angle), atol=1e-14
        )
        # the blend: the ends are the poses, and a rotation about a line through the point stays one
        T_to = M @ T
        np.testing.assert_allclose(se3.blend_about_point(T, T_to, point, 0.0), T, atol=1e-12)
        np.testing.assert_allclose(se3.blend_about_point(T, T_to, point, 1.0), T_to, atol=1e-12)
        half = se3.T_rotation_about_line_np(axis, point, angle / 2) @ T
        np.testing.assert_allclose(se3.blend_about_point(T, T_to, point, 0.5), half, atol=1e-12)


def test_tripod_and_log_batches_match_the_single_forms(rng):
    P = rng.normal(size=(25, 3, 3)) * 0.03
    c, a, e, R, degenerate = tripod_batch(P)
    for k in range(len(P)):
        tri = tripod_geometry(P[k, 0], P[k, 1], P[k, 2])
        assert bool(degenerate[k]) == tri.degenerate
        if not tri.degenerate:
            np.testing.assert_allclose(c[k], tri.centroid, atol=1e-15)
            np.testing.assert_allclose(a[k], tri.normal, atol=1e-12)
            np.testing.assert_allclose(e[k], tri.closure, atol=1e-15)
            np.testing.assert_allclose(R[k], tri.R_tool, atol=1e-12)
    Rs = np.array([se3.rotation_about(rng.normal(size=3), float(rng.uniform(0.0, 3.0))) for _ in range(20)])
    np.testing.assert_allclose(log3_batch(Rs), np.array([log3(Rk) for Rk in Rs]), atol=1e-9)
