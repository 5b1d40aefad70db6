import numpy as np
import pytest

from ergoloc.grids import cell_volume, grid_points
from ergoloc.localization.eid import (
    expected_information_density,
    expected_information_grid,
    expected_information_matrix,
    information_density_from_matrix,
)
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.world.transform import inverse


class LinearModel:
    """p(s_bar) = a + b . s_bar on [0, 1]^2 (kept inside (0, 1) there)."""

    lower, upper, centre = np.zeros(2), np.ones(2), np.full(2, 0.5)

    def __init__(self, a=0.2, b=(0.3, 0.4)):
        self.a, self.b = a, np.asarray(b, dtype=float)

    def contact_likelihood(self, points):
        return self.a + np.asarray(points) @ self.b

    def contact_likelihood_gradient(self, points):
        return np.tile(self.b, (len(points), 1))


def fd_information(model, theta, points, var_fn, h=1e-6):
    """J^T I J from a finite-difference gradient of Gamma(g(theta)^{-1} s) w.r.t. theta."""
    def gamma(th):
        return model.contact_likelihood(inverse(th, points, model.centre))

    grad = np.empty((len(points), 3))
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        grad[:, k] = (gamma(theta + e) - gamma(theta - e)) / (2 * h)
    var = var_fn(gamma(theta))
    return grad[:, :, None] * grad[:, None, :] / var[:, None, None]


POINTS = np.array([[0.45, 0.5], [0.6, 0.35], [0.3, 0.62], [0.52, 0.55]])
THETA = np.array([0.5, 0.48, 0.7])


def test_single_particle_matches_finite_differences_bernoulli():
    model = LinearModel()
    m = expected_information_matrix(ContactLikelihood(model), THETA[None], [1.0], POINTS,
                                    rng=np.random.default_rng(0), variance_floor=1e-2)
    ref = fd_information(model, THETA, POINTS, lambda p: np.maximum(p * (1 - p), 1e-2))
    np.testing.assert_allclose(m, ref, rtol=1e-6, atol=1e-9)
    assert np.all(np.linalg.matrix_rank(m, tol=1e-9 * np.abs(m).max()) == 1)


def test_constant_sigma_and_floor():
    model = LinearModel()
    m = expected_information_matrix(ContactLikelihood(model), THETA[None], [1.0], POINTS,
                                    rng=np.random.default_rng(0), sigma=0.3)
    ref = fd_information(model, THETA, POINTS, lambda p: np.full_like(p, 0.09))
    np.testing.assert_allclose(m, ref, rtol=1e-6, atol=1e-9)
    floored = expected_information_matrix(ContactLikelihood(model), THETA[None], [1.0], POINTS,
                                          rng=np.random.default_rng(0), variance_floor=0.25)
    ref = fd_information(model, THETA, POINTS, lambda p: np.full_like(p, 0.25))
    np.testing.assert_allclose(floored, ref, rtol=1e-6, atol=1e-9)


def test_noise_rates_scale_the_gradient_and_shift_the_variance():
    model = LinearModel()
    fp, fn = 0.05, 0.15
    m = expected_information_matrix(ContactLikelihood(model, fp, fn), THETA[None], [1.0], POINTS,
                                    rng=np.random.default_rng(0))

    class Noisy(LinearModel):
        def contact_likelihood(self, points):
            return fp + (1 - fp - fn) * super().contact_likelihood(points)

    ref = fd_information(Noisy(), THETA, POINTS, lambda g: np.maximum(g * (1 - g), 1e-2))
    np.testing.assert_allclose(m, ref, rtol=1e-6, atol=1e-9)


def test_weighted_particles_average_the_information():
    model = LinearModel()
    theta = np.array([THETA, [0.55, 0.5, -1.2]])
    m = expected_information_matrix(ContactLikelihood(model), theta, [3.0, 1.0], POINTS,
                                    rng=np.random.default_rng(0), sigma=1.0)
    parts = [fd_information(model, th, POINTS, np.ones_like) for th in theta]
    np.testing.assert_allclose(m, 0.75 * parts[0] + 0.25 * parts[1], rtol=1e-6, atol=1e-9)


