"""Global pose proposals on a grid, and the filter's global moves."""

import numpy as np
import pytest

from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.particle_filter import ParticleFilter
from ergoloc.localization.pose_grid import PoseGridProposal
from ergoloc.localization.prior import BoxPrior
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.world.transform import apply, inverse, wrap_angle

LOWER, UPPER = [0.0, 0.0, -np.pi], [1.2, 1.0, np.pi]
THETA = np.array([0.62, 0.48, 2.5])


@pytest.fixture(scope="module")
def model():
    return SmoothDiscsModel([[0.3, 0.35], [0.68, 0.62]], [0.16, 0.1], 0.01, shape=(32, 32))


def contacts_of(model, theta, n, rng):
    """``n`` search-space points on the model's discs moved by ``theta``."""
    inside = np.zeros((0, 2))
    while inside.shape[0] < n:
        s = rng.uniform(0.0, 1.0, (4000, 2))
        inside = np.vstack([inside, s[model.contact_likelihood(s) > 0.5]])
    return apply(theta, inside[:n], model.centre)


@pytest.mark.parametrize("angles", [(-np.pi, np.pi), (2.5, 4.0), (-3.5, -2.0), (0.0, 2 * np.pi)],
                         ids=["full", "across-pi", "unwrapped", "full-from-0"])
def test_density_is_normalized_and_matches_the_samples(model, angles):
    rng = np.random.default_rng(0)
    prior = BoxPrior([0.0, 0.0, angles[0]], [1.2, 1.0, angles[1]])
    grid = PoseGridProposal(prior, (12, 10, 16))
    grid.fit(ContactLikelihood(model), contacts_of(model, THETA, 20, rng), np.ones(20), rng)
    assert grid.available
    # Piecewise constant: the cell masses sum to one.
    cell = 1.2 / 12 * 1.0 / 10 * prior.angle_width / 16
    assert np.sum(np.exp(grid.log_density(grid.centres()))) * cell == pytest.approx(1.0)
    theta, log_q = grid.sample(500, rng)
    np.testing.assert_allclose(grid.log_density(theta), log_q)
    assert np.all(prior.contains(theta))
    assert np.all((theta[:, 2] >= -np.pi) & (theta[:, 2] < np.pi))
    outside = np.array([[1.5, 0.5, angles[0] + 0.1], [0.5, 0.5, angles[0] - 0.1]])
    expected = [True, not prior.full_circle]
    np.testing.assert_array_equal(np.isneginf(grid.log_density(outside)), expected)


def test_proposals_concentrate_near_the_true_pose(model):
    rng = np.random.default_rng(1)
    grid = PoseGridProposal(BoxPrior(LOWER, UPPER), (24, 20, 32))
    grid.fit(ContactLikelihood(model), contacts_of(model, THETA, 30, rng), np.ones(30), rng)
    theta, _ = grid.sample(2000, rng)
    near = (np.linalg.norm(theta[:, :2] - THETA[:2], axis=1) < 0.1) & (
        np.abs(wrap_angle(theta[:, 2] - THETA[2])) < 0.3)
    # The near set is under 1 % of the box; the proposal puts most of its mass there.
    assert np.mean(near) > 0.5


def test_without_contacts_there_is_nothing_to_propose(model):
    grid = PoseGridProposal(BoxPrior(LOWER, UPPER), (4, 4, 4))
    grid.fit(ContactLikelihood(model), np.zeros((0, 2)), np.zeros(0), np.random.default_rng(0))
    assert not grid.available
    with pytest.raises(ValueError, match="^fit:"):
        grid.sample(3, np.random.default_rng(0))


def test_the_contact_subset_is_capped(model):
    rng = np.random.default_rng(2)
    points = contacts_of(model, THETA, 40, rng)
    full = PoseGridProposal(BoxPrior(LOWER, UPPER), (6, 5, 8), max_contacts=40)
    capped = PoseGridProposal(BoxPrior(LOWER, UPPER), (6, 5, 8), max_contacts=5)
    lik = ContactLikelihood(model)
    full.fit(lik, points, np.ones(40), rng)
    capped.fit(lik, points, np.ones(40), rng)
    centres = full.centres()
    # Five contacts score a flatter (higher-entropy) cell distribution than forty.
    p_full, p_capped = np.exp(full.log_density(centres)), np.exp(capped.log_density(centres))
    assert -np.sum(p_capped * np.log(p_capped + 1e-300)) > -np.sum(p_full * np.log(p_full + 1e-300))


@pytest.mark.parametrize("kwargs, field", [({"shape": (4, 4)}, "shape"),
                                           ({"shape": (4, 0, 4)}, "shape"),
                                           ({"shape": (4, 4, 4), "max_contacts": 0},
                                            "max_contacts")])
def test_bad_grid_parameters(kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        PoseGridProposal(BoxPrior(LOWER, UPPER), **kwargs)


def test_global_moves_find_a_mode_local_moves_miss(model):
    """Few particles, no contact-set moves: only the global moves reach the true pose."""
    rng = np.random.default_rng(3)
    contacts = contacts_of(model, THETA, 8, rng)
    free = rng.uniform([0.0, 0.0], [1.2, 1.0], (100, 2))
    free = free[model.contact_likelihood(inverse(THETA[None], free, model.centre)[0]) < 0.5]
    points = np.vstack([free, contacts])
    readings = np.r_[np.zeros(len(free), dtype=int), np.ones(8, dtype=int)]
    lik = ContactLikelihood(model, false_positive=0.01)  # no reading at the floor: no recovery
    ll_true = lik.log_likelihood(THETA[None], points, readings)[0]
    found = {}
    for sweeps in (0, 3):
        pf = ParticleFilter(lik, LOWER, UPPER, 40, rng=np.random.default_rng(4),
                            global_sweeps=sweeps, proposal_fraction=0.0)
        pf.update(points, readings)
        d = pf.diagnostics()
        assert d["global_moves"] == (1 if sweeps else 0)
        if sweeps:
            assert 0 < d["global_acceptance"] < 1
        else:
            assert np.isnan(d["global_acceptance"])
        found[sweeps] = d["history_ll_best"]
    # Seeds 0-5 of the filter: within 0.3 nat of the truth with them, 8-26 nats short without.
    assert found[3] > ll_true - 2.0
    assert found[0] < ll_true - 5.0


def test_global_moves_follow_the_doubling_schedule(model):
    rng = np.random.default_rng(5)
    points = contacts_of(model, THETA, 40, rng)
    pf = ParticleFilter(ContactLikelihood(model), LOWER, UPPER, 200, rng=np.random.default_rng(6))
    counts = []
    for k in range(0, 40, 4):
        pf.update(points[k:k + 4], np.ones(4, dtype=int))
        counts.append(pf.diagnostics()["global_moves"])
    # 8, 16 and 32 contacts reached after the 2nd, 4th and 8th batch.
    assert counts == [0, 1, 1, 2, 2, 2, 2, 3, 3, 3]
