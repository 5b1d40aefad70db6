import numpy as np
import pytest

from ergoloc.grids import cell_volume, grid_points
from ergoloc.localization.estimate import circular_mean, circular_resultant, weighted_estimate
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.particle_filter import ParticleFilter
from ergoloc.localization.prior import BoxPrior
from ergoloc.localization.proposals import ContactProposal
from ergoloc.localization.resampling import (
    effective_sample_size,
    normalize_log_weights,
    systematic_resample,
)
from ergoloc.localization.synthetic import SmoothDiscsModel, sweep_path, true_readings
from ergoloc.world.transform import apply, inverse, wrap_angle

LOWER, UPPER = [0.0, 0.0, -np.pi], [1.2, 1.0, np.pi]
THETA = np.array([0.62, 0.48, 2.5])


@pytest.fixture(scope="module")
def model():
    return SmoothDiscsModel([[0.3, 0.35], [0.68, 0.62]], [0.16, 0.1], 0.01, shape=(32, 32))


def run_filter(model, seed, n_steps, n_particles=1000, batch=2, **kwargs):
    pf = ParticleFilter(ContactLikelihood(model), LOWER, UPPER, n_particles,
                        rng=np.random.default_rng(seed), **kwargs)
    x = sweep_path(n_steps)
    y = true_readings(model, THETA, x)
    for k in range(0, n_steps, batch):
        pf.update(x[k:k + batch], y[k:k + batch])
    return pf


# ------------------------------------------------------------------ resampling


def test_normalize_and_ess():
    np.testing.assert_allclose(normalize_log_weights([0.0, np.log(3.0)]), [0.25, 0.75])
    np.testing.assert_allclose(normalize_log_weights([1000.0, 1000.0, -np.inf]), [0.5, 0.5, 0])
    assert effective_sample_size(np.zeros(50)) == pytest.approx(50)
    assert effective_sample_size([0.0, -np.inf, -np.inf]) == pytest.approx(1.0)
    assert effective_sample_size([0.0, 0.0, -1e9, -1e9]) == pytest.approx(2.0)


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [np.inf, 0.0], [-np.inf, -np.inf], []])
def test_normalize_rejects_bad_log_weights(bad):
    with pytest.raises(ValueError, match="^log_weights:"):
        normalize_log_weights(bad)


def test_systematic_resample_counts_are_floor_or_ceil_of_n_w():
    rng = np.random.default_rng(0)
    w = rng.random(37) ** 3
    w /= w.sum()
    for _ in range(50):
        counts = np.bincount(systematic_resample(w, rng), minlength=37)
        assert counts.sum() == 37
        assert np.all(counts >= np.floor(37 * w)) and np.all(counts <= np.ceil(37 * w))
    counts = np.bincount(systematic_resample(w, rng, n=100), minlength=37)
    assert counts.sum() == 100 and np.all(np.abs(counts - 100 * w) < 1)


def test_systematic_resample_is_unbiased():
    rng = np.random.default_rng(1)
    w = np.array([0.5, 0.3, 0.15, 0.05, 0.0])
    total = np.zeros(5)
    trials = 4000
    for _ in range(trials):
        total += np.bincount(systematic_resample(w, rng), minlength=5)
    np.testing.assert_allclose(total / trials, 5 * w, atol=0.03)
    assert total[4] == 0


def test_systematic_resample_bad_weights():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="^weights:"):
        systematic_resample([0.5, 0.6], rng)
    with pytest.raises(ValueError, match="^n:"):
        systematic_resample([0.5, 0.5], rng, n=0)


# -------------------------------------------------------------------- estimate


def test_circular_mean_across_the_seam():
    angles = np.array([np.pi - 0.1, -np.pi + 0.1, np.pi - 0.05, -np.pi + 0.05])
    w = np.full(4, 0.25)
    assert abs(wrap_angle(circular_mean(angles, w) - np.pi)) < 1e-12
    particles = np.column_stack([np.zeros(4), np.ones(4), angles])
    mean, cov = weighted_estimate(particles, w)
    assert abs(wrap_angle(mean[2] - np.pi)) < 1e-12
    assert cov[2, 2] == pytest.approx(np.mean([0.1 ** 2, 0.1 ** 2, 0.05 ** 2, 0.05 ** 2]))
    np.testing.assert_allclose(cov[:2, :2], 0.0, atol=1e-15)


def test_weighted_estimate_matches_hand_computation():
    particles = np.array([[0.0, 1.0, 0.2], [2.0, 3.0, 0.4]])
    mean, cov = weighted_estimate(particles, [0.75, 0.25])
    np.testing.assert_allclose(mean, [0.5, 1.5, circular_mean([0.2, 0.4], [0.75, 0.25])])
    d = particles - mean
    np.testing.assert_allclose(cov, 0.75 * np.outer(d[0], d[0]) + 0.25 * np.outer(d[1], d[1]))


