"""Move kernels of the particle filter: small interchangeable Metropolis-Hastings proposals.

theta is static, so after ``n`` readings the filter's target is known in
closed form, ``pi_n(theta) ∝ p_0(theta) exp(L_n(theta))`` (paper Eq. 9
applied ``n`` times).  A kernel proposes new poses for some particles and
returns the log proposal ratio ``log q(theta | theta') - log q(theta' | theta)``;
the filter accepts with ``min(1, pi_n(theta') q(theta | theta') /
(pi_n(theta) q(theta' | theta)))`` (delayed: contacts first), which leaves
``pi_n`` invariant whatever the kernel.  Every kernel has the same interface:

- ``calibrate(state, context, rng) -> bool``: adapt to the particle set and
  the history (``False``: nothing to propose now);
- ``propose(state, rng) -> (idx, proposal, log_ratio)``: the particles moved,
  their proposals ``(m, 3)`` and the log proposal ratios ``(m,)``;
- ``record(accept)``: acceptance statistics (``proposed``, ``accepted``).

Kernels:

- :class:`RandomWalkMove`: ``N(0, s^2 Sigma + diag(floor^2))`` around each
  particle, ``Sigma`` the particle covariance, ``s`` adapted towards an
  acceptance of 0.15-0.45 (symmetric: ratio 0);
- :class:`ContactSetMove`: a share of the particles proposes a pose that
  puts the latest contact on the model's contact set
  (:class:`~ergoloc.localization.proposals.ContactProposal`, Koval et al.'s
  manifold idea), the angle uniform on the prior arc or
  ``phi + N(0, sigma_phi^2)`` (probability 1/2 each; both symmetric or
  independent of the current pose);
- :class:`GlobalMove`: independence proposals around the modes of the
  certified global search of the whole history
  (:mod:`ergoloc.localization.global_search`,
  :class:`~ergoloc.localization.mode_mixture.ModeMixture`);
- :class:`RecoveryMove`: independence proposals from ``(1 - f) p_0 + f q_c``
  (prior and contact set) when the particle set contradicts the data.

SE(3) poses ``(t, r)`` (:mod:`ergoloc.world.transform3`) move on the group:
:class:`SE3RandomWalkMove` draws ``delta ~ N(0, s^2 Sigma + diag(floor^2))``
in the tangent space (``Sigma`` the particle covariance in the local
parametrization) and proposes ``(t + delta_t, R exp([delta_r]_x))``, which is
symmetric (the reverse move is ``-delta`` and the Haar measure is
invariant); :class:`SE3ContactSetMove` takes the rotation as
``R exp([sigma n]_x)``, ``n ~ N(0, I)``, or from the prior (probability 1/2
each, symmetric on the prior's support); :class:`SE3GlobalMove` proposes
around the modes of a randomized search
(:mod:`ergoloc.localization.se3_search`) on the planar kernel's schedule.
The recovery kernel serves both groups.

Recommended import::

    from ergoloc.localization.moves import ContactSetMove, GlobalMove, RandomWalkMove
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ergoloc.localization.estimate import se3_estimate, weighted_estimate
from ergoloc.localization.global_search import GlobalSearch, SearchResult
from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.mode_mixture import ModeMixture
from ergoloc.localization.prior import BoxPrior
from ergoloc.localization.proposals import ContactProposal
from ergoloc.localization.resampling import normalize_log_weights
from ergoloc.localization.se3_search import SE3ModeMixture, SE3Search
from ergoloc.models import GridModel
from ergoloc.world import transform3
from ergoloc.world.transform import wrap_angle

_SCALE_RANGE = (0.05, 3.0)
_TARGET_ACCEPTANCE = (0.15, 0.45)


@dataclass
class ParticleState:
    """The particle set and its cached log-likelihood parts.

    Attributes
    ----------
    particles : ndarray, shape (P, k)
        SE(2) poses (k = 3) or SE(3) poses (k = 6).
    log_w : ndarray, shape (P,)
        Unnormalized log-weights.
    ll_contact, ll_free : ndarray, shape (P,)
        Contact and free-space parts of ``L_n`` of every particle.
    """

    particles: np.ndarray
    log_w: np.ndarray
    ll_contact: np.ndarray
    ll_free: np.ndarray

    @property
    def size(self) -> int:
        """Number of particles P."""
        return self.particles.shape[0]

    @property
    def weights(self) -> np.ndarray:
        """Normalized weights, shape (P,)."""
        return normalize_log_weights(self.log_w)

    @property
    def log_likelihood(self) -> np.ndarray:
        """``L_n`` of every particle, shape (P,)."""
        return self.ll_contact + self.ll_free

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Weighted mean pose and covariance (circular in the angle; SE(3): quaternion mean,
        local parametrization)."""
        if self.particles.shape[1] == 6:
            return se3_estimate(self.particles, self.weights)
        return weighted_estimate(self.particles, self.weights)

    def take(self, idx: np.ndarray) -> None:
        """Keep the particles ``idx`` (a resample), with equal weights."""
        self.particles = self.particles[idx]
        self.ll_contact = self.ll_contact[idx]
        self.ll_free = self.ll_free[idx]
        self.log_w = np.zeros(len(idx))

    def assimilate(self, log_p: np.ndarray, y: np.ndarray) -> None:
        """Add readings ``y`` (N,) of log-probabilities ``log_p`` (P, N) to the ``L_n`` parts
        and the log-weights (``-inf`` for a particle with a non-finite sum)."""
        inc_contact, inc_free = np.sum(log_p[:, y], axis=1), np.sum(log_p[:, ~y], axis=1)
        bad = ~np.isfinite(inc_contact + inc_free)
        inc_contact[bad] = inc_free[bad] = -np.inf
        self.ll_contact += inc_contact
        self.ll_free += inc_free
        self.log_w += inc_contact + inc_free

    def replace(self, particles: np.ndarray, ll_contact: np.ndarray, ll_free: np.ndarray,
                log_m: np.ndarray) -> None:
        """New particles drawn from a density ``exp(log_m)``, with their ``L_n`` parts
        (``-inf`` outside the prior), weighted by ``pi / m`` (largest log-weight 0; equal
        weights when none is finite)."""
        self.particles, self.ll_contact, self.ll_free = particles, ll_contact, ll_free
        with np.errstate(invalid="ignore"):
            log_iw = self.log_likelihood - log_m
        log_iw[~np.isfinite(log_iw)] = -np.inf
        self.log_w = (log_iw - np.max(log_iw) if np.any(np.isfinite(log_iw))
                      else np.zeros(self.size))


