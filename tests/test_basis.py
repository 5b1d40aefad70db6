import numpy as np
import pytest
from scipy.special import erf

from ergoloc.ergodic import CosineBasis
from ergoloc.grids import cell_volume, grid_points

LOWER = np.array([-0.5, 0.2])
UPPER = np.array([1.5, 0.9])


def midpoint_gram(basis, shape):
    pts = grid_points(basis.lower, basis.upper, shape)
    values = basis.evaluate(pts)
    return values.T @ values * cell_volume(basis.lower, basis.upper, shape)


@pytest.mark.parametrize(("lower", "upper", "k", "shape"), [
    (LOWER, UPPER, 6, (64, 80)),
    ([0.0, -1.0, 2.0], [0.5, 1.0, 2.3], 4, (24, 20, 16)),
])
def test_basis_is_orthonormal_on_a_non_unit_box(lower, upper, k, shape):
    basis = CosineBasis(lower, upper, k)
    np.testing.assert_allclose(midpoint_gram(basis, shape), np.eye(basis.size), atol=1e-12)


def test_normalization_and_weights_in_closed_form():
    basis = CosineBasis(LOWER, UPPER, 3)
    area = 2.0 * 0.7
    assert basis.size == 9
    np.testing.assert_array_equal(basis.k[:4], [[0, 0], [0, 1], [0, 2], [1, 0]])
    np.testing.assert_allclose(basis.hk[0], np.sqrt(area))
    np.testing.assert_allclose(basis.hk[1], np.sqrt(area / 2))
    np.testing.assert_allclose(basis.hk[4], np.sqrt(area / 4))
    np.testing.assert_allclose(basis.lambda_k[4], (1 + 2) ** -1.5)
    basis3 = CosineBasis(np.zeros(3), np.ones(3), 2)
    np.testing.assert_allclose(basis3.lambda_k[-1], (1 + 3) ** -2.0)


def test_uniform_density_has_only_the_constant_coefficient():
    basis = CosineBasis(LOWER, UPPER, 8)
    expected = np.zeros(basis.size)
    expected[0] = 1.0 / np.sqrt(1.4)
    np.testing.assert_allclose(basis.coefficients_from_grid(np.full((30, 50), 3.0)), expected,
                               atol=1e-13)
    np.testing.assert_allclose(basis.uniform_coefficients(), expected)
    np.testing.assert_allclose(
        basis.coefficients_from_callable(lambda p: np.ones(len(p))), expected, atol=1e-13)


def gaussian_cosine_integral(mu, sigma, omega, lo, hi):
    """int_lo^hi exp(-(x - mu)^2 / (2 sigma^2)) cos(omega (x - lo)) dx in closed form."""
    c = mu + 1j * omega * sigma**2
    s = sigma * np.sqrt(2.0)
    base = sigma * np.sqrt(np.pi / 2) * (erf((hi - c) / s) - erf((lo - c) / s))
    return np.real(np.exp(1j * omega * (mu - lo) - 0.5 * (omega * sigma) ** 2) * base)


def test_gaussian_coefficients_match_the_closed_form():
    mu, sigma = np.array([0.4, 0.5]), np.array([0.3, 0.12])
    basis = CosineBasis(LOWER, UPPER, 10)
    side = UPPER - LOWER
    factors = []
    for d in range(2):
        omegas = np.pi * np.arange(10) / side[d]
        ints = np.array([gaussian_cosine_integral(mu[d], sigma[d], w, LOWER[d], UPPER[d])
                         for w in omegas])
        factors.append(ints / ints[0])  # normalized by the mass of the truncated Gaussian
    expected = np.outer(factors[0], factors[1]).reshape(-1) / basis.hk

    def density(p):
        return np.exp(-0.5 * np.sum(((p - mu) / sigma) ** 2, axis=1))

    from_grid = basis.coefficients_from_callable(density, shape=(400, 400))
    np.testing.assert_allclose(from_grid, expected, atol=2e-4 * np.abs(expected).max())
    # Weighted samples at the grid centres are the same quadrature.
    pts = grid_points(LOWER, UPPER, (200, 200))
    np.testing.assert_allclose(basis.coefficients_from_samples(pts, density(pts)),
                               basis.coefficients_from_grid(density(pts).reshape(200, 200)),
                               atol=1e-12)


