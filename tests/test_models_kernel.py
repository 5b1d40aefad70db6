"""Online kernel learner: counters, smoothing formula, analytic gradient, box handling."""

import numpy as np
import pytest

from ergoloc.grids import grid_points
from ergoloc.models import KernelContactModel

LO, HI = np.zeros(2), np.ones(2)


def disc(n, seed):
    rng = np.random.default_rng(seed)
    X = rng.random((n, 2))
    return X, (np.linalg.norm(X - 0.5, axis=1) < 0.25).astype(int)


def direct_posterior(model, points):
    """(a + K) / (a + b + N) and its gradient from explicit Gaussian sums over cell centres."""
    centres = grid_points(model.lower_, model.upper_, model.shape_)
    n, k = model.counts_.reshape(-1), model.contacts_.reshape(-1)
    h = model.bandwidth
    diff = points[:, None, :] - centres[None]
    w = np.exp(-np.sum(diff**2, axis=2) / (2 * h * h))
    dw = -diff / h**2 * w[..., None]
    N, K = w @ n, w @ k
    dN, dK = np.einsum("ijd,j->id", dw, n), np.einsum("ijd,j->id", dw, k)
    num, den = model.prior_a + K, model.prior_a + model.prior_b + N
    return num / den, (dK * den[:, None] - num[:, None] * dN) / den[:, None] ** 2


@pytest.fixture(scope="module")
def model():
    return KernelContactModel(LO, HI, shape=(40, 40), bandwidth=0.05).fit(*disc(3000, 0))


def test_counters_hold_every_sample(model):
    assert model.counts_.sum() == 3000
    assert model.contacts_.sum() == model.n_contacts_seen_
    assert np.all(model.contacts_ <= model.counts_)


def test_samples_land_in_their_cell():
    m = KernelContactModel(LO, [2.0, 1.0], shape=(4, 8)).fit(
        np.array([[0.1, 0.1], [1.9, 0.9], [2.0, 1.0], [0.3, 0.6]]), [1, 0, 0, 1])
    expected = np.zeros((4, 8))
    expected[0, 0] = expected[3, 7] = 1
    expected[3, 7] += 1  # the upper corner belongs to the last cell
    expected[2, 1] = 1  # x = 0.3 -> column 1, y = 0.6 -> row 2
    np.testing.assert_array_equal(m.counts_, expected)
    assert m.contacts_[0, 0] == 1 and m.contacts_[2, 1] == 1


def test_cell_centre_values_follow_the_kernel_formula(model):
    centres = grid_points(LO, HI, (40, 40))[::13]
    p, grad = direct_posterior(model, centres)
    np.testing.assert_allclose(model.contact_likelihood(centres), p, atol=2e-3)
    np.testing.assert_allclose(model.contact_likelihood_gradient(centres), grad,
                               atol=2e-3 * np.abs(grad).max())


def test_gradient_matches_finite_differences():
    model = KernelContactModel(LO, HI, shape=(100, 100), bandwidth=0.05).fit(*disc(3000, 0))
    pts = np.random.default_rng(1).random((200, 2)) * 0.8 + 0.1
    grad = model.contact_likelihood_gradient(pts)
    h = 1e-4

    def differences(fn):
        return np.column_stack([(fn(pts + h * e) - fn(pts - h * e)) / (2 * h) for e in np.eye(2)])

    # of the smoothed estimator itself: equal up to interpolation error O(cell^2)
    exact = differences(lambda q: direct_posterior(model, q)[0])
    np.testing.assert_allclose(grad, exact, atol=0.02 * np.abs(exact).max())
    # of the interpolated p: a cell-wise slope, equal up to O(cell * p'') (cell 0.01, h 0.05)
    slope = differences(model.contact_likelihood)
    np.testing.assert_allclose(grad, slope, atol=0.08 * np.abs(slope).max())
    assert np.corrcoef(grad.ravel(), slope.ravel())[0, 1] > 0.995


def test_partial_fit_one_by_one_equals_batch(model):
    X, y = disc(3000, 0)
    online = KernelContactModel(LO, HI, shape=(40, 40), bandwidth=0.05)
    for start in range(0, 3000, 1):
        online.partial_fit(X[start:start + 1], y[start:start + 1])
    np.testing.assert_array_equal(online.counts_, model.counts_)
    pts = np.random.default_rng(2).random((50, 2))
    np.testing.assert_allclose(online.contact_likelihood(pts), model.contact_likelihood(pts),
                               rtol=1e-12)


def test_fit_resets_partial_fit_accumulates():
    X, y = disc(200, 3)
    m = KernelContactModel(LO, HI).fit(X, y)
    m.partial_fit(X, y)
    assert m.n_samples_seen_ == 400 and m.counts_.sum() == 400
    m.fit(X, y)
    assert m.n_samples_seen_ == 200 and m.counts_.sum() == 200


def test_first_contact_ends_the_background():
    m = KernelContactModel(LO, HI).fit(np.random.default_rng(4).random((30, 2)), np.zeros(30))
    assert m.background_ == pytest.approx(0.1 / 31)
    m.partial_fit([[0.5, 0.5]], [1])
    assert m.background_ is None
    p = m.contact_likelihood(np.array([[0.5, 0.5], [0.0, 1.0]]))
    assert p[0] > 0.3 and p[1] <= 0.1


def test_prior_mean_far_from_data():
    m = KernelContactModel(LO, HI, bandwidth=0.02, prior_a=0.2, prior_b=0.8).fit(
        [[0.1, 0.1], [0.12, 0.1]], [1, 0])
    assert m.contact_likelihood([[0.9, 0.9]])[0] == pytest.approx(0.2, abs=1e-6)


def test_outside_samples_raise_or_are_dropped():
    X = np.array([[0.5, 0.5], [1.2, 0.5]])
    with pytest.raises(ValueError, match="^X:"):
        KernelContactModel(LO, HI).fit(X, [1, 0])
    m = KernelContactModel(LO, HI, outside="ignore").fit(X, [1, 0])
    assert m.n_ignored_ == 1 and m.counts_.sum() == 1


def test_queries_outside_the_box_raise(model):
    with pytest.raises(ValueError, match="^X:"):
        model.contact_likelihood([[1.01, 0.5]])
    with pytest.raises(ValueError, match="^X:"):
        model.contact_likelihood_gradient([[0.5, -0.01]])


def test_three_dimensional_gradient():
    rng = np.random.default_rng(5)
    X = rng.random((4000, 3))
    y = (np.linalg.norm(X - 0.5, axis=1) < 0.3).astype(int)
    m = KernelContactModel(np.zeros(3), np.ones(3), shape=(20, 20, 20), bandwidth=0.08).fit(X, y)
    centres = grid_points(np.zeros(3), np.ones(3), (20, 20, 20))[::97]
    p, grad = direct_posterior(m, centres)
    np.testing.assert_allclose(m.contact_likelihood(centres), p, atol=2e-3)
    np.testing.assert_allclose(m.contact_likelihood_gradient(centres), grad,
                               atol=2e-3 * np.abs(grad).max())
