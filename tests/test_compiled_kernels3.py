"""The compiled SE(3) kernels compute what their numpy references compute."""

import numpy as np
import pytest

from ergoloc.localization import backends
from ergoloc.localization.eid import expected_information_matrix
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.models import GridModel

pytestmark = pytest.mark.skipif(not backends.HAVE_NUMBA,
                                reason="needs the optional extra 'fast'")


def _case(shape=(7, 9, 11)):
    rng = np.random.default_rng(0)
    model = GridModel(rng.uniform(0.0, 1.0, shape), rng.normal(0.0, 3.0, shape + (3,)),
                      [0.1, -0.2, 0.0], [1.1, 0.6, 0.8])
    axis = rng.normal(size=(30, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    theta = np.column_stack([rng.uniform(0.3, 0.9, (30, 3)),
                             axis * rng.uniform(0.0, np.pi, (30, 1))])
    pts = rng.uniform(-0.3, 1.3, (200, 3))
    return rng, model, theta, pts


@pytest.mark.parametrize("noise", [(0.0, 0.0), (0.03, 0.12)])
def test_log_prob_and_log_likelihood_match_numpy(noise):
    rng, model, theta, pts = _case()
    y = rng.integers(0, 2, len(pts))
    counts = rng.integers(0, 4, len(pts)).astype(float)
    ref, fast = (ContactLikelihood(model, *noise, backend=b) for b in ("numpy", "numba"))
    assert fast.uses_compiled and not ref.uses_compiled
    np.testing.assert_allclose(fast.log_prob(theta, pts, y), ref.log_prob(theta, pts, y),
                               rtol=1e-12, atol=1e-12)
    for poses in (theta, theta[:1]):
        np.testing.assert_allclose(fast.log_likelihood(poses, pts, y, counts),
                                   ref.log_likelihood(poses, pts, y, counts), rtol=1e-11)


@pytest.mark.parametrize("sigma", [None, 0.3])
def test_information_matrix_matches_numpy(sigma):
    rng, model, theta, pts = _case()
    w = rng.uniform(0.1, 1.0, len(theta))
    ref, fast = (ContactLikelihood(model, 0.02, 0.05, backend=b) for b in ("numpy", "numba"))
    args = dict(rng=np.random.default_rng(1), n_samples=100, sigma=sigma)
    expected = expected_information_matrix(ref, theta, w, pts, **args)
    args["rng"] = np.random.default_rng(1)
    got = expected_information_matrix(fast, theta, w, pts, **args)
    assert got.shape == (200, 6, 6)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_inside_mass_matches_numpy():
    from ergoloc.localization.prior3 import SE3Prior

    rng, _, theta, _ = _case()
    support = rng.uniform(0.2, 0.8, (50, 3))
    weights = rng.uniform(0.0, 1.0, 50)
    kw = dict(support=support, weights=weights, centre=[0.5] * 3, search_lower=[0.0] * 3,
              search_upper=[1.0] * 3)
    ref = SE3Prior([0.3] * 3, [0.9] * 3, backend="numpy", **kw)
    fast = SE3Prior([0.3] * 3, [0.9] * 3, backend="numba", **kw)
    np.testing.assert_allclose(fast.inside_mass(theta), ref.inside_mass(theta), atol=1e-12)
    assert 0.0 < ref.inside_mass(theta).mean() < 1.0
