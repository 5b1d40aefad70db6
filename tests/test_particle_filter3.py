"""The SE(3) particle filter against a reference posterior on a reduced problem."""

import numpy as np
import pytest
from scipy import stats

from ergoloc.grids import grid_points
from ergoloc.localization import ContactLikelihood, ParticleFilter
from ergoloc.localization.estimate import mode_estimate
from ergoloc.localization.prior3 import SE3Prior
from ergoloc.localization.resampling import systematic_resample
from ergoloc.models.grid import GridModel
from ergoloc.world.transform3 import rotation_error

LOWER, UPPER, MAX_ANGLE = [0.5] * 3, [0.7] * 3, 0.5
TRUTH = np.array([[0.6, 0.6, 0.6, 0.1, -0.1, 0.2]])


def _blob_model(n: int = 20) -> GridModel:
    """An anisotropic Gaussian bump on a 3-D grid over the unit cube."""
    mu, scale = np.array([0.4, 0.55, 0.5]), np.array([0.08, 0.16, 0.12])
    pts = grid_points(np.zeros(3), np.ones(3), (n, n, n))
    z = (pts - mu) / scale
    p = 0.9 * np.exp(-0.5 * np.sum(z * z, axis=1))
    grad = (-z / scale) * p[:, None]
    return GridModel(p.reshape(n, n, n), grad.reshape(n, n, n, 3), np.zeros(3), np.ones(3))


@pytest.fixture(scope="module")
def problem():
    lik = ContactLikelihood(_blob_model(), false_positive=0.05, false_negative=0.05)
    rng = np.random.default_rng(0)
    pts = 0.6 + 0.4 * (rng.random((60, 3)) - 0.5)
    y = (rng.random(60) < lik.prob_contact(TRUTH, pts)[0]).astype(int)
    ref = SE3Prior(LOWER, UPPER, MAX_ANGLE).sample(200_000, np.random.default_rng(1))
    ll = lik.log_likelihood(ref, pts, y)
    w = np.exp(ll - ll.max())
    return lik, pts, y, ref, w / w.sum()


def _decile_counts(ref_values, ref_w, values, bins: int = 10):
    """Counts of ``values`` and the reference's expected counts in its weighted deciles."""
    order = np.argsort(ref_values)
    edges = ref_values[order][np.searchsorted(np.cumsum(ref_w[order]),
                                              np.arange(1, bins) / bins)]
    expected = np.bincount(np.searchsorted(edges, ref_values), weights=ref_w, minlength=bins)
    observed = np.bincount(np.searchsorted(edges, values), minlength=bins)
    return observed, expected * values.size


def test_filter_matches_the_reference_posterior(problem):
    lik, pts, y, ref, w = problem
    pf = ParticleFilter(lik, LOWER, UPPER, 2000, rng=np.random.default_rng(2),
                        prior_max_angle=MAX_ANGLE, history_cell=0.0, decorrelation=None)
    for k in range(0, len(y), 5):
        pf.update(pts[k:k + 5], y[k:k + 5])
    for _ in range(20):
        pf._random_walk()
    diag = pf.diagnostics()
    assert diag["contact_proposed"] > 0 and diag["mh_proposed"] > 0
    # A thinned equal-weight draw, to weaken the correlation the moves leave.
    sample = pf.particles[systematic_resample(pf.weights, np.random.default_rng(3))[::4]]
    angle = rotation_error(sample, TRUTH)
    columns = [(ref[:, d], sample[:, d]) for d in range(6)]
    columns.append((rotation_error(ref, TRUTH), angle))
    for ref_values, values in columns:
        observed, expected = _decile_counts(ref_values, w, values)
        assert stats.chisquare(observed, expected).pvalue > 1e-3
    mean, cov = pf.estimate()
    assert mean.shape == (6,) and cov.shape == (6, 6)
    np.testing.assert_allclose(mean[:3], w @ ref[:, :3], atol=0.01)


def test_filter_concentrates_with_many_readings(problem):
    lik = problem[0]
    rng = np.random.default_rng(4)
    pts = 0.6 + 0.5 * (rng.random((600, 3)) - 0.5)
    y = (rng.random(600) < lik.prob_contact(TRUTH, pts)[0]).astype(int)
    pf = ParticleFilter(lik, LOWER, UPPER, 1000, rng=np.random.default_rng(5),
                        prior_max_angle=MAX_ANGLE)
    for k in range(0, 600, 20):
        pf.update(pts[k:k + 20], y[k:k + 20])
    mean, _ = pf.estimate()
    assert np.linalg.norm(mean[:3] - TRUTH[0, :3]) < 0.03
    assert rotation_error(mean, TRUTH[0]) < 0.15
    mode, _ = mode_estimate(pf.particles, pf.weights, pf.settings.estimate_window)
    assert mode.shape == (6,)
    # A world that moves is planar: the SE(3) filter has a global kernel but no change test.
    assert "global" in pf.moves and pf.detector is None
    assert pf.change_points == [] and pf.diagnostics()["change_tests"] == 0


def test_planar_only_options_are_refused(problem):
    lik = problem[0]
    with pytest.raises(ValueError, match="jitter_floor"):
        ParticleFilter(lik, LOWER, UPPER, 10, rng=np.random.default_rng(0),
                       jitter_floor=(0.01, 0.01, 0.01))
    with pytest.raises(ValueError, match="prior_max_angle"):
        ParticleFilter(lik, LOWER, UPPER, 10, rng=np.random.default_rng(0), prior_max_angle=4.0)


def test_mode_mixture_density_is_normalized_in_the_prior_measure():
    from ergoloc.localization.se3_search import SE3ModeMixture

    prior = SE3Prior([0.3] * 3, [0.9] * 3)
    mix = SE3ModeMixture(np.array([[0.6, 0.6, 0.6, 0.3, -0.2, 1.4]]), [0.0], (0.1, 0.5),
                         prior, 0.0)
    theta, log_q = mix.sample(1000, np.random.default_rng(6))
    np.testing.assert_allclose(log_q, mix.log_density(theta))
    # E_p[q / p] = the mass of q inside the prior's box (0.9973^3 at 3 sigma per axis).
    draws = prior.sample(200_000, np.random.default_rng(7))
    ratio = np.exp(mix.log_density(draws) - prior.log_pdf(draws))
    assert np.mean(ratio) == pytest.approx(0.992, abs=0.08)


def test_global_search_finds_the_pose(problem):
    from ergoloc.localization.proposals import ContactProposal
    from ergoloc.localization.se3_search import SE3Search

    lik = problem[0]
    rng = np.random.default_rng(7)
    pts = 0.6 + 0.5 * (rng.random((400, 3)) - 0.5)
    y = lik.prob_contact(TRUTH, pts)[0] > 0.5
    prior = SE3Prior(LOWER, UPPER, MAX_ANGLE)
    search = SE3Search(lik, prior, ContactProposal(lik.model, prior), (0.05, 0.1))
    result = search.search(pts, y, np.ones(400), np.random.default_rng(8))
    assert result.modes.shape[1] == 6 and np.allclose(result.modes[0], result.polished)
    # The bump is symmetric under half turns about its axes: any pose as likely as the
    # truth is a correct answer.
    assert result.polished_log_likelihood >= lik.log_likelihood(TRUTH, pts, y)[0] - 1.0
    assert np.all(np.diff(result.mode_log_likelihood) <= 0)
