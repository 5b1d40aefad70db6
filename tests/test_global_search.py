"""Branch and bound over the pose box: against brute force, admissible bounds, both kernels."""

import math

import numpy as np
import pytest

from ergoloc.localization import backends
from ergoloc.localization.global_search import GlobalSearch, _BoundReadings
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.prior import BoxPrior
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.models import GridModel
from ergoloc.world.transform import apply

THETA = np.array([0.55, 0.5, 2.2])
BACKENDS = ["numpy"] + (["numba"] if backends.HAVE_NUMBA else [])


@pytest.fixture(scope="module")
def model():
    discs = SmoothDiscsModel([[0.3, 0.35], [0.68, 0.62], [0.7, 0.25]], [0.14, 0.09, 0.05], 0.01)
    return GridModel.from_estimator(discs, [0, 0], [1, 1], (32, 32))


def readings(model, theta, n, rng, fp=0.0):
    """``n`` readings at random points of W under the moved model."""
    lik = ContactLikelihood(model)
    x = rng.uniform(0.0, 1.1, (n, 2))
    p = lik.prob_contact(theta[None], x)[0]
    y = rng.random(n) < np.clip(p + fp, 0, 1)
    # Add contacts so that the problem is well posed.
    s = rng.uniform(0, 1, (4000, 2))
    inside = s[model.contact_likelihood(s) > 0.6][: n // 5]
    return np.vstack([x, apply(theta, inside, model.centre)]), np.r_[y, np.ones(len(inside),
                                                                                   bool)]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_search_matches_brute_force_on_the_leaf_grid(model, backend, seed):
    rng = np.random.default_rng(seed)
    x, y = readings(model, THETA, 60, rng)
    lik = ContactLikelihood(model, false_positive=0.01, false_negative=0.05)
    prior = BoxPrior([0.35, 0.3, -np.pi], [0.75, 0.7, np.pi])
    search = GlobalSearch(lik, prior, resolution=(0.02, math.radians(4.0)), epsilon=0.0,
                          backend=backend)
    result = search.search(x, y)
    grid = search.grid_poses(x)
    grid = grid[prior.contains(grid)]
    brute = lik.log_likelihood(grid, x, y)
    assert result.certified and result.bound_gap <= 0.0
    assert result.log_likelihood == pytest.approx(brute.max(), abs=1e-9)
    np.testing.assert_allclose(result.theta, grid[np.argmax(brute)], atol=1e-12)
    # Far fewer exact evaluations than brute force.
    assert result.leaves < 0.2 * len(grid)
    assert result.polished_log_likelihood >= result.log_likelihood
    np.testing.assert_allclose(result.modes[0], result.polished)


@pytest.mark.parametrize("backend", BACKENDS)
def test_search_finds_the_true_pose_on_a_full_prior_box(model, backend):
    rng = np.random.default_rng(5)
    x, y = readings(model, THETA, 300, rng)
    lik = ContactLikelihood(model)
    search = GlobalSearch(lik, BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi]),
                          backend=backend)
    result = search.search(x, y)
    assert result.certified
    assert np.linalg.norm(result.polished[:2] - THETA[:2]) < 0.02
    assert abs(result.polished[2] - THETA[2]) < math.radians(2.0)
    truth = lik.log_likelihood(THETA[None], x, y)[0]
    assert result.polished_log_likelihood >= truth - 1e-9