def test_rank_one_degeneracy_gives_the_trace_criterion():
    model = LinearModel()
    m = expected_information_matrix(ContactLikelihood(model), THETA[None], [1.0], POINTS,
                                    rng=np.random.default_rng(0))
    assert np.allclose(np.linalg.det(m), 0.0, atol=1e-12)
    reg = 1e-2
    density = information_density_from_matrix(m, regularization=reg)
    assert np.all(np.isfinite(density)) and np.all(density > 0)
    assert density.mean() == pytest.approx(1.0)
    tr3 = np.trace(m, axis1=1, axis2=2) ** 3
    np.testing.assert_allclose(density, tr3 / tr3.mean(), rtol=1e-9)


def test_well_conditioned_matrix_gives_nearly_the_determinant():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(6, 3, 3))
    m = a @ np.transpose(a, (0, 2, 1)) + np.eye(3)
    det = np.linalg.det(m)
    density = information_density_from_matrix(m, regularization=1e-4)
    np.testing.assert_allclose(density, det / det.mean(), rtol=1e-2)


def test_zero_gradient_model_gives_uniform_density():
    flat = LinearModel(a=0.5, b=(0.0, 0.0))
    pts = np.random.default_rng(2).random((30, 2))
    density = expected_information_density(ContactLikelihood(flat), THETA[None], [1.0], pts,
                                           rng=np.random.default_rng(0))
    np.testing.assert_array_equal(density, np.ones(30))


def test_points_outside_the_moved_model_carry_no_information():
    model = LinearModel()
    pts = np.array([[0.5, 0.5], [5.0, 5.0]])
    m = expected_information_matrix(ContactLikelihood(model), THETA[None], [1.0], pts,
                                    rng=np.random.default_rng(0))
    assert np.all(m[1] == 0) and np.trace(m[0]) > 0
    far = expected_information_density(ContactLikelihood(model), THETA[None], [1.0],
                                       pts[1:] + [1.0, 0.0],
                                       rng=np.random.default_rng(0))
    np.testing.assert_array_equal(far, [1.0])


def test_non_finite_matrices_are_treated_as_zero():
    m = np.zeros((3, 3, 3))
    m[0] = np.eye(3)
    m[1] = np.nan
    density = information_density_from_matrix(m)
    assert np.all(np.isfinite(density)) and density[1] == 0 and density[2] == 0
    assert density.mean() == pytest.approx(1.0)


@pytest.fixture(scope="module")
def discs():
    return SmoothDiscsModel([[0.3, 0.35], [0.68, 0.62]], [0.16, 0.1], 0.03, shape=(16, 16))


def test_grid_density_integrates_to_one(discs):
    rng = np.random.default_rng(3)
    particles = np.column_stack([0.55 + 0.05 * rng.normal(size=(50, 2)),
                                 0.3 + 0.2 * rng.normal(size=50)])
    lower, upper, shape = [0.0, 0.0], [1.2, 1.0], (20, 24)
    grid = expected_information_grid(ContactLikelihood(discs), particles, np.ones(50), lower,
                                     upper, shape,
                                     rng=np.random.default_rng(0))
    assert grid.shape == shape and np.all(np.isfinite(grid)) and np.all(grid >= 0)
    assert grid.sum() * cell_volume(lower, upper, shape) == pytest.approx(1.0)
    pts = grid_points(lower, upper, shape)
    flat = expected_information_density(ContactLikelihood(discs), particles, np.ones(50), pts,
                                        rng=np.random.default_rng(0))
    np.testing.assert_allclose(grid.reshape(-1), flat / 1.2)
    # Information lies on the moved disc edges: a point deep in free space has almost none.
    far = np.argmin(np.abs(pts - [1.15, 0.05]).sum(axis=1))
    assert grid.reshape(-1)[far] < 1e-3 * grid.max()


