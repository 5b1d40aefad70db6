"""The prior restricted to poses that keep the learned environment inside W."""

import numpy as np
import pytest

from ergoloc.localization import ContactLikelihood, ParticleFilter
from ergoloc.localization.prior import BoxPrior, ContainedPrior, environment_support
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.world.transform import apply

CENTRE = np.array([0.5, 0.5])
LO, HI = np.array([0.0, 0.0, -np.pi]), np.array([1.2, 1.0, np.pi])
SUPPORT = np.array([[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8], [0.5, 0.5]])
WEIGHTS = np.ones(5)


@pytest.fixture(scope="module")
def prior():
    return ContainedPrior(LO, HI, SUPPORT, WEIGHTS, CENTRE, [0, 0], [1.2, 1.2], min_mass=1.0)


def test_membership_matches_moving_the_support(prior):
    rng = np.random.default_rng(0)
    theta = BoxPrior(LO, HI).sample(4000, rng)
    moved = apply(theta, SUPPORT, CENTRE)
    expected = np.all((moved >= 0) & (moved <= 1.2), axis=(1, 2))
    np.testing.assert_array_equal(prior.contains(theta), expected)
    assert 0 < expected.mean() < 1


def test_small_spurious_mass_does_not_veto_a_pose():
    # a faint blob in the corner of P: the true pose moves it out of W, the objects stay in
    support = np.vstack([SUPPORT, [[0.02, 0.98]]])
    weights = np.append(WEIGHTS, 0.3)
    theta = np.array([[0.5, 0.6, -1.1]])
    assert not ContainedPrior(LO, HI, support, weights, CENTRE, [0, 0], [1.2, 1.2],
                              min_mass=1.0).contains(theta)[0]
    lenient = ContainedPrior(LO, HI, support, weights, CENTRE, [0, 0], [1.2, 1.2], min_mass=0.9)
    assert lenient.contains(theta)[0]
    assert lenient.inside_mass(theta)[0] == pytest.approx(5 / 5.3)


def test_environment_support_weights_the_contrast():
    values = np.full((8, 8), 0.1)
    values[2:4, 5:7] = 0.9
    values[6, 0] = 0.4  # below half the contrast: not part of the environment
    pts, w = environment_support(values, [0, 0], [1, 1], level=0.5, cells=8)
    assert pts.shape == (4, 2)
    np.testing.assert_allclose(w, 0.8)
    assert np.all((pts[:, 0] > 0.6) & (pts[:, 0] < 0.9) & (pts[:, 1] > 0.25) & (pts[:, 1] < 0.5))
    pooled, wp = environment_support(values, [0, 0], [1, 1], level=0.5, cells=1)
    np.testing.assert_allclose(pooled, [[0.75, 0.375]])
    np.testing.assert_allclose(wp, [3.2])
    empty, _ = environment_support(np.full((4, 4), 0.2), [0, 0], [1, 1])
    assert empty.shape == (0, 2)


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
        ContainedPrior(LO, HI, big, [1, 1], CENTRE, [0, 0], [1.2, 1.2], min_mass=1.0)
    with pytest.raises(ValueError, match="support"):
        ContainedPrior(LO, HI, np.zeros((0, 2)), [], CENTRE, [0, 0], [1.2, 1.2])
    with pytest.raises(ValueError, match="weights"):
        ContainedPrior(LO, HI, SUPPORT, np.zeros(5), CENTRE, [0, 0], [1.2, 1.2])
    with pytest.raises(ValueError, match="margin"):
        ContainedPrior(LO, HI, SUPPORT, WEIGHTS, CENTRE, [0, 0], [1.2, 1.2], margin=-1.0)
    with pytest.raises(ValueError, match="min_mass"):
        ContainedPrior(LO, HI, SUPPORT, WEIGHTS, CENTRE, [0, 0], [1.2, 1.2], min_mass=0.0)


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