def test_node_bounds_hold_over_the_whole_node(model):
    """Every pose sampled inside a node scores at most the node's bound (continuum, not grid)."""
    rng = np.random.default_rng(3)
    x, y = readings(model, THETA, 80, rng)
    lik = ContactLikelihood(model, false_positive=0.02, false_negative=0.1)
    prior = BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi])
    search = GlobalSearch(lik, prior, resolution=(0.01, math.radians(1.0)))
    c = np.ones(len(x))
    xbar = x.mean(axis=0)
    g = search._grid(xbar)
    checked = 0
    for kt, ka in [(0, 0), (1, 0), (0, 2), (2, 3), (4, 4), (g["kt"], g["ka"])]:
        n_u, n_a = g["n_u"] >> kt, g["n_phi"] >> ka
        nodes = np.column_stack([np.full(40, kt), np.full(40, ka), rng.integers(0, n_u, 40),
                                 rng.integers(0, n_u, 40), rng.integers(0, n_a, 40)])
        bounds = search._bounds(nodes, g, xbar, _BoundReadings.of(x, y, c, xbar, search._maps))
        u_c, w, phi, dphi = search._geometry(nodes, g)
        for b in np.flatnonzero(np.isfinite(bounds)):
            u = u_c[b] + w[b] * rng.uniform(-0.5, 0.5, (30, 2))
            a = phi[b] + dphi[b] * rng.uniform(-0.5, 0.5, 30)
            d = u - model.centre
            t = xbar - np.column_stack([np.cos(a) * d[:, 0] - np.sin(a) * d[:, 1],
                                        np.sin(a) * d[:, 0] + np.cos(a) * d[:, 1]])
            ll = lik.log_likelihood(np.column_stack([t, a]), x, y, c)
            assert np.all(ll <= bounds[b] + 1e-9)
            checked += 1
    assert checked > 100


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_node_given_up_keeps_an_upper_bound_below_the_floor(model, backend):
    """Early exit: bounds at or above the floor are exact, the others stay between the
    node's full bound and the floor."""
    rng = np.random.default_rng(6)
    x, y = readings(model, THETA, 300, rng, fp=0.01)
    lik = ContactLikelihood(model, false_positive=0.01, false_negative=0.05)
    search = GlobalSearch(lik, BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi]),
                          backend=backend)
    xbar = x.mean(axis=0)
    history = _BoundReadings.of(x, y, np.ones(len(x)), xbar, search._maps)
    assert history.contact[:int(y.sum())].all() and history.checks[0] == y.sum()
    g = search._grid(xbar)
    nodes = np.column_stack([np.full(3000, 1), np.full(3000, 1),
                             rng.integers(0, g["n_u"] >> 1, (3000, 2)),
                             rng.integers(0, g["n_phi"] >> 1, 3000)])
    full = search._bounds(nodes, g, xbar, history)
    finite = np.isfinite(full)
    floor = float(np.median(full[finite]))
    early = search._bounds(nodes, g, xbar, history, floor)
    kept = finite & (full >= floor)
    np.testing.assert_allclose(early[kept], full[kept], rtol=0, atol=1e-9)
    cut = finite & (full < floor)
    assert np.all(early[cut] < floor) and np.all(early[cut] >= full[cut] - 1e-9)
    assert np.sum(early[cut] > full[cut] + 1e-6) > 0.5 * np.sum(cut)  # most gave up early
    np.testing.assert_array_equal(np.isfinite(early), finite)


@pytest.mark.skipif(not backends.HAVE_NUMBA, reason="needs the optional extra 'fast'")
def test_compiled_and_numpy_kernels_agree(model):
    rng = np.random.default_rng(4)
    x, y = readings(model, THETA, 200, rng)
    lik = ContactLikelihood(model, false_positive=0.01)
    prior = BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi])
    results = [GlobalSearch(lik, prior, backend=b).search(x, y) for b in ("numpy", "numba")]
    assert results[0].log_likelihood == results[1].log_likelihood
    np.testing.assert_array_equal(results[0].theta, results[1].theta)
    assert results[0].nodes == results[1].nodes


def test_errors_name_the_field(model):
    lik = ContactLikelihood(model)
    prior = BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi])
    with pytest.raises(ValueError, match="^resolution: "):
        GlobalSearch(lik, prior, resolution=(0.0, 0.1))
    with pytest.raises(ValueError, match="^epsilon: "):
        GlobalSearch(lik, prior, epsilon=-1.0)
    with pytest.raises(ValueError, match="^backend: "):
        GlobalSearch(lik, prior, backend="gpu")
    discs = SmoothDiscsModel([[0.3, 0.35]], [0.1], 0.01)
    with pytest.raises(ValueError, match="^likelihood: "):
        GlobalSearch(ContactLikelihood(discs), prior)
    with pytest.raises(ValueError, match="^points: "):
        GlobalSearch(lik, prior).search(np.zeros((0, 2)), np.zeros(0))


def _contacts(model, theta, n, rng):
    s = rng.uniform(0, 1, (20000, 2))
    return apply(theta, s[model.contact_likelihood(s) > 0.6][:n], model.centre)


