import numpy as np
import pytest

from ergoloc.grids import as_box, grid_points
from ergoloc.world.transform import apply, inverse, inverse_jacobian, wrap_angle

CENTRE = np.array([0.5, 0.5])


def test_inverse_undoes_apply():
    rng = np.random.default_rng(0)
    theta = np.array([0.5, 0.6, -1.1])
    pts = rng.random((20, 2))
    np.testing.assert_allclose(inverse(theta, apply(theta, pts, CENTRE), CENTRE), pts, atol=1e-12)


def test_centre_maps_to_translation():
    theta = np.array([0.3, -0.2, 2.0])
    np.testing.assert_allclose(apply(theta, CENTRE[None], CENTRE)[0], theta[:2])


def test_inverse_jacobian_matches_finite_differences():
    rng = np.random.default_rng(1)
    theta = np.array([0.4, 0.7, 0.9])
    pts = rng.random((7, 2))
    jac = inverse_jacobian(theta, pts, CENTRE)
    eps = 1e-6
    for k in range(3):
        d = np.zeros(3)
        d[k] = eps
        fd = (inverse(theta + d, pts, CENTRE) - inverse(theta - d, pts, CENTRE)) / (2 * eps)
        np.testing.assert_allclose(jac[:, :, k], fd, atol=1e-8)


def test_batched_transforms_match_single():
    rng = np.random.default_rng(2)
    thetas = rng.random((4, 3))
    pts = rng.random((5, 2))
    batch = inverse(thetas, pts, CENTRE)
    jac = inverse_jacobian(thetas, pts, CENTRE)
    assert batch.shape == (4, 5, 2) and jac.shape == (4, 5, 2, 3)
    for p in range(4):
        np.testing.assert_allclose(batch[p], inverse(thetas[p], pts, CENTRE))
        np.testing.assert_allclose(jac[p], inverse_jacobian(thetas[p], pts, CENTRE))


def test_wrap_angle_range():
    a = wrap_angle(np.array([-np.pi, np.pi, 3 * np.pi + 0.1, -0.2]))
    np.testing.assert_allclose(a, [-np.pi, -np.pi, -np.pi + 0.1, -0.2])


def test_grid_points_image_convention():
    pts = grid_points([0, 0], [1, 2], (2, 3))
    assert pts.shape == (6, 2)
    # first row of the array runs along x at the lowest y
    np.testing.assert_allclose(pts[:3, 1], 0.5)
    np.testing.assert_allclose(pts[:3, 0], [1 / 6, 0.5, 5 / 6])


@pytest.mark.parametrize("lo,hi", [([0, 0], [1]), ([0, 1], [1, 1]), ([0, np.nan], [1, 1])])
def test_bad_box(lo, hi):
    with pytest.raises(ValueError, match="bounds"):
        as_box(lo, hi)