def test_circular_resultant_of_cancelling_angles():
    mean, length = circular_resultant([0.0, np.pi], [0.5, 0.5])
    assert length == pytest.approx(0.0, abs=1e-12) and np.isfinite(mean)


# ----------------------------------------------------------------------- prior


def test_prior_arc_across_the_seam():
    prior = BoxPrior([0, 0, 2.5], [1, 1, 2.5 + 1.5])
    rng = np.random.default_rng(2)
    theta = prior.sample(500, rng)
    assert np.all(prior.contains(theta))
    assert np.all((theta[:, 2] >= -np.pi) & (theta[:, 2] < np.pi))
    assert np.any(theta[:, 2] < 0) and np.any(theta[:, 2] > 2.5)
    assert not prior.contains([[0.5, 0.5, 0.0]])[0]
    assert not prior.contains([[1.5, 0.5, 3.0]])[0]
    assert prior.log_density == pytest.approx(-np.log(1.5))


def test_prior_full_circle_and_validation():
    prior = BoxPrior(LOWER, UPPER)
    assert prior.full_circle and np.all(prior.contains([[0.5, 0.5, a] for a in (-3.14, 0, 3.1)]))
    with pytest.raises(ValueError, match="^prior_upper: angle range"):
        BoxPrior([0, 0, 0], [1, 1, 7.0])
    with pytest.raises(ValueError, match="^prior_upper:"):
        BoxPrior([0, 0, 0], [1, 0, 1])
    with pytest.raises(ValueError, match="^prior_lower:"):
        BoxPrior([0, 0], [1, 1])


# ------------------------------------------------------------------- proposals


def test_contact_proposals_put_the_contact_on_the_object(model):
    prior = BoxPrior(LOWER, UPPER)
    prop = ContactProposal(model, prior)
    rng = np.random.default_rng(3)
    contact = np.array([0.4, 0.7])
    theta, log_q = prop.sample(contact, 400, rng)
    s_bar = inverse(theta, contact[None], model.centre)[:, 0]
    assert np.all(np.isfinite(log_q))
    assert np.mean(model.contact_likelihood(s_bar) > 0.5) > 0.85
    np.testing.assert_allclose(apply(theta[0], s_bar[:1], model.centre)[0], contact)
    np.testing.assert_allclose(prop.log_point_density(theta, contact), log_q)
    np.testing.assert_allclose(prop.log_density(theta, contact), log_q - np.log(2 * np.pi))


def test_contact_proposal_density_is_normalized(model):
    prop = ContactProposal(model, BoxPrior(LOWER, UPPER))
    # The identity pose (t = c_P, phi = 0) maps each contact to itself in P.
    identity = np.array([[model.centre[0], model.centre[1], 0.0]])
    centres = grid_points(model.lower, model.upper, model.shape)
    q = np.array([np.exp(prop.log_point_density(identity, c)[0]) for c in centres])
    assert np.sum(q) * cell_volume(model.lower, model.upper, model.shape) == pytest.approx(1.0)
    np.testing.assert_allclose(q / q.max(), model.values.reshape(-1) / model.values.max())


def test_contact_proposal_on_empty_model():
    empty = SmoothDiscsModel([[5.0, 5.0]], [0.1], 0.01, shape=(8, 8))
    prop = ContactProposal(empty, BoxPrior(LOWER, UPPER))
    assert not prop.available
    with pytest.raises(ValueError, match="^model:"):
        prop.sample_model_points(3, np.random.default_rng(0))


# ---------------------------------------------------------------------- filter


def test_filter_converges_on_scripted_trajectory(model):
    pf = run_filter(model, seed=0, n_steps=900)
    est, cov = pf.estimate()
    assert np.linalg.norm(est[:2] - THETA[:2]) < 0.02
    assert abs(wrap_angle(est[2] - THETA[2])) < 0.05
    assert np.all(np.linalg.eigvalsh(cov) >= -1e-15)
    diag = pf.diagnostics()
    true_ll = pf.history_log_likelihood(THETA[None])[0]
    assert diag["history_ll_best"] >= true_ll - 2.0
    assert diag["resamples"] > 0 and 0.05 < diag["mh_acceptance"] < 0.9
    assert diag["contact_proposed"] > 0 and diag["n_invalid"] == 0


def test_filter_is_deterministic(model):
    a = run_filter(model, seed=7, n_steps=200, n_particles=200)
    b = run_filter(model, seed=7, n_steps=200, n_particles=200)
    np.testing.assert_array_equal(a.particles, b.particles)
    np.testing.assert_array_equal(a.log_weights, b.log_weights)
    c = run_filter(model, seed=8, n_steps=200, n_particles=200)
    assert not np.array_equal(a.particles, c.particles)


