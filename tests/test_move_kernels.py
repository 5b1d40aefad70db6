"""Each move kernel leaves the posterior invariant: particles match a grid posterior.

A small problem (a pose box of 0.16 x 0.16 x 0.8 rad, a few noisy readings)
has a posterior that a 24^3 grid resolves.  Particles drawn from that grid
posterior are moved many times by one kernel only, with its
Metropolis-Hastings acceptance; they must still be distributed like the
posterior (a chi-square test on a 4 x 4 x 4 binning, fixed seeds).  A kernel
whose proposal ratio were wrong would drift to another distribution and
fail; the prior, far from the posterior, fails the same test.
"""

import numpy as np
import pytest
from scipy.stats import chi2

from ergoloc.localization.global_search import GlobalSearch
from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.moves import (
    ContactSetMove,
    GlobalMove,
    MoveContext,
    ParticleState,
    RandomWalkMove,
    RecoveryMove,
    metropolis,
)
from ergoloc.localization.prior import BoxPrior
from ergoloc.localization.proposals import ContactProposal
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.models import GridModel
from ergoloc.world.transform import apply

THETA = np.array([0.5, 0.5, 0.4])
LOWER = np.array([0.42, 0.42, 0.0])
UPPER = np.array([0.58, 0.58, 0.8])
BINS = 4
GRID = 24
PARTICLES = 3000


@pytest.fixture(scope="module")
def problem():
    discs = SmoothDiscsModel([[0.35, 0.4], [0.65, 0.6]], [0.12, 0.08], 0.02)
    model = GridModel.from_estimator(discs, [0, 0], [1, 1], (32, 32))
    lik = ContactLikelihood(model, false_positive=0.05, false_negative=0.2)
    rng = np.random.default_rng(0)
    on_edge = np.array([[0.35 + 0.12 * np.cos(a), 0.4 + 0.12 * np.sin(a)] for a in (0.3, 2.0)]
                       + [[0.65 + 0.08 * np.cos(a), 0.6 + 0.08 * np.sin(a)] for a in (4.0,)])
    contacts = apply(THETA, on_edge, model.centre)
    free = rng.uniform(0.1, 0.9, (12, 2))
    free = free[lik.prob_contact(THETA[None], free)[0] < 0.3]
    points = np.vstack([contacts, free])
    readings = np.r_[np.ones(len(contacts), bool), np.zeros(len(free), bool)]
    prior = BoxPrior(LOWER, UPPER)
    history = MeasurementHistory(0.0)
    history.add(points, readings)
    return model, lik, prior, history, contacts[-1]


def _grid_posterior(lik, history):
    axes = [LOWER[d] + (np.arange(GRID) + 0.5) * (UPPER[d] - LOWER[d]) / GRID for d in range(3)]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    ll = lik.log_likelihood(mesh, history.points, history.readings, history.counts)
    post = np.exp(ll - ll.max())
    return mesh, post / post.sum()


def _bin(theta):
    idx = np.floor((theta - LOWER) / (UPPER - LOWER) * BINS).astype(int).clip(0, BINS - 1)
    return (idx[:, 0] * BINS + idx[:, 1]) * BINS + idx[:, 2]


def _posterior_sample(mesh, post, n, rng):
    """``n`` poses from the grid posterior: a cell by its mass, then uniform inside it."""
    cell = (UPPER - LOWER) / GRID
    return mesh[rng.choice(len(mesh), size=n, p=post)] + cell * rng.uniform(-0.5, 0.5, (n, 3))


def _run_kernel(kernel, lik, prior, history, contact, sweeps, seed, mesh, post):
    rng = np.random.default_rng(seed)
    particles = _posterior_sample(mesh, post, PARTICLES, rng)
    h = history

    def target(theta, contacts, where=None):
        out = np.full(len(theta), -np.inf)
        keep = prior.contains(theta) if where is None else prior.contains(theta) & where
        sel = h.readings == contacts
        if np.any(keep):
            out[keep] = lik.log_likelihood(theta[keep], h.points[sel], h.readings[sel],
                                           h.counts[sel])
        return out

    state = ParticleState(particles, np.zeros(PARTICLES), target(particles, True),
                          target(particles, False))
    context = MoveContext(prior, history, contact)
    for _ in range(sweeps):
        if kernel.calibrate(state, context, rng):
            idx, proposal, log_ratio = kernel.propose(state, rng)
            kernel.record(metropolis(state, idx, proposal, log_ratio, target, rng,
                                     delayed=kernel.delayed))
    return state.particles


def _chi_square_p(particles, mesh, post):
    expected = np.bincount(_bin(mesh), weights=post, minlength=BINS ** 3) * len(particles)
    observed = np.bincount(_bin(particles), minlength=BINS ** 3)
    keep = expected >= 5
    # Pool the sparse bins into one.
    exp = np.r_[expected[keep], expected[~keep].sum()]
    obs = np.r_[observed[keep], observed[~keep].sum()]
    stat = np.sum((obs - exp) ** 2 / np.maximum(exp, 1e-12))
    return float(chi2.sf(stat, len(exp) - 1))


def _kernels(model, lik, prior):
    contact = ContactProposal(model, prior)
    floor = 1e-3 * (UPPER - LOWER)
    return {
        "random_walk": (RandomWalkMove(floor, 0.5), 150),
        "contact_set": (ContactSetMove(contact, 0.5, floor[2]), 150),
        "global": (GlobalMove(GlobalSearch(lik, prior, resolution=(0.01, 0.05)),
                              (0.02, 0.1), 0.3, 1, 1, 3.0), 60),
        "recovery": (RecoveryMove(prior, contact, 0.5), 150),
    }


@pytest.mark.parametrize("name", ["random_walk", "contact_set", "global", "recovery"])
def test_kernel_particles_match_the_grid_posterior(problem, name):
    model, lik, prior, history, contact = problem
    kernel, sweeps = _kernels(model, lik, prior)[name]
    mesh, post = _grid_posterior(lik, history)
    particles = _run_kernel(kernel, lik, prior, history, contact, sweeps, 1, mesh, post)
    assert kernel.proposed > 0 and 0.02 < kernel.acceptance < 1.0
    assert _chi_square_p(particles, mesh, post) > 1e-3
    # The prior itself is far from the posterior: the test has power.
    assert _chi_square_p(prior.sample(PARTICLES, np.random.default_rng(2)), mesh, post) < 1e-6