@dataclass
class MoveContext:
    """What kernels may read besides the particles.

    Attributes
    ----------
    prior : BoxPrior
    history : MeasurementHistory
    last_contact : ndarray, shape (v,), or None
        Latest contact reading (snapped), in W.
    """

    prior: BoxPrior
    history: MeasurementHistory
    last_contact: np.ndarray | None = None


def metropolis(state: ParticleState, idx: np.ndarray, proposal: np.ndarray,
               log_ratio: np.ndarray, target, rng: np.random.Generator, *,
               delayed: bool = True) -> np.ndarray:
    """One Metropolis-Hastings step of particles ``idx``; returns the accepted mask.

    ``target(theta, contacts, where=None)`` gives the contact (``True``) or
    free part of ``L_n`` (``-inf`` outside the prior's support).  With
    ``delayed`` (Christen & Fox, 2005) a proposal is screened with the
    contact part, ``min(1, exp(dL_contact + log_ratio))``, and only survivors
    pay for the free part, ``min(1, exp(dL_free))``: the product satisfies
    detailed balance for ``pi_n`` and contacts are sparse, so local moves
    are cheap.  A far jump whose gain lies in the free readings would rarely
    pass the screen, so global kernels use the plain acceptance
    ``min(1, exp(dL_n + log_ratio))``.
    """
    u1, u2 = np.log(rng.random((2, idx.size)))
    contact = target(proposal, True)
    with np.errstate(invalid="ignore"):
        stage1 = u1 < contact - state.ll_contact[idx] + log_ratio
        free = target(proposal, False, where=stage1 if delayed else None)
        if delayed:
            accept = stage1 & (u2 < free - state.ll_free[idx])
        else:
            gain = contact + free - state.ll_contact[idx] - state.ll_free[idx]
            accept = u1 < gain + log_ratio
    moved = idx[accept]
    state.particles[moved] = proposal[accept]
    state.ll_contact[moved] = contact[accept]
    state.ll_free[moved] = free[accept]
    return accept