def test_subsampling_uses_the_generator(discs):
    rng = np.random.default_rng(4)
    particles = np.column_stack([rng.random((300, 2)), rng.uniform(-np.pi, np.pi, 300)])
    w = rng.random(300)
    pts = rng.random((40, 2))

    def density(seed, n):
        return expected_information_density(ContactLikelihood(discs), particles, w, pts,
                                            rng=np.random.default_rng(seed), n_samples=n)

    np.testing.assert_array_equal(density(0, 50), density(0, 50))
    assert not np.allclose(density(0, 50), density(1, 50))
    # No more particles than n_samples: exact weighted average, no random draws.
    gen = np.random.default_rng(5)
    state = gen.bit_generator.state
    exact = expected_information_density(ContactLikelihood(discs), particles, w, pts, rng=gen,
                                         n_samples=300)
    assert gen.bit_generator.state == state
    np.testing.assert_array_equal(exact, density(1, 300))


@pytest.mark.parametrize("kwargs,field", [
    (dict(n_samples=0), "n_samples"),
    (dict(sigma=0.0), "sigma"),
    (dict(variance_floor=0.3), "variance_floor"),
    (dict(regularization=0.0), "regularization"),
    (dict(false_positive=0.5, false_negative=0.5), "false_positive"),
])
def test_bad_parameters(kwargs, field):
    noise = {k: v for k, v in kwargs.items() if k.startswith("false_")}
    rest = {k: v for k, v in kwargs.items() if k not in noise}
    with pytest.raises(ValueError, match=f"^{field}:"):
        expected_information_density(ContactLikelihood(LinearModel(), **noise), THETA[None],
                                     [1.0], POINTS, rng=np.random.default_rng(0), **rest)


def test_bad_inputs():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="^particles:"):
        expected_information_matrix(ContactLikelihood(LinearModel()), THETA, [1.0], POINTS, rng=rng)
    with pytest.raises(ValueError, match="^weights:"):
        expected_information_matrix(ContactLikelihood(LinearModel()), THETA[None], [0.0], POINTS,
                                    rng=rng)
    with pytest.raises(ValueError, match="^points:"):
        expected_information_matrix(ContactLikelihood(LinearModel()), THETA[None], [1.0],
                                    POINTS[:, :1], rng=rng)
    with pytest.raises(ValueError, match="^matrix:"):
        information_density_from_matrix(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="^likelihood: must be a ContactLikelihood"):
        expected_information_matrix(LinearModel(), THETA[None], [1.0], POINTS, rng=rng)


def test_symmetric_determinant_matches_lapack():
    from ergoloc.localization.eid import _symmetric_det3

    a = np.random.default_rng(3).normal(size=(200, 3, 3))
    m = a @ a.transpose(0, 2, 1) + 0.1 * np.eye(3)
    np.testing.assert_allclose(_symmetric_det3(m), np.linalg.det(m), rtol=1e-10)


def _two_mode_belief():
    """A disc on the rotation centre (the same under both modes) and a small disc that
    the two modes, turned by pi from each other, put on opposite sides; weights 0.7 / 0.3."""
    model = SmoothDiscsModel([[0.5, 0.5], [0.8, 0.5]], [0.12, 0.05], 0.02, shape=(64, 64))
    rng = np.random.default_rng(0)
    jitter = [0.003, 0.003, 0.01]
    heavy = np.array([0.5, 0.5, 0.0]) + rng.normal(scale=jitter, size=(60, 3))
    light = np.array([0.5, 0.5, np.pi]) + rng.normal(scale=jitter, size=(40, 3))
    weights = np.r_[np.full(60, 0.7 / 60), np.full(40, 0.3 / 40)]
    return ContactLikelihood(model), np.vstack([heavy, light]), weights


def _share_near(density, points, centre, radius=0.1):
    return density[np.hypot(*(points - centre).T) < radius].sum() / density.sum()