def test_cached_history_likelihood_matches_recomputation(model):
    pf = run_filter(model, seed=1, n_steps=300, n_particles=200, history_cell=0.0,
                    decorrelation=None)
    h = pf.history
    assert h.n_readings == 300
    x = sweep_path(300)
    raw = pf.likelihood.log_likelihood(pf.particles, x, true_readings(model, THETA, x))
    np.testing.assert_allclose(pf.history_log_likelihood(pf.particles), raw, rtol=1e-9)
    assert pf.diagnostics()["history_ll_best"] == pytest.approx(np.max(raw), rel=1e-9)
    contacts = pf.history_log_likelihood(pf.particles, readings=True)
    free = pf.history_log_likelihood(pf.particles, readings=False)
    np.testing.assert_allclose(contacts + free, raw, rtol=1e-9)


def test_uninformative_readings_do_not_resample(model):
    pf = ParticleFilter(ContactLikelihood(model), [0.2, 0.2, -np.pi], [0.3, 0.3, np.pi], 300,
                        rng=np.random.default_rng(0))
    far = np.column_stack([np.full(20, 3.0), np.linspace(0, 1, 20)])
    pf.update(far, np.zeros(20))
    assert pf.ess == pytest.approx(300)
    assert pf.diagnostics()["resamples"] == 0


def test_resampling_triggered_below_threshold(model):
    pf = ParticleFilter(ContactLikelihood(model), LOWER, UPPER, 500,
                        rng=np.random.default_rng(0), resample_threshold=0.5)
    before = pf.particles
    pf.update([[0.6, 0.5]], [1])
    d = pf.diagnostics()
    assert d["resamples"] == 1 and d["collapse_recoveries"] == 0
    assert pf.ess == pytest.approx(500)
    assert len(np.unique(pf.particles, axis=0)) < 500
    assert not np.array_equal(before, pf.particles)
    s_bar = inverse(pf.particles, np.array([[0.6, 0.5]]), model.centre)[:, 0]
    assert np.mean(model.contact_likelihood(s_bar) > 0.5) > 0.8


def test_collapse_when_every_particle_contradicts_a_contact(model):
    # Prior box keeps every pose far from the contact, so no particle explains it.
    pf = ParticleFilter(ContactLikelihood(model), [0.0, 0.0, -0.1], [0.1, 0.1, 0.1], 200,
                        rng=np.random.default_rng(0))
    pf.update([[1.1, 0.9]], [1])
    d = pf.diagnostics()
    assert d["collapse_recoveries"] == 1
    assert np.all(np.isfinite(pf.log_weights)) and 1.0 <= pf.ess <= 200
    assert np.all(BoxPrior([0.0, 0.0, -0.1], [0.1, 0.1, 0.1]).contains(pf.particles))
    est, cov = pf.estimate()
    assert np.all(np.isfinite(est)) and np.all(np.isfinite(cov))


def test_recovery_finds_poses_explaining_the_contact(model):
    # Few particles: the first contact is contradicted by all of them; recovery draws
    # contact-set candidates, so afterwards some particle explains the contact.
    pf = ParticleFilter(ContactLikelihood(model), LOWER, UPPER, 8,
                        rng=np.random.default_rng(1), proposal_fraction=0.5)
    contact = np.array([[0.95, 0.15]])
    before = ContactLikelihood(model).log_prob(pf.particles, contact, [1])
    assert np.all(before <= np.log(1e-3) + 1e-9)
    pf.update(contact, [1])
    d = pf.diagnostics()
    assert d["collapse_recoveries"] == 1 and d["recovery_acceptance"] > 0
    assert d["history_ll_best"] > np.log(0.5)


def test_nan_model_never_crashes():
    class Broken(SmoothDiscsModel):
        def contact_likelihood(self, points):
            return np.full(len(points), np.nan)

    broken = Broken([[0.5, 0.5]], [0.2], 0.01, shape=(8, 8))
    pf = ParticleFilter(ContactLikelihood(broken), LOWER, UPPER, 50,
                        rng=np.random.default_rng(0))
    pf.update([[0.5, 0.5], [0.6, 0.6]], [1, 0])
    d = pf.diagnostics()
    assert d["collapse_recoveries"] == 1
    assert np.all(np.isfinite(pf.weights)) and np.isfinite(pf.ess)
    invalid = ~np.isfinite(pf.history_log_likelihood(pf.particles))
    assert d["n_invalid"] == np.sum(invalid) and np.all(pf.weights[invalid] == 0)