def test_filter_global_moves_find_a_mode_local_moves_miss(model):
    """Few particles, no contact-set moves: only the global kernel reaches the true pose."""
    from ergoloc.localization.particle_filter import ParticleFilter

    rng = np.random.default_rng(3)
    contacts = _contacts(model, THETA, 12, rng)
    free = rng.uniform([0.0, 0.0], [1.2, 1.0], (300, 2))
    lik = ContactLikelihood(model, false_positive=0.01)
    free = free[lik.prob_contact(THETA[None], free)[0] < 0.3]
    points = np.vstack([free, contacts])
    readings = np.r_[np.zeros(len(free), dtype=int), np.ones(len(contacts), dtype=int)]
    found = {}
    for sweeps in (0, 3):
        pf = ParticleFilter(lik, [0, 0, -np.pi], [1.2, 1.0, np.pi], 40,
                            rng=np.random.default_rng(4), global_sweeps=sweeps,
                            proposal_fraction=0.0, decorrelation=None)
        pf.update(points, readings)
        d = pf.diagnostics()
        assert d["global_moves"] == (1 if sweeps else 0)
        assert ("global" in d["moves"]) == bool(sweeps)
        found[sweeps] = pf.best_particle()
    ll_true = lik.log_likelihood(THETA[None], points, readings)[0]
    assert lik.log_likelihood(found[3][None], points, readings)[0] > ll_true - 3.0
    assert np.linalg.norm(found[3][:2] - THETA[:2]) < 0.03
    assert np.linalg.norm(found[0][:2] - THETA[:2]) > 0.1


def test_filter_global_schedule_doubling_and_period(model):
    from ergoloc.localization.particle_filter import ParticleFilter

    rng = np.random.default_rng(5)
    points = _contacts(model, THETA, 40, rng)
    pf = ParticleFilter(ContactLikelihood(model, false_positive=0.01), [0, 0, -np.pi],
                        [1.2, 1.0, np.pi], 100, rng=np.random.default_rng(6),
                        global_period=10_000, decorrelation=None)
    counts = []
    for k in range(0, 40, 4):
        pf.update(points[k:k + 4], np.ones(4, dtype=int))
        counts.append(pf.diagnostics()["global_moves"])
    # 8, 16 and 32 contacts are reached after the 2nd, 4th and 8th batch; in between the
    # estimate may fall below the last optimum and trigger a search of its own.
    assert counts[0] == 0 and counts[1] >= 1 and counts[3] >= 2 and counts[7] >= 3
    assert counts == sorted(counts)
    # Periodic searches: after the first one, free readings alone trigger a search every
    # `global_period` readings.
    free = rng.uniform([0.0, 0.0], [1.2, 1.0], (400, 2))
    lik = ContactLikelihood(model, false_positive=0.01)
    free = free[lik.prob_contact(THETA[None], free)[0] < 0.05][:60]
    searches = {}
    for period in (20, 10_000):
        pf = ParticleFilter(lik, [0, 0, -np.pi], [1.2, 1.0, np.pi], 100,
                            rng=np.random.default_rng(6), global_first=4,
                            global_period=period, decorrelation=None)
        pf.update(points[:4], np.ones(4, dtype=int))
        assert pf.diagnostics()["global_moves"] == 1
        for k in range(0, 60, 10):
            pf.update(free[k:k + 10], np.zeros(10, dtype=int))
        searches[period] = pf.diagnostics()["global_moves"]
    assert searches[20] >= 4 and searches[20] > searches[10_000]