class Move:
    """Base class of the move kernels (see the module docstring)."""

    name = "move"
    #: Whether the kernel's proposals are screened with the contact readings first.
    delayed = True

    def __init__(self):
        self.proposed = 0
        self.accepted = 0

    @property
    def acceptance(self) -> float:
        """Share of proposals accepted so far (NaN before any)."""
        return self.accepted / self.proposed if self.proposed else float("nan")

    def calibrate(self, state: ParticleState, context: MoveContext,
                  rng: np.random.Generator) -> bool:
        """Adapt to the particles and the history; ``False`` when nothing can be proposed."""
        return True

    def propose(self, state: ParticleState,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(idx, proposal (m, 3), log q(old | new) - log q(new | old))``."""
        raise NotImplementedError

    def record(self, accept: np.ndarray) -> None:
        """Count the outcome of one batch of proposals."""
        self.proposed += int(accept.size)
        self.accepted += int(np.sum(accept))

    def statistics(self) -> dict:
        """``proposed``, ``accepted`` and ``acceptance``."""
        return {"proposed": self.proposed, "accepted": self.accepted,
                "acceptance": self.acceptance}


class RandomWalkMove(Move):
    """Gaussian random walk scaled by the particle covariance, adapted in scale.

    Parameters
    ----------
    floor : ndarray, shape (k,)
        Smallest standard deviation per axis.
    scale : float
        Initial multiplier ``s`` of the covariance.
    """

    name = "random_walk"

    def __init__(self, floor: np.ndarray, scale: float):
        super().__init__()
        self.floor = np.asarray(floor, dtype=float)
        self.scale = float(scale)
        self.last_acceptance = float("nan")
        self._chol: np.ndarray | None = None

    def calibrate(self, state, context, rng) -> bool:
        _, cov = state.estimate()
        self._chol = np.linalg.cholesky(self.scale ** 2 * cov + np.diag(self.floor ** 2))
        return True

    def propose(self, state, rng):
        idx = np.arange(state.size)
        proposal = state.particles + rng.normal(size=(state.size, 3)) @ self._chol.T
        proposal[:, 2] = wrap_angle(proposal[:, 2])
        return idx, proposal, np.zeros(state.size)

    def record(self, accept) -> None:
        super().record(accept)
        rate = float(np.mean(accept))
        self.last_acceptance = rate
        if rate < _TARGET_ACCEPTANCE[0]:
            self.scale = max(self.scale * 0.7, _SCALE_RANGE[0])
        elif rate > _TARGET_ACCEPTANCE[1]:
            self.scale = min(self.scale * 1.4, _SCALE_RANGE[1])


class ContactSetMove(Move):
    """Poses that put the latest contact on the model's contact set.

    Parameters
    ----------
    proposal : ContactProposal
    fraction : float
        Share of the particles moved per call.
    angle_floor : float
        Smallest standard deviation of the local angle kernel (rad).
    """

    name = "contact_set"

    def __init__(self, proposal: ContactProposal, fraction: float, angle_floor: float):
        super().__init__()
        self.proposal = proposal
        self.fraction = float(fraction)
        self.angle_floor = float(angle_floor)
        self._contact: np.ndarray | None = None
        self._spread = angle_floor

    def calibrate(self, state, context, rng) -> bool:
        self._contact = context.last_contact
        _, cov = state.estimate()
        self._spread = float(np.clip(np.sqrt(max(self._angle_variance(cov), 0.0)),
                                     self.angle_floor, np.pi))
        m = int(round(self.fraction * state.size))
        return self.proposal.available and self._contact is not None and m > 0

    @staticmethod
    def _angle_variance(cov: np.ndarray) -> float:
        """The variance of the angle (rad^2)."""
        return float(cov[2, 2])

    def propose(self, state, rng):
        m = int(round(self.fraction * state.size))
        idx = rng.choice(state.size, size=m, replace=False)
        local = rng.random(m) < 0.5
        phi = np.where(local, state.particles[idx, 2] + self._spread * rng.normal(size=m),
                       self.proposal.prior.sample_angle(m, rng))
        proposal, log_q_new = self.proposal.sample(self._contact, m, rng, phi=wrap_angle(phi))
        log_q_old = self.proposal.log_point_density(state.particles[idx], self._contact)
        return idx, proposal, log_q_old - log_q_new


class SE3RandomWalkMove(RandomWalkMove):
    """The random walk on SE(3): a Gaussian tangent step composed on the right
    (module docstring); ``floor`` has shape (6,)."""

    def propose(self, state, rng):
        idx = np.arange(state.size)
        delta = rng.normal(size=(state.size, 6)) @ self._chol.T
        return idx, transform3.compose_right(state.particles, delta), np.zeros(state.size)


class SE3ContactSetMove(ContactSetMove):
    """Contact-set moves in SE(3): the rotation local or from the prior (module docstring),
    the translation putting the latest contact on a model point drawn from ``q_s``."""

    @staticmethod
    def _angle_variance(cov: np.ndarray) -> float:
        """The mean variance of the rotation axes (rad^2)."""
        return float(np.trace(cov[3:, 3:])) / 3.0

    def propose(self, state, rng):
        m = int(round(self.fraction * state.size))
        idx = rng.choice(state.size, size=m, replace=False)
        local = rng.random(m) < 0.5
        current = transform3.quaternion_from_rotvec(state.particles[idx, 3:])
        turned = transform3.quaternion_multiply(current, transform3.quaternion_from_rotvec(
            self._spread * rng.normal(size=(m, 3))))
        rotations = np.where(local[:, None], turned, self.proposal.prior.sample_rotation(m, rng))
        proposal, log_q_new = self.proposal.sample(self._contact, m, rng, phi=rotations)
        log_q_old = self.proposal.log_point_density(state.particles[idx], self._contact)
        return idx, proposal, log_q_old - log_q_new


class GlobalMove(Move):
    """Independence moves towards the modes of the certified global search, on a schedule.

    The search runs at ``first`` contacts and at every doubling of the
    contact count, and every ``period`` readings after the first search.
    Between searches the optimum's ``L_n`` is tracked on the new readings;
    when the best particle falls ``margin`` nats below it, the moves are
    made again with the last search's modes (without a new search), at most
    once every ``period // 10`` readings.

    Parameters
    ----------
    search : GlobalSearch
    std : tuple of float
        Translation and angle standard deviations around each mode.
    prior_share : float
        Weight of the prior in the proposal (defensive, see
        :class:`~ergoloc.localization.mode_mixture.ModeMixture`).
    first, period : int
    margin : float
    """

    name = "global"
    delayed = False

    def __init__(self, search: GlobalSearch, std, prior_share: float, first: int, period: int,
                 margin: float):
        super().__init__()
        self.search = search
        self.std = tuple(float(v) for v in std)
        self.prior_share = float(prior_share)
        self.first, self.period, self.margin = int(first), int(period), float(margin)
        self.result: SearchResult | None = None
        self.searches = 0
        self.optimum_ll = -np.inf
        self._next = self.first
        self._last_readings = 0
        self._last_moves = 0
        self._mixture: ModeMixture | None = None

    def track(self, likelihood, points: np.ndarray, readings: np.ndarray) -> None:
        """Add new (counted) readings to the tracked optimum's ``L_n``."""
        if self.result is not None and len(points):
            self.optimum_ll += float(likelihood.log_likelihood(self.result.polished[None],
                                                               points, readings)[0])

    #: The proposal around the search's modes.
    mixture = ModeMixture

    def _incumbents(self, state) -> np.ndarray:
        best = state.particles[int(np.argmax(state.log_likelihood))]
        return best[None] if self.result is None else np.stack([best, self.result.polished])

    def search_history(self, state, history, rng: np.random.Generator | None = None
                       ) -> SearchResult:
        """The certified search of the whole history, started from the best particle and the
        last optimum (its incumbents); ``rng`` is not used (the search is deterministic)."""
        return self.search.search(history.points, history.readings, history.counts,
                                  incumbents=self._incumbents(state))

    def due(self, n_contacts: int, n_readings: int, best_ll: float) -> str | None:
        """``"search"``, ``"moves"`` (with the last modes) or None."""
        if n_contacts < self.first:
            return None
        if n_contacts >= self._next:
            while self._next <= n_contacts:
                self._next *= 2
            return "search"
        if n_readings - self._last_readings >= self.period:
            return "search"
        if (self._mixture is not None and self.optimum_ll - best_ll > self.margin
                and n_readings - self._last_moves >= max(1, self.period // 10)):
            self._last_moves = n_readings
            return "moves"
        return None

    def ready(self, state, context, n_contacts: int, rng) -> bool:
        """Whether to make the moves now (:meth:`due`), after a new search when it is due
        (:meth:`calibrate`)."""
        due = self.due(n_contacts, context.history.n_readings,
                       float(np.max(state.log_likelihood)))
        return due == "moves" or (due == "search" and self.calibrate(state, context, rng))

    def calibrate(self, state, context, rng) -> bool:
        """Run the search on the whole history and propose around its modes."""
        h = context.history
        if len(h) == 0:
            return False
        self.result = self.search_history(state, h, rng)
        self.searches += 1
        self.optimum_ll = self.result.polished_log_likelihood
        self._last_readings = h.n_readings
        self._mixture = self.mixture(self.result.modes, self.result.mode_log_likelihood,
                                     self.std, context.prior, self.prior_share)
        return True

    @property
    def modes_proposal(self) -> ModeMixture | None:
        """The proposal around the last search's modes (None before the first search)."""
        return self._mixture

    def restart(self, state, context, n_contacts: int) -> None:
        """Start over on a new history (a change point): search it now, and schedule the
        next searches as from the start for its ``n_contacts`` contacts."""
        self._next = self.first
        while self._next <= n_contacts:
            self._next *= 2
        self._last_moves = 0
        self.calibrate(state, context, None)

    def propose(self, state, rng):
        proposal, log_q_new = self._mixture.sample(state.size, rng)
        log_q_old = self._mixture.log_density(state.particles)
        return np.arange(state.size), proposal, log_q_old - log_q_new


class SE3GlobalMove(GlobalMove):
    """:class:`GlobalMove` in SE(3): the randomized search of
    :class:`~ergoloc.localization.se3_search.SE3Search` and independence proposals of
    :class:`~ergoloc.localization.se3_search.SE3ModeMixture` around its modes."""

    mixture = SE3ModeMixture

    def search_history(self, state, history, rng: np.random.Generator | None = None):
        """The randomized search of the whole history (``rng`` draws its candidates)."""
        if rng is None:
            raise ValueError("rng: the SE(3) search needs a generator")
        return self.search.search(history.points, history.readings, history.counts, rng,
                                  incumbents=self._incumbents(state))


class RecoveryMove(Move):
    """Candidates from the prior mixed with the contact set of the latest contact.

    Draws from ``m = (1 - f) p_0 + f q_c`` (``f`` the contact share, 0 before
    any contact) with known density, used as importance candidates when no
    particle has a finite weight and as independence proposals otherwise.

    Parameters
    ----------
    prior : BoxPrior
    proposal : ContactProposal or None
    fraction : float
    """

    name = "recovery"

    def __init__(self, prior: BoxPrior, proposal: ContactProposal | None, fraction: float):
        super().__init__()
        self.prior = prior
        self.proposal = proposal
        self.fraction = float(fraction)
        self._contact: np.ndarray | None = None
        self._share = 0.0

    def calibrate(self, state, context, rng) -> bool:
        self._contact = context.last_contact
        usable = (self._contact is not None and self.proposal is not None
                  and self.proposal.available)
        self._share = round(self.fraction * state.size) / state.size if usable else 0.0
        return True

    def candidates(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` candidates in random order and their log mixture density."""
        n_contact = int(round(self._share * n))
        theta = self.prior.sample(n - n_contact, rng)
        if n_contact:
            theta = np.concatenate([theta, self.proposal.sample(self._contact, n_contact,
                                                                rng)[0]])
        theta = theta[rng.permutation(n)]
        return theta, self.log_density(theta)

    def log_density(self, theta: np.ndarray) -> np.ndarray:
        """Log density of the mixture, shape (P,)."""
        share = self._share
        log_m = (np.log1p(-share) + self.prior.log_pdf(theta) if share < 1
                 else np.full(theta.shape[0], -np.inf))
        if share > 0:
            log_q = np.log(share) + self.proposal.log_density(theta, self._contact)
            log_m = np.logaddexp(log_m, log_q)
        return log_m

    def propose(self, state, rng):
        theta, log_m = self.candidates(state.size, rng)
        return np.arange(state.size), theta, self.log_density(state.particles) - log_m


def make_moves(likelihood, prior: BoxPrior, settings, floor: np.ndarray) -> dict[str, Move]:
    """The filter's kernels by name, from its settings
    (:class:`~ergoloc.localization.filter_settings.FilterSettings`).

    Contact-set moves need the model's ``values`` grid; the global kernel a
    frozen planar :class:`~ergoloc.models.grid.GridModel` and ``global_sweeps > 0``;
    SE(3) poses get the group's random walk and contact-set kernels.
    """
    model = likelihood.model
    se3 = likelihood.pose_dim == 6
    contact = ContactProposal(model, prior) if hasattr(model, "values") else None
    walk, contact_move = ((SE3RandomWalkMove, SE3ContactSetMove) if se3
                          else (RandomWalkMove, ContactSetMove))
    moves: dict[str, Move] = {
        "random_walk": walk(floor, settings.jitter_scale),
        "recovery": RecoveryMove(prior, contact, settings.proposal_fraction)}
    if contact is not None:
        moves["contact_set"] = contact_move(contact, settings.proposal_fraction,
                                            float(np.min(floor[likelihood.dim:])))
    if settings.global_sweeps and isinstance(model, GridModel):
        if se3:
            kind, search = SE3GlobalMove, SE3Search(likelihood, prior, contact,
                                                    settings.estimate_window)
        else:
            kind, search = GlobalMove, GlobalSearch(likelihood, prior,
                                                    resolution=settings.global_resolution)
        moves["global"] = kind(search, settings.global_std, settings.global_prior_share,
                               settings.global_first, settings.global_period,
                               settings.global_margin)
    return moves