def test_mode_mixture_sends_the_robot_where_the_light_mode_differs():
    likelihood, particles, weights = _two_mode_belief()
    pts = grid_points([0, 0], [1, 1], (40, 40))
    plain = expected_information_density(likelihood, particles, weights, pts,
                                         rng=np.random.default_rng(1))
    mixed = expected_information_density(likelihood, particles, weights, pts,
                                         rng=np.random.default_rng(1), mode_window=(0.05, 0.1))
    assert np.isclose(mixed.mean(), 1.0) and np.all(mixed >= 0)
    # The light mode's small disc: 2 % of the plain density, 16 % of the mixture.
    assert _share_near(plain, pts, [0.2, 0.5]) < 0.05
    assert _share_near(mixed, pts, [0.2, 0.5]) > 0.1
    # The heavy mode's small disc keeps the larger share.
    assert _share_near(mixed, pts, [0.8, 0.5]) > _share_near(mixed, pts, [0.2, 0.5])


def test_mode_mixture_of_one_mode_is_the_plain_density():
    likelihood, particles, weights = _two_mode_belief()
    one = particles[:60]
    pts = grid_points([0, 0], [1, 1], (24, 24))
    plain = expected_information_density(likelihood, one, np.ones(60), pts,
                                         rng=np.random.default_rng(2))
    mixed = expected_information_density(likelihood, one, np.ones(60), pts,
                                         rng=np.random.default_rng(2), mode_window=(0.05, 0.1))
    np.testing.assert_array_equal(mixed, plain)


def _ring_share(density, points, centre, inner, outer):
    r = np.hypot(*(points - centre).T)
    return density[(r > inner) & (r < outer)].sum() / density.sum()


def test_disagreement_goes_where_the_modes_predict_different_readings():
    likelihood, particles, weights = _two_mode_belief()
    pts = grid_points([0, 0], [1, 1], (40, 40))
    window = (0.05, 0.1)

    def density(beta):
        return expected_information_density(likelihood, particles, weights, pts,
                                             rng=np.random.default_rng(1), mode_window=window,
                                             disagreement=beta)

    mixture, half, split = density(0.0), density(0.5), density(1.0)
    small = _share_near(split, pts, [0.8, 0.5]) + _share_near(split, pts, [0.2, 0.5])
    # Only the small disc, put on opposite sides by the two modes, tells them apart; the
    # edge of the central disc, the same under both, carries no disagreement.
    assert small > 0.9
    assert _ring_share(split, pts, [0.5, 0.5], 0.08, 0.16) < 0.01
    assert _ring_share(mixture, pts, [0.5, 0.5], 0.08, 0.16) > 0.2
    # The heavier the disagreement term, the more time at the small discs.
    shares = [_share_near(d, pts, [0.8, 0.5]) + _share_near(d, pts, [0.2, 0.5])
              for d in (mixture, half, split)]
    assert shares[0] < shares[1] < shares[2]
    np.testing.assert_allclose(half, 0.5 * mixture + 0.5 * split)
    for d in (half, split):
        assert np.isclose(d.mean(), 1.0) and np.all(d >= 0)


def test_disagreement_of_one_mode_changes_nothing():
    likelihood, particles, _ = _two_mode_belief()
    one = particles[:60]
    pts = grid_points([0, 0], [1, 1], (24, 24))

    def density(**kwargs):
        return expected_information_density(likelihood, one, np.ones(60), pts,
                                             rng=np.random.default_rng(2),
                                             mode_window=(0.05, 0.1), **kwargs)

    np.testing.assert_array_equal(density(disagreement=0.7), density())


@pytest.mark.parametrize("kwargs, field", [
    (dict(mode_window=(0.05,)), "mode_window"), (dict(mode_window=(0.05, -1.0)), "mode_window"),
    (dict(mode_window=(0.05, 0.1), mode_share=0.0), "mode_share"),
    (dict(mode_window=(0.05, 0.1), max_modes=0), "max_modes"),
    (dict(mode_window=(0.05, 0.1), disagreement=1.5), "disagreement"),
    (dict(disagreement=0.5), "disagreement")])
def test_mode_mixture_settings_are_checked(kwargs, field):
    likelihood, particles, weights = _two_mode_belief()
    with pytest.raises(ValueError, match=field):
        expected_information_density(likelihood, particles, weights, [[0.5, 0.5]],
                                     rng=np.random.default_rng(0), **kwargs)