def test_grid_uses_the_image_convention():
    basis = CosineBasis([0, 0], [1, 1], 4)
    values = np.zeros((10, 20))
    values[7, 3] = 1.0  # y = centre 7 of 10, x = centre 3 of 20
    point = np.array([(3 + 0.5) / 20, (7 + 0.5) / 10])
    np.testing.assert_allclose(basis.coefficients_from_grid(values), basis.evaluate(point)[0])


def test_gradient_matches_finite_differences():
    basis = CosineBasis([0.0, -1.0, 2.0], [0.5, 1.0, 2.3], 4)
    x = np.array([[0.1, 0.3, 2.2], [0.45, -0.8, 2.05]])
    grad = basis.gradient(x)
    eps = 1e-6
    for d in range(3):
        step = np.zeros(3)
        step[d] = eps
        fd = (basis.evaluate(x + step) - basis.evaluate(x - step)) / (2 * eps)
        np.testing.assert_allclose(grad[:, :, d], fd, atol=1e-6)


def test_fast_sums_and_series_gradients_equal_the_direct_forms():
    rng = np.random.default_rng(3)
    for lower, upper, k in [([0.2], [1.1], 7), (LOWER, UPPER, 6), ([0, 0, 0], [1, 2, 1], 4)]:
        basis = CosineBasis(lower, upper, k)
        pts = basis.lower + rng.random((2, 5, basis.dim)) * (basis.upper - basis.lower)
        w = rng.random(5)
        coeffs = rng.normal(size=basis.size)
        direct = np.stack([w @ basis.evaluate(p) for p in pts])
        np.testing.assert_allclose(basis.weighted_sum(pts, w), direct, atol=1e-13)
        np.testing.assert_allclose(basis.series_gradient(coeffs, pts[0]),
                                   np.einsum("k,pkd->pd", coeffs, basis.gradient(pts[0])),
                                   atol=1e-12)


def test_reconstruction_recovers_a_smooth_density():
    basis = CosineBasis([0, 0], [1, 1], 10)
    pts = grid_points([0, 0], [1, 1], (50, 50))
    dens = 1.0 + np.cos(np.pi * pts[:, 0]) * np.cos(2 * np.pi * pts[:, 1]) * 0.5
    phik = basis.coefficients_from_grid(dens.reshape(50, 50))
    np.testing.assert_allclose(basis.reconstruct(phik, pts), dens / dens.mean(), atol=1e-10)


@pytest.mark.parametrize("values", [
    -np.ones((4, 4)), np.full((4, 4), np.nan), np.zeros((4, 4)), np.ones(4), np.ones((2, 2, 2)),
])
def test_bad_grids_are_rejected(values):
    with pytest.raises(ValueError, match="^values:"):
        CosineBasis([0, 0], [1, 1], 3).coefficients_from_grid(values)


def test_bad_samples_and_parameters_are_rejected():
    basis = CosineBasis([0, 0], [1, 1], 3)
    with pytest.raises(ValueError, match="^points:"):
        basis.coefficients_from_samples([[0.5, 1.5]])
    with pytest.raises(ValueError, match="^points:"):
        basis.coefficients_from_samples(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="^weights:"):
        basis.coefficients_from_samples([[0.5, 0.5]], [0.0])
    with pytest.raises(ValueError, match="^weights:"):
        basis.coefficients_from_samples([[0.5, 0.5]], [1.0, 2.0])
    with pytest.raises(ValueError, match="^x:"):
        basis.evaluate(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="^n_coeffs:"):
        CosineBasis([0, 0], [1, 1], 0)
    with pytest.raises(ValueError, match="^bounds:"):
        CosineBasis([0, 1], [1, 1], 3)
    with pytest.raises(ValueError, match="^fn:"):
        basis.coefficients_from_callable(lambda p: np.ones(3))
