import numpy as np
import pytest

from ergoloc.localization.eid import (
    expected_information_grid,
    expected_information_matrix,
    information_density_from_matrix,
)
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.measurement import model_probability
from ergoloc.world.transform3 import compose_right


class Blob:
    """A smooth 3-D model: an anisotropic Gaussian bump in the unit cube."""

    lower = np.zeros(3)
    upper = np.ones(3)
    centre = np.full(3, 0.5)
    _mu = np.array([0.4, 0.55, 0.5])
    _scale = np.array([0.1, 0.2, 0.15])

    def contact_likelihood(self, points):
        z = (np.asarray(points) - self._mu) / self._scale
        return 0.9 * np.exp(-0.5 * np.sum(z * z, axis=1))

    def contact_likelihood_gradient(self, points):
        z = (np.asarray(points) - self._mu) / self._scale
        return (-z / self._scale) * self.contact_likelihood(points)[:, None]


THETA = np.array([[0.6, 0.55, 0.6, 0.3, -0.2, 1.4]])


def test_likelihood_moves_a_3d_model():
    lik = ContactLikelihood(Blob(), false_positive=0.05, false_negative=0.1)
    assert (lik.dim, lik.pose_dim) == (3, 6)
    pts = np.random.default_rng(0).random((5, 3))
    p = lik.prob_contact(THETA, pts)
    expected = 0.05 + 0.85 * model_probability(Blob(), lik.to_model(THETA, pts)[0])
    np.testing.assert_allclose(p[0], np.clip(expected, 1e-3, 1 - 1e-3))
    y = np.array([1, 0, 1, 0, 0])
    np.testing.assert_allclose(lik.log_likelihood(THETA, pts, y),
                               np.sum(lik.log_prob(THETA, pts, y), axis=1))
    with pytest.raises(ValueError, match=r"theta: must have shape \(P, 6\)"):
        lik.log_prob(np.zeros((1, 3)), pts, y)
    with pytest.raises(ValueError, match=r"points: must have shape \(N, 3\)"):
        lik.log_prob(THETA, pts[:, :2], y)


def test_information_matrix_is_the_fisher_information_of_the_local_perturbation():
    lik = ContactLikelihood(Blob(), false_positive=0.05, false_negative=0.1)
    pts = np.array([[0.55, 0.5, 0.62], [0.7, 0.6, 0.5], [0.5, 0.45, 0.7]])
    m = expected_information_matrix(lik, THETA, [1.0], pts, rng=np.random.default_rng(0),
                                    sigma=0.5)
    eps = 1e-6
    grad = np.empty((3, 6))
    for k in range(6):
        d = np.zeros(6)
        d[k] = eps
        grad[:, k] = (lik.prob_contact(compose_right(THETA, d), pts)[0]
                      - lik.prob_contact(compose_right(THETA, -d), pts)[0]) / (2 * eps)
    np.testing.assert_allclose(m, grad[:, :, None] * grad[:, None, :] / 0.25, atol=1e-7)


def test_regularized_determinant_in_six_dimensions():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(4, 6, 6))
    m = a @ np.swapaxes(a, 1, 2)
    density = information_density_from_matrix(m, 1e-2)
    assert density.mean() == pytest.approx(1.0)
    top = np.trace(m, axis1=1, axis2=2).max()
    raw = [np.linalg.det(x / top + 1e-2 * np.trace(x) / top / 6 * np.eye(6)) for x in m]
    np.testing.assert_allclose(density, np.array(raw) * 4 / np.sum(raw))
    np.testing.assert_array_equal(information_density_from_matrix(np.zeros((3, 6, 6))),
                                  np.ones(3))


def test_eid_grid_in_3d_integrates_to_one():
    lik = ContactLikelihood(Blob())
    rng = np.random.default_rng(2)
    particles = np.column_stack([0.6 + 0.02 * rng.normal(size=(30, 3)),
                                 0.1 * rng.normal(size=(30, 3))])
    grid = expected_information_grid(lik, particles, np.ones(30), [0, 0, 0], [1.2, 1.2, 1.2],
                                     (6, 6, 6), rng=rng, mode_window=(0.05, 0.1))
    assert grid.shape == (6, 6, 6)
    assert np.all(grid >= 0)
    assert grid.sum() * (0.2 ** 3) == pytest.approx(1.0)


def test_se3_estimate_and_modes():
    from ergoloc.localization.estimate import mode_estimate, mode_labels, se3_estimate
    from ergoloc.world.transform3 import rotation_error

    rng = np.random.default_rng(3)
    truth = THETA[0]
    near = compose_right(np.repeat(THETA, 200, axis=0),
                         np.column_stack([0.01 * rng.normal(size=(200, 3)),
                                          0.02 * rng.normal(size=(200, 3))]))
    far = near.copy()
    far[:, :3] += 0.3
    w = np.full(200, 1 / 200)
    mean, cov = se3_estimate(near, w)
    assert np.linalg.norm(mean[:3] - truth[:3]) < 0.005
    assert rotation_error(mean, truth) < 0.01
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), [0.01] * 3 + [0.02] * 3, rtol=0.2)
    both = np.concatenate([near, far])
    weights = np.r_[0.7 * w, 0.3 * w]
    mode, _ = mode_estimate(both, weights, (0.05, 0.1))
    assert np.linalg.norm(mode[:3] - truth[:3]) < 0.005
    labels = mode_labels(both, weights, (0.05, 0.1), min_share=0.05, max_modes=4)
    assert set(labels[:200]) == {0} and set(labels[200:]) == {1}
