"""Gaussian-process learner: finite-difference gradient, hyperparameters, bounded samples."""

import numpy as np
import pytest

from ergoloc.models import GPContactModel
from ergoloc.models.gp import FD_RELATIVE_STEP


def disc(n, seed):
    rng = np.random.default_rng(seed)
    X = rng.random((n, 2))
    return X, (np.linalg.norm(X - [0.4, 0.6], axis=1) < 0.2).astype(int)


@pytest.fixture(scope="module")
def model():
    return GPContactModel(max_samples=300).fit(*disc(1500, 0))


def test_gradient_agrees_with_coarser_differences(model):
    pts = np.random.default_rng(1).random((40, 2)) * 0.8 + 0.1
    grad = model.contact_likelihood_gradient(pts)
    h = 20 * FD_RELATIVE_STEP * model.length_scale
    coarse = np.column_stack([(model.contact_likelihood(pts + h * e)
                               - model.contact_likelihood(pts - h * e)) / (2 * h)
                              for e in np.eye(2)])
    np.testing.assert_allclose(grad, coarse, atol=1e-3 * np.abs(coarse).max())
    assert np.abs(grad).max() > 0.5


def test_sample_cap_is_respected(model):
    assert model.n_train_ == 300
    assert model.gpc_.base_estimator_.X_train_.shape == (300, 2)
    assert model.n_samples_seen_ == 1500


def test_fixed_hyperparameters_are_kept(model):
    params = model.gpc_.kernel_.get_params()
    assert params["k1__constant_value"] == pytest.approx(4.0)
    assert params["k2__length_scale"] == pytest.approx(0.1)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_optimised_hyperparameters_stay_in_bounds():
    fitted = GPContactModel(optimize=True, max_samples=150,
                            length_scale_bounds=(0.05, 0.3)).fit(*disc(600, 2))
    length = fitted.gpc_.kernel_.get_params()["k2__length_scale"]
    assert 0.05 <= length <= 0.3
    p = fitted.contact_likelihood(np.array([[0.4, 0.6], [0.95, 0.05]]))
    assert p[0] > 0.5 > p[1]


def test_large_queries_are_blocked_consistently(model):
    pts = np.random.default_rng(3).random((9000, 2))
    p = model.contact_likelihood(pts)
    np.testing.assert_allclose(p[-10:], model.contact_likelihood(pts[-10:]))
