"""The prior restricted to poses that keep the learned environment inside W."""

import numpy as np
import pytest

from ergoloc.localization import ContactLikelihood, ParticleFilter
from ergoloc.localization.prior import BoxPrior, ContainedPrior
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.world.transform import apply

CENTRE = np.array([0.5, 0.5])
LO, HI = np.array([0.0, 0.0, -np.pi]), np.array([1.2, 1.0, np.pi])
SUPPORT = np.array([[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8], [0.5, 0.5]])


@pytest.fixture(scope="module")
def prior():
    return ContainedPrior(LO, HI, SUPPORT, CENTRE, [0, 0], [1.2, 1.2])


def test_membership_matches_moving_the_support(prior):
    rng = np.random.default_rng(0)
    theta = BoxPrior(LO, HI).sample(4000, rng)
    moved = apply(theta, SUPPORT, CENTRE)
    expected = np.all((moved >= 0) & (moved <= 1.2), axis=(1, 2))
    np.testing.assert_array_equal(prior.contains(theta), expected)
    assert 0 < expected.mean() < 1
    # the interior point of the support never decides: only hull vertices are kept
    assert len(prior.support) == 4


def test_density_integrates_to_one(prior):
    rng = np.random.default_rng(1)
    box = BoxPrior(LO, HI)
    theta = box.sample(200_000, rng)
    # E_box[p / p_box] = 1 for a density p supported in the box
    ratio = np.exp(prior.log_pdf(theta) - box.log_pdf(theta))
    assert ratio.mean() == pytest.approx(1.0, abs=0.02)


def test_samples_are_admissible_and_cover_the_set(prior):
    rng = np.random.default_rng(2)
    theta = prior.sample(3000, rng)
    assert theta.shape == (3000, 3) and np.all(prior.contains(theta))
    # the admissible set is symmetric in phi about 0 for this square support
    assert abs(np.mean(theta[:, 2])) < 0.1


def test_impossible_constraint_is_reported():
    big = np.array([[-5.0, -5.0], [5.0, 5.0]])
    with pytest.raises(ValueError, match="prior_lower"):
        ContainedPrior(LO, HI, big, CENTRE, [0, 0], [1.2, 1.2])
    with pytest.raises(ValueError, match="support"):
        ContainedPrior(LO, HI, np.zeros((0, 2)), CENTRE, [0, 0], [1.2, 1.2])
    with pytest.raises(ValueError, match="margin"):
        ContainedPrior(LO, HI, SUPPORT, CENTRE, [0, 0], [1.2, 1.2], margin=-1.0)


def test_filter_keeps_particles_admissible():
    model = SmoothDiscsModel([[0.3, 0.35], [0.68, 0.62]], [0.16, 0.1], 0.01, shape=(32, 32))
    pf = ParticleFilter(ContactLikelihood(model), LO, HI, 300, rng=np.random.default_rng(3),
                        search_box=([0.0, 0.0], [1.2, 1.2]))
    assert isinstance(pf.prior, ContainedPrior)
    assert np.all(pf.prior.contains(pf.particles))
    rng = np.random.default_rng(4)
    for _ in range(40):
        pts = rng.random((1, 2)) * 1.2
        pf.update(pts, rng.random(1) < 0.2)
    assert np.all(pf.prior.contains(pf.particles))
    with pytest.raises(ValueError, match="support_level"):
        ParticleFilter(ContactLikelihood(model), LO, HI, 10, rng=rng, support_level=0.0)
