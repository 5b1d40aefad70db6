import numpy as np
import pytest

from ergoloc.world.transform3 import (
    apply,
    compose_right,
    geodesic_angle,
    inverse,
    inverse_jacobian,
    quaternion_from_rotvec,
    quaternion_multiply,
    rotation_error,
    rotation_matrix,
    rotvec_from_quaternion,
)

CENTRE = np.array([0.5, 0.5, 0.5])


def _random_poses(rng, n):
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return np.column_stack([rng.random((n, 3)), axis * rng.uniform(0, np.pi, (n, 1))])


def test_inverse_undoes_apply_batched():
    rng = np.random.default_rng(0)
    theta = _random_poses(rng, 4)
    pts = rng.random((9, 3))
    moved = apply(theta, pts, CENTRE)
    assert moved.shape == (4, 9, 3)
    for i in range(4):
        np.testing.assert_allclose(inverse(theta[i], moved[i], CENTRE), pts, atol=1e-12)
        np.testing.assert_allclose(inverse(theta, moved[i], CENTRE)[i], pts, atol=1e-12)


def test_rotation_is_the_matrix_exponential():
    from scipy.linalg import expm

    r = np.array([0.3, -0.2, 1.4])
    skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    np.testing.assert_allclose(rotation_matrix(quaternion_from_rotvec(r)), expm(skew),
                               atol=1e-12)
    theta = np.r_[0.62, 0.58, 0.60, r]
    np.testing.assert_allclose(apply(theta, CENTRE[None], CENTRE)[0], theta[:3])


def test_quaternion_round_trip_and_product():
    rng = np.random.default_rng(1)
    r = _random_poses(rng, 50)[:, 3:]
    np.testing.assert_allclose(rotvec_from_quaternion(quaternion_from_rotvec(r)), r, atol=1e-10)
    np.testing.assert_allclose(rotvec_from_quaternion(quaternion_from_rotvec(1e-12 * r)),
                               1e-12 * r, atol=1e-20)
    qa, qb = quaternion_from_rotvec(r[:25]), quaternion_from_rotvec(r[25:])
    np.testing.assert_allclose(rotation_matrix(quaternion_multiply(qa, qb)),
                               rotation_matrix(qa) @ rotation_matrix(qb), atol=1e-12)


def test_geodesic_angle():
    rng = np.random.default_rng(2)
    q = quaternion_from_rotvec(_random_poses(rng, 20)[:, 3:])
    axis = rng.normal(size=(20, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0, np.pi, 20)
    turned = quaternion_multiply(q, quaternion_from_rotvec(axis * angle[:, None]))
    np.testing.assert_allclose(geodesic_angle(q, turned), angle, atol=1e-9)
    np.testing.assert_allclose(geodesic_angle(q, -turned), angle, atol=1e-9)
    rel = np.einsum("nji,njk->nik", rotation_matrix(q), rotation_matrix(turned))
    trace_angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    np.testing.assert_allclose(geodesic_angle(q, turned), trace_angle, atol=1e-6)
    theta = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.3]
    assert rotation_error(theta, np.r_[1.0, 1.0, 1.0, 0.0, 0.0, -0.2]) == pytest.approx(0.5)


def test_inverse_jacobian_matches_finite_differences():
    rng = np.random.default_rng(3)
    theta = _random_poses(rng, 3)
    pts = rng.random((7, 3))
    jac = inverse_jacobian(theta, pts, CENTRE)
    assert jac.shape == (3, 7, 3, 6)
    eps = 1e-6
    for k in range(6):
        d = np.zeros(6)
        d[k] = eps
        fd = (inverse(compose_right(theta, d), pts, CENTRE)
              - inverse(compose_right(theta, -d), pts, CENTRE)) / (2 * eps)
        np.testing.assert_allclose(jac[..., k], fd, atol=1e-7)


def test_pose_shape_is_checked():
    with pytest.raises(ValueError, match="theta"):
        apply(np.zeros(3), np.zeros((1, 3)), CENTRE)


def test_jacobian_transpose_matches_the_jacobian():
    from ergoloc.world.transform3 import inverse_jacobian_transpose

    rng = np.random.default_rng(4)
    theta = _random_poses(rng, 3)
    pts = rng.random((5, 3))
    v = rng.normal(size=(3, 5, 3))
    jac = inverse_jacobian(theta, pts, CENTRE)
    expected = np.einsum("pnvk,pnv->pnk", jac, v)
    got = inverse_jacobian_transpose(theta, inverse(theta, pts, CENTRE) - CENTRE, v)
    np.testing.assert_allclose(got, expected, atol=1e-12)
