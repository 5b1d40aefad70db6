"""The compiled kernels of stage 2 compute what their numpy references compute."""

import numpy as np
import pytest

from ergoloc.localization import backends
from ergoloc.localization.eid import expected_information_matrix
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.models import GridModel

pytestmark = pytest.mark.skipif(not backends.HAVE_NUMBA,
                                reason="needs the optional extra 'fast'")


def _model(rng, shape=(23, 31)):
    values = rng.uniform(0.0, 1.0, shape)
    gradient = rng.normal(0.0, 3.0, shape + (2,))
    return GridModel(values, gradient, [0.1, -0.2], [1.1, 0.6])


def _poses_and_points(rng, n_theta=40, n_points=300):
    theta = np.column_stack([rng.uniform(0.2, 1.0, n_theta), rng.uniform(-0.3, 0.7, n_theta),
                             rng.uniform(-np.pi, np.pi, n_theta)])
    # Points well outside the moved domain too, and a few exactly on its corners.
    pts = rng.uniform(-0.5, 1.7, (n_points, 2))
    pts[:4] = [[0.1, -0.2], [1.1, 0.6], [0.1, 0.6], [1.1, -0.2]]
    theta[0] = [0.6, 0.2, 0.0]  # the identity pose: those points map onto the corners
    return theta, pts


@pytest.mark.parametrize("noise", [(0.0, 0.0), (0.03, 0.12)])
@pytest.mark.parametrize("shape", [(23, 31), (1, 5), (4, 1)])
def test_log_prob_and_log_likelihood_match_numpy(noise, shape):
    rng = np.random.default_rng(0)
    model = _model(rng, shape)
    theta, pts = _poses_and_points(rng)
    y = rng.integers(0, 2, len(pts))
    counts = rng.integers(0, 4, len(pts)).astype(float)
    ref, fast = (ContactLikelihood(model, *noise, backend=b) for b in ("numpy", "numba"))
    np.testing.assert_allclose(fast.log_prob(theta, pts, y), ref.log_prob(theta, pts, y),
                               rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(fast.log_likelihood(theta, pts, y, counts),
                               ref.log_likelihood(theta, pts, y, counts), rtol=1e-12)
    # Points outside every moved domain read free space with the false-positive rate.
    far = np.array([[50.0, 50.0]])
    expected = np.log(np.clip(1.0 - noise[0], ref.eps, 1.0 - ref.eps))
    np.testing.assert_allclose(fast.log_prob(theta, far, [0]), expected, rtol=1e-15)


def test_the_single_thread_log_likelihood_gives_the_parallel_numbers():
    rng = np.random.default_rng(2)
    lik = ContactLikelihood(_model(rng), 0.02, 0.1, backend="numba")
    theta, pts = _poses_and_points(rng)
    y = rng.integers(0, 2, len(pts))
    counts = rng.integers(0, 4, len(pts)).astype(float)
    args = (*lik._kernel_args(theta, pts), y, counts, *lik._kernel_model())
    np.testing.assert_array_equal(backends.compiled("log_likelihood_serial")(*args),
                                  backends.compiled("log_likelihood")(*args))
    # A call below the parallel work runs on one thread and still matches numpy.
    small = theta[:1], pts[:5], y[:5], counts[:5]
    assert len(small[0]) * len(small[1]) < backends.PARALLEL_WORK
    ref = ContactLikelihood(lik.model, 0.02, 0.1, backend="numpy")
    np.testing.assert_allclose(lik.log_likelihood(*small), ref.log_likelihood(*small),
                               rtol=1e-13)


@pytest.mark.parametrize("sigma", [None, 0.3])
def test_information_matrix_matches_numpy(sigma):
    rng = np.random.default_rng(1)
    model = _model(rng)
    theta, pts = _poses_and_points(rng, n_theta=150, n_points=200)
    weights = rng.uniform(0.0, 1.0, len(theta))
    ref, fast = (expected_information_matrix(ContactLikelihood(model, 0.02, 0.1, backend=b),
                                             theta, weights, pts, rng=np.random.default_rng(5),
                                             n_samples=60, sigma=sigma)
                 for b in ("numpy", "numba"))
    assert np.any(ref != 0.0)
    np.testing.assert_allclose(fast, ref, rtol=1e-11, atol=1e-12 * np.abs(ref).max())


def test_kernels_refuse_non_finite_points():
    model = _model(np.random.default_rng(2))
    lik = ContactLikelihood(model, backend="numba")
    with pytest.raises(ValueError, match="^X: must be finite"):
        lik.log_likelihood(np.zeros((1, 3)), np.array([[np.nan, 0.0]]), [1])


def test_backend_is_validated():
    model = _model(np.random.default_rng(3))
    with pytest.raises(ValueError, match="^backend: "):
        ContactLikelihood(model, backend="gpu")


def test_inside_mass_matches_numpy():
    from ergoloc.localization.prior import ContainedPrior

    rng = np.random.default_rng(4)
    support = rng.uniform(0.1, 0.9, (50, 2))
    weights = rng.uniform(0.0, 1.0, 50)
    args = ([0.2, 0.2, -np.pi], [1.0, 0.8, np.pi], support, weights, [0.5, 0.5],
            [0.0, 0.0], [1.2, 1.0])
    ref, fast = (ContainedPrior(*args, backend=b) for b in ("numpy", "numba"))
    theta = ref.sample(500, rng)
    theta = np.vstack([theta, rng.uniform([0.2, 0.2, -np.pi], [1.0, 0.8, np.pi], (500, 3))])
    np.testing.assert_allclose(fast.inside_mass(theta), ref.inside_mass(theta), atol=1e-12)
    np.testing.assert_array_equal(fast.contains(theta), ref.contains(theta))
    assert 0 < np.mean(ref.contains(theta)) < 1


def test_results_do_not_depend_on_the_thread_count():
    import numba

    rng = np.random.default_rng(5)
    model = _model(rng)
    theta, pts = _poses_and_points(rng, n_theta=300, n_points=200)
    y = rng.integers(0, 2, len(pts))
    lik = ContactLikelihood(model, 0.02, 0.05, backend="numba")

    def run():
        return (lik.log_likelihood(theta, pts, y),
                expected_information_matrix(ContactLikelihood(model, backend="numba"), theta,
                                            np.ones(len(theta)), pts,
                                            rng=np.random.default_rng(0)))

    threads = numba.get_num_threads()
    try:
        backends.set_threads(1)
        single = run()
    finally:
        numba.set_num_threads(threads)
    for a, b in zip(single, run(), strict=True):
        np.testing.assert_array_equal(a, b)