def test_partially_nan_model_drops_bad_particles(model):
    class HalfBroken(SmoothDiscsModel):
        def contact_likelihood(self, points):
            p = super().contact_likelihood(points)
            return np.where(points[:, 0] > 0.5, np.nan, p)

    half = HalfBroken(model.centres, model.radii, model.width, shape=(16, 16))
    pf = ParticleFilter(ContactLikelihood(half), LOWER, UPPER, 300,
                        rng=np.random.default_rng(1), mh_steps=0, proposal_fraction=0.0,
                        resample_threshold=0.01)
    pf.update([[0.6, 0.5]], [0])
    assert pf.diagnostics()["collapse_recoveries"] == 0
    invalid = ~np.isfinite(pf.history_log_likelihood(pf.particles))
    assert 0 < pf.diagnostics()["n_invalid"] == np.sum(invalid)
    assert np.all(pf.weights[invalid] == 0) and np.all(pf.weights[~invalid] > 0)


def test_empty_update_is_a_no_op(model):
    pf = ParticleFilter(ContactLikelihood(model), LOWER, UPPER, 20, rng=np.random.default_rng(0))
    before = pf.particles
    pf.update(np.zeros((0, 2)), [])
    np.testing.assert_array_equal(pf.particles, before)
    assert pf.diagnostics()["updates"] == 0


def test_mh_budget_bounds_the_sweeps(model):
    budgets = {}
    for budget in (1, 10**9):
        pf = run_filter(model, seed=2, n_steps=200, n_particles=200, mh_steps=4,
                        mh_budget=budget, proposal_fraction=0.0)
        d = pf.diagnostics()
        budgets[budget] = d["resamples"], d["mh_proposed"]
    resamples, proposed = budgets[1]
    assert proposed == resamples * 200
    resamples, proposed = budgets[10**9]
    assert proposed == resamples * 4 * 200


@pytest.mark.parametrize("kwargs,field", [
    (dict(n_particles=1), "n_particles"),
    (dict(resample_threshold=0.0), "resample_threshold"),
    (dict(proposal_fraction=1.5), "proposal_fraction"),
    (dict(mh_steps=-1), "mh_steps"),
    (dict(jitter_scale=0.0), "jitter_scale"),
    (dict(jitter_floor=[0.1, 0.1, 0.0]), "jitter_floor"),
    (dict(mh_budget=0), "mh_budget"),
    (dict(history_cell=-0.1), "history_cell"),
    (dict(decorrelation=0.0), "decorrelation"),
    (dict(global_sweeps=-1), "global_sweeps"),
    (dict(global_resolution=(0.01,)), "global_resolution"),
    (dict(global_std=(0.01, 0.0)), "global_std"),
    (dict(global_first=0), "global_first"),
    (dict(global_margin=0.0), "global_margin"),
    (dict(estimate_margin=-1.0), "estimate_margin"),
    (dict(bogus=1), "bogus"),
])
def test_bad_filter_parameters(model, kwargs, field):
    args = dict(n_particles=10, rng=np.random.default_rng(0)) | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        ParticleFilter(ContactLikelihood(model), LOWER, UPPER, **args)


def test_bad_filter_inputs(model):
    with pytest.raises(ValueError, match="^rng:"):
        ParticleFilter(ContactLikelihood(model), LOWER, UPPER, 10, rng=0)
    with pytest.raises(ValueError, match="^likelihood:"):
        ParticleFilter(model, LOWER, UPPER, 10, rng=np.random.default_rng(0))
    pf = ParticleFilter(ContactLikelihood(model), LOWER, UPPER, 10, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="^points:"):
        pf.update([[np.nan, 0.0]], [0])
    with pytest.raises(ValueError, match="^readings:"):
        pf.update([[0.0, 0.0]], [3])


def test_the_estimate_is_the_mean_unless_the_history_contradicts_it(model):
    switched = []
    for n_steps in (40, 120, 400):
        pf = run_filter(model, seed=3, n_steps=n_steps, n_particles=300)
        est, cov = pf.estimate()
        mean = weighted_estimate(pf.particles, pf.weights)
        ll = pf.history_log_likelihood(np.vstack([est, mean[0]]))
        assert ll[0] >= ll[1]
        if not np.array_equal(est, mean[0]):
            assert ll[0] > ll[1] + pf.settings.estimate_margin
        found = getattr(pf.moves.get("global"), "result", None)
        if found is not None:
            best = pf.history_log_likelihood(found.polished[None])[0]
            assert ll[0] >= best - pf.settings.estimate_margin
        pf.settings = pf.settings.updated(estimate_margin=np.inf)
        for got, expected in zip(pf.estimate(), mean, strict=True):
            np.testing.assert_array_equal(got, expected)
        switched.append(not np.array_equal(est, mean[0]))
    # 400 readings leave this belief split, its mean some 70 nats worse than a mode.
    assert switched == [False, False, True]