def test_mode_mixture_density_is_normalized_and_matches_its_samples():
    from ergoloc.localization.mode_mixture import ModeMixture

    prior = BoxPrior([0.0, 0.0, -np.pi], [1.0, 1.0, np.pi])
    mix = ModeMixture([[0.3, 0.4, 3.1], [0.7, 0.6, -1.0]], [0.0, -1.0], (0.03, 0.2), prior, 0.2)
    rng = np.random.default_rng(0)
    theta, log_q = mix.sample(4000, rng)
    np.testing.assert_allclose(mix.log_density(theta), log_q)
    assert np.all((theta[:, 2] >= -np.pi) & (theta[:, 2] < np.pi))
    # Midpoint rule over the box (the Gaussians are well inside it): 1.
    wide = ModeMixture([[0.4, 0.45, 3.1], [0.6, 0.55, -1.0]], [0.0, -1.0], (0.08, 0.3), prior,
                       0.2)
    axes = [(np.arange(n) + 0.5) / n * w + lo for n, w, lo in
            ((100, 1.0, 0.0), (100, 1.0, 0.0), (64, 2 * np.pi, -np.pi))]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    total = np.sum(np.exp(wide.log_density(grid))) * (1 / 100) ** 2 * (2 * np.pi / 64)
    assert total == pytest.approx(1.0, rel=2e-3)
    # The wrapped angle: a mode at 3.1 rad has mass on both sides of the seam.
    near_seam = np.abs(theta[:, 2]) > 3.0
    assert np.mean(theta[near_seam, 2] < 0) > 0.2


def test_incumbents_prune_and_never_lose_the_optimum(model):
    rng = np.random.default_rng(7)
    x, y = readings(model, THETA, 80, rng)
    lik = ContactLikelihood(model, false_positive=0.01)
    prior = BoxPrior([0.35, 0.3, -np.pi], [0.75, 0.7, np.pi])
    search = GlobalSearch(lik, prior, resolution=(0.02, math.radians(4.0)), epsilon=0.0)
    plain = search.search(x, y)
    # The polished optimum beats every leaf: started from it, the search prunes more and
    # returns it, still certified.
    seeded = search.search(x, y, incumbents=plain.polished[None])
    assert seeded.certified
    assert seeded.nodes < plain.nodes
    assert seeded.log_likelihood == pytest.approx(plain.polished_log_likelihood, abs=1e-9)
    np.testing.assert_allclose(seeded.theta, plain.polished)
    # A poor incumbent and one outside the prior's support change nothing.
    poor = np.array([[0.4, 0.35, 0.0], [5.0, 5.0, 0.0]])
    again = search.search(x, y, incumbents=poor)
    assert again.log_likelihood == plain.log_likelihood
    np.testing.assert_array_equal(again.theta, plain.theta)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_screening_search_bounds_the_optimum_within_its_slack(model, seed):
    rng = np.random.default_rng(seed)
    x, y = readings(model, THETA, 60, rng)
    lik = ContactLikelihood(model, false_positive=0.01, false_negative=0.05)
    prior = BoxPrior([0.35, 0.3, -np.pi], [0.75, 0.7, np.pi])
    search = GlobalSearch(lik, prior, resolution=(0.02, math.radians(4.0)), epsilon=0.0)
    grid = search.grid_poses(x)
    brute = lik.log_likelihood(grid[prior.contains(grid)], x, y).max()
    exact = search.search(x, y, incumbents=THETA[None])
    for slack in (2.0, 5.0):
        screen = search.search(x, y, incumbents=THETA[None], epsilon=slack)
        assert screen.certified and screen.bound_gap <= slack
        # No leaf beats the screen's best (the truth, here) by more than its slack, and
        # fewer nodes settle that than the optimum.
        assert brute <= screen.log_likelihood + slack + 1e-9
        assert screen.nodes < exact.nodes
    with pytest.raises(ValueError, match="^epsilon:"):
        search.search(x, y, epsilon=-1.0)


def test_a_node_budget_spent_before_any_leaf_still_gives_a_pose(model):
    rng = np.random.default_rng(7)
    x, y = readings(model, THETA, 80, rng)
    lik = ContactLikelihood(model, false_positive=0.01, false_negative=0.05)
    prior = BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi])
    search = GlobalSearch(lik, prior, resolution=(0.05, math.radians(10.0)), max_nodes=100)
    result = search.search(x, y)
    # The roots alone exceed the budget: no leaf was reached, the pose is the best open
    # node's centre, inside the prior's support and scored exactly.
    assert result.leaves == 0
    assert prior.contains(result.theta[None])[0]
    assert result.log_likelihood == pytest.approx(
        lik.log_likelihood(result.theta[None], x, y)[0], abs=1e-9)
    # Uncertified, and its gap still bounds every leaf of the grid.
    grid = search.grid_poses(x)
    brute = lik.log_likelihood(grid[prior.contains(grid)], x, y).max()
    assert not result.certified
    assert result.log_likelihood < brute <= result.log_likelihood + result.bound_gap
