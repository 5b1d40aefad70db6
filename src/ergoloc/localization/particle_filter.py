"""SE(2) particle filter for a static environment pose (paper Sec. VI-B, Eq. 9).

The belief over ``theta = (t_x, t_y, phi)`` (convention of
:mod:`ergoloc.world.transform`) is a set of particles with log-weights.
Each batch of readings multiplies the weights by ``p(y | theta, x)``
(:class:`~ergoloc.localization.likelihood.ContactLikelihood`), the Bayes
update of paper Eq. 9 starting from a uniform prior over a box
(:class:`~ergoloc.localization.prior.BoxPrior`).  Because theta is static,
the target after ``n`` readings is known in closed form,

    pi_n(theta) ∝ p_0(theta) exp(L_n(theta)),   L_n = sum of all reading log-likelihoods,

and every particle carries its ``L_n``; the history itself is stored
compactly (:class:`~ergoloc.localization.history.MeasurementHistory`).

Steps of :meth:`ParticleFilter.update`:

1. **Weight** by the new readings (log-weights, shifted so the largest is 0).
2. **Collapse check.**  If some new reading has probability at the clip floor
   ``eps`` under *every* particle, or no particle has a finite weight, the
   particle set contradicts the data: **recovery** (below) replaces steps 3-5.
3. **Resample** systematically when ``ESS < resample_threshold * P``.
4. **Contact-set moves** (after a reading ``y = 1``, Koval et al.'s manifold
   idea): a random ``proposal_fraction`` of the particles each propose a
   pose on the contact set of the latest contact point ``s_W``
   (:class:`~ergoloc.localization.proposals.ContactProposal`), with the
   angle either uniform on the prior arc or ``phi + N(0, sigma_phi^2)``
   around the particle's own angle (probability 1/2 each; ``sigma_phi`` the
   particle spread, floored).  Both angle kernels are symmetric or
   independent of the current pose, so the Metropolis-Hastings acceptance
   probability is

       min(1, [pi_n(theta') q_s(g(theta)^{-1} s_W)] / [pi_n(theta) q_s(g(theta')^{-1} s_W)]).

   These moves leave ``pi_n`` invariant, so weights are left untouched: no
   ad-hoc re-weighting is needed and a false-positive contact cannot drag
   the belief (proposals that contradict the history are rejected).
5. **Resample-move** (Gilks & Berzuini) after a resample: up to
   ``mh_steps`` random-walk Metropolis-Hastings sweeps over all particles,
   proposal ``N(0, s^2 Sigma + diag(floor^2))`` with ``Sigma`` the particle
   covariance (so the step shrinks as the belief concentrates, down to
   ``jitter_floor``) and ``s`` adapted towards an acceptance rate of
   0.15-0.45; acceptance ``min(1, pi_n(theta') / pi_n(theta))`` uses the
   whole history.  The sweeps are bounded: as many of the ``mh_steps`` as fit
   in ``mh_budget`` (particle, history entry) likelihood evaluations, but at
   least one (unless ``mh_steps = 0``).

6. **Global moves** when the number of contact readings reaches 8, 16,
   32, ... (doubling): ``global_sweeps`` independence Metropolis-Hastings
   sweeps over all particles with proposals from the contact likelihood
   scored on a grid over the whole prior box
   (:class:`~ergoloc.localization.pose_grid.PoseGridProposal`), acceptance
   ``min(1, [pi_n(theta') q(theta)] / [pi_n(theta) q(theta')])``.  They let
   particles settled on a wrong mode (a layout turned onto itself, say)
   jump to a better one far away that no local move reaches.

Every Metropolis-Hastings move here uses delayed acceptance (Christen &
Fox, 2005): a proposal is first screened with the likelihood of the contact
readings only (``L_n = L_contact + L_free``; contacts are sparse, so this is
cheap), and only survivors pay for the free-space readings, with acceptance
``min(1, exp(L_free(theta') - L_free(theta)))``.  The two-stage product still
satisfies detailed balance for ``pi_n``, so the target is unchanged; each
particle caches both parts.

**Recovery.**  ``P`` candidates are drawn from the mixture
``m = (1 - f) p_0 + f q`` (``f = proposal_fraction``, ``q`` the contact
proposal of the latest contact in the history with uniform angle; ``f = 0``
before any contact), whose density is known, and each gets the importance
weight ``w = p_0 exp(L_n) / m``.  If no current particle has a finite
weight the candidates replace the set with these weights.  Otherwise the set
is (resampled if needed and) moved by one independence Metropolis-Hastings
sweep, particle ``i`` proposing candidate ``i`` with acceptance
``min(1, w(candidate) / w(current))`` (delayed as above), so a good current
particle is never thrown away for a worse candidate; the random-walk sweeps
of step 5 follow.  ``diagnostics()["collapse_recoveries"]`` counts
recoveries and ``recovery_acceptance`` the share of candidates taken.  With
``false_positive > eps`` no contact reading is ever at the floor (likewise
``false_negative`` for free readings), so such readings trigger recovery
only through non-finite weights (a model returning NaN).

Recommended import::

    from ergoloc.localization.particle_filter import ParticleFilter
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.estimate import weighted_estimate
from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.likelihood import ContactLikelihood, as_readings
from ergoloc.localization.pose_grid import PoseGridProposal
from ergoloc.localization.prior import BoxPrior, ContainedPrior, environment_support
from ergoloc.localization.proposals import ContactProposal
from ergoloc.localization.resampling import (
    effective_sample_size,
    normalize_log_weights,
    systematic_resample,
)
from ergoloc.world.transform import wrap_angle

_SCALE_RANGE = (0.05, 3.0)
_TARGET_ACCEPTANCE = (0.15, 0.45)
#: Contact count of the first global move; the next ones double it.
_FIRST_GLOBAL = 8
#: Translation cells of the global grid per model cell, and their bounds per axis.
_GLOBAL_CELL_FACTOR = 2.0
_GLOBAL_CELLS = (4, 48)
#: Angle cells of the global grid over the whole circle.
_GLOBAL_ANGLES = 64


def _model_cell(model) -> float:
    """Largest cell width of the model's ``values`` grid (domain units)."""
    return float(np.max((np.asarray(model.upper) - np.asarray(model.lower))
                        / np.asarray(np.shape(model.values)[::-1])))


def _global_grid(prior: BoxPrior, model) -> tuple[int, int, int]:
    """Default cells ``(n_x, n_y, n_phi)`` of the global proposal grid."""
    cell = _GLOBAL_CELL_FACTOR * _model_cell(model)
    n_xy = [int(np.clip(np.ceil((prior.upper[d] - prior.lower[d]) / cell), *_GLOBAL_CELLS))
            for d in range(2)]
    n_phi = max(1, int(np.ceil(_GLOBAL_ANGLES * prior.angle_width / (2.0 * np.pi) - 1e-9)))
    return n_xy[0], n_xy[1], n_phi


def _make_prior(model, prior_lower, prior_upper, search_box, support_level: float) -> BoxPrior:
    """The box prior, restricted to poses keeping the model's environment in W if asked."""
    if search_box is None:
        return BoxPrior(prior_lower, prior_upper)
    values = getattr(model, "values", None)
    if values is None:
        raise ValueError("search_box: needs a model with a p grid ('values')")
    points, weights = environment_support(values, model.lower, model.upper, support_level)
    if points.shape[0] == 0:
        return BoxPrior(prior_lower, prior_upper)
    lo, hi = search_box
    return ContainedPrior(prior_lower, prior_upper, points, weights, model.centre, lo, hi,
                          margin=_model_cell(model))


class ParticleFilter:
    """Particle filter over theta = (t_x, t_y, phi) with resample-move and contact proposals.

    Parameters
    ----------
    likelihood : ContactLikelihood
        Reading likelihood of the frozen model.
    prior_lower, prior_upper : array_like, shape (3,)
        Uniform prior box; the angle range may be the whole circle
        (``upper[2] - lower[2] = 2 pi``).
    n_particles : int
        Number of particles P >= 2.
    rng : numpy.random.Generator
        Source of all randomness.
    resample_threshold : float
        Resample when ESS < ``resample_threshold * P``; in (0, 1].
    proposal_fraction : float
        Fraction of particles given a contact-set move per contact batch, and
        the contact share of recovery candidates; in [0, 1].  Contact moves
        need the model's ``values`` grid; without it they are disabled.
    mh_steps : int
        Random-walk Metropolis-Hastings sweeps after a resample (>= 0).
    jitter_scale : float
        Initial multiplier ``s`` of the particle covariance in the random-walk
        proposal (> 0); adapted within ``[0.05, 3]`` from the acceptance rate.
    jitter_floor : array_like, shape (3,), optional
        Smallest random-walk standard deviation per axis (> 0); default
        ``1e-3`` times the prior box widths.
    history_cell : float, optional
        Cell size of the compact history in W's length units (>= 0, 0 keeps
        exact positions); default 1/400 of the model domain's shorter side.
    mh_budget : int
        Most (particle, history entry) likelihood evaluations spent on
        random-walk sweeps per resample (>= 1); at least one sweep is made
        when ``mh_steps >= 1``.
    search_box : tuple of array_like, optional
        ``(lower, upper)`` of W: restrict the prior to poses that keep the
        model's environment inside it (needs the model's ``values``).
    support_level : float
        In (0, 1]: cells with ``p`` above the background by this share of the
        model's contrast make the environment that must stay in W
        (:func:`~ergoloc.localization.prior.environment_support`).
    global_sweeps : int
        Independence sweeps per global move (>= 0; 0 disables them).  Global
        moves need the model's ``values`` grid (for the default grid).
    global_grid : tuple of int, optional
        Cells ``(n_x, n_y, n_phi)`` of the global proposal; default two model
        cells per translation cell (4 to 48 per axis) and 64 angles per turn.
    """

    def __init__(self, likelihood: ContactLikelihood, prior_lower, prior_upper,
                 n_particles: int = 1000, *, rng: np.random.Generator,
                 resample_threshold: float = 0.5, proposal_fraction: float = 0.3,
                 mh_steps: int = 3, jitter_scale: float = 0.5, jitter_floor=None,
                 history_cell: float | None = None, mh_budget: int = 3_000_000,
                 search_box=None, support_level: float = 0.5, global_sweeps: int = 3,
                 global_grid=None):
        if not isinstance(likelihood, ContactLikelihood):
            raise ValueError("likelihood: must be a ContactLikelihood")
        if not isinstance(rng, np.random.Generator):
            raise ValueError("rng: must be a numpy.random.Generator")
        if int(n_particles) < 2:
            raise ValueError(f"n_particles: must be >= 2, got {n_particles}")
        if not 0.0 < resample_threshold <= 1.0:
            raise ValueError(f"resample_threshold: must be in (0, 1], got {resample_threshold}")
        if not 0.0 <= proposal_fraction <= 1.0:
            raise ValueError(f"proposal_fraction: must be in [0, 1], got {proposal_fraction}")
        if int(mh_steps) < 0:
            raise ValueError(f"mh_steps: must be >= 0, got {mh_steps}")
        if not jitter_scale > 0:
            raise ValueError(f"jitter_scale: must be > 0, got {jitter_scale}")
        if int(mh_budget) < 1:
            raise ValueError(f"mh_budget: must be >= 1, got {mh_budget}")
        if not 0.0 < support_level <= 1.0:
            raise ValueError(f"support_level: must be in (0, 1], got {support_level}")
        if int(global_sweeps) < 0:
            raise ValueError(f"global_sweeps: must be >= 0, got {global_sweeps}")
        if global_grid is not None and (np.shape(global_grid) != (3,)
                                        or min(int(n) for n in global_grid) < 1):
            raise ValueError(f"global_grid: must be 3 cell counts >= 1, got {global_grid!r}")
        self.likelihood = likelihood
        self.prior = _make_prior(likelihood.model, prior_lower, prior_upper, search_box,
                                 support_level)
        self.rng = rng
        self.n_particles = int(n_particles)
        self.resample_threshold = float(resample_threshold)
        self.proposal_fraction = float(proposal_fraction)
        self.mh_steps = int(mh_steps)
        self.mh_budget = int(mh_budget)
        widths = self.prior.upper - self.prior.lower
        widths[2] = self.prior.angle_width
        floor = 1e-3 * widths if jitter_floor is None else np.asarray(jitter_floor, dtype=float)
        if floor.shape != (3,) or not np.all(floor > 0):
            raise ValueError(f"jitter_floor: must be 3 positive numbers, got {floor.tolist()}")
        self.jitter_floor = floor
        model = likelihood.model
        if history_cell is None:
            history_cell = float(np.min(np.asarray(model.upper) - np.asarray(model.lower))) / 400
        self._history = MeasurementHistory(history_cell)
        self._proposal = (ContactProposal(model, self.prior)
                          if getattr(model, "values", None) is not None else None)
        self.global_sweeps = int(global_sweeps)
        self._global = None
        if self.global_sweeps and (global_grid is not None
                                   or getattr(model, "values", None) is not None):
            grid = _global_grid(self.prior, model) if global_grid is None else global_grid
            self._global = PoseGridProposal(self.prior, grid)
        self._n_contacts = 0
        self._next_global = _FIRST_GLOBAL
        self._particles = self.prior.sample(self.n_particles, rng)
        self._log_w = np.zeros(self.n_particles)
        self._ll_contact = np.zeros(self.n_particles)
        self._ll_free = np.zeros(self.n_particles)
        self._last_contact: np.ndarray | None = None
        self._rw_scale = float(jitter_scale)
        self._counts = dict(updates=0, resamples=0, collapse_recoveries=0, rw_proposed=0,
                            rw_accepted=0, contact_proposed=0, contact_accepted=0,
                            recovery_proposed=0, recovery_accepted=0, global_moves=0,
                            global_proposed=0, global_accepted=0)
        self._last_rw_acceptance = float("nan")

    # ------------------------------------------------------------------ state
    @property
    def particles(self) -> np.ndarray:
        """Particles ``(t_x, t_y, phi)``, shape (P, 3) (a copy)."""
        return self._particles.copy()

    @property
    def log_weights(self) -> np.ndarray:
        """Unnormalized log-weights, shape (P,), largest 0 (``-inf`` = zero weight)."""
        return self._log_w.copy()

    @property
    def weights(self) -> np.ndarray:
        """Normalized weights, shape (P,)."""
        return normalize_log_weights(self._log_w)

    @property
    def ess(self) -> float:
        """Effective sample size ``1 / sum w_i^2``."""
        return effective_sample_size(self._log_w)

    @property
    def history(self) -> MeasurementHistory:
        """The compact reading history."""
        return self._history

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Weighted mean pose (circular mean angle) and covariance.

        Returns
        -------
        theta : ndarray, shape (3,)
        cov : ndarray, shape (3, 3)
            Angle deviations wrapped to ``[-pi, pi)``.
        """
        return weighted_estimate(self._particles, self.weights)

    def best_particle(self) -> np.ndarray:
        """The particle of highest posterior ``p_0 exp(L_n)``, shape (3,)."""
        return self._particles[int(np.argmax(self._hist_ll))].copy()

    def history_log_likelihood(self, theta, readings: bool | None = None) -> np.ndarray:
        """``L_n(theta)``: log-likelihood of the stored history.

        Parameters
        ----------
        theta : array_like, shape (P, 3)
        readings : bool, optional
            Only the history entries with this reading (``True``: contacts);
            default all.

        Returns
        -------
        ndarray, shape (P,)
        """
        h = self._history
        keep = slice(None) if readings is None else h.readings == readings
        return self.likelihood.log_likelihood(theta, h.points[keep], h.readings[keep],
                                              h.counts[keep])

    def diagnostics(self) -> dict:
        """Filter health, to tell a search failure from a model error.

        Returns
        -------
        dict
            ``ess``, ``n_particles``, ``updates``, ``n_readings``,
            ``history_size``, ``resamples``, ``collapse_recoveries``,
            ``mh_proposed`` and ``mh_acceptance`` (random-walk moves, over the
            run), ``mh_last_acceptance``,
            ``rw_scale``, ``contact_proposed``, ``contact_acceptance``,
            ``recovery_acceptance``, ``global_moves``, ``global_acceptance``,
            ``n_invalid`` (particles with non-finite
            history log-likelihood), ``history_ll_estimate`` (of the mean
            pose), ``history_ll_best`` (best particle) and ``best_particle``.
            A true pose whose ``history_log_likelihood`` is far above
            ``history_ll_best`` means a search failure; one far below means a
            model error.
        """
        c = self._counts
        theta, _ = self.estimate()

        def rate(acc, prop):
            return acc / prop if prop else float("nan")

        best = self.best_particle()
        return dict(
            ess=self.ess, n_particles=self.n_particles, updates=c["updates"],
            n_readings=self._history.n_readings, history_size=len(self._history),
            resamples=c["resamples"], collapse_recoveries=c["collapse_recoveries"],
            mh_proposed=c["rw_proposed"], mh_acceptance=rate(c["rw_accepted"], c["rw_proposed"]),
            mh_last_acceptance=self._last_rw_acceptance, rw_scale=self._rw_scale,
            contact_proposed=c["contact_proposed"],
            contact_acceptance=rate(c["contact_accepted"], c["contact_proposed"]),
            recovery_acceptance=rate(c["recovery_accepted"], c["recovery_proposed"]),
            global_moves=c["global_moves"],
            global_acceptance=rate(c["global_accepted"], c["global_proposed"]),
            n_invalid=int(np.sum(~np.isfinite(self._hist_ll))),
            history_ll_estimate=float(self.history_log_likelihood(theta[None])[0]),
            history_ll_best=float(np.max(self._hist_ll)), best_particle=best.tolist(),
        )

    # ----------------------------------------------------------------- update
    def update(self, points, readings) -> None:
        """Assimilate a batch of readings (paper Algorithm 3, line 6).

        Parameters
        ----------
        points : array_like, shape (N, 2)
            Search-space positions of the readings (N may be 0).
        readings : array_like of {0, 1}, shape (N,)
        """
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
            raise ValueError(f"points: must be a finite array of shape (N, 2), got {pts.shape}")
        y = as_readings(readings, pts.shape[0])
        if pts.shape[0] == 0:
            return
        self._counts["updates"] += 1
        snapped = self._history.add(pts, y)
        log_p = self.likelihood.log_prob(self._particles, snapped, y)
        inc_contact = np.sum(log_p[:, y], axis=1)
        inc_free = np.sum(log_p[:, ~y], axis=1)
        bad = ~np.isfinite(inc_contact + inc_free)
        inc_contact[bad] = inc_free[bad] = -np.inf
        self._ll_contact += inc_contact
        self._ll_free += inc_free
        self._log_w += inc_contact + inc_free
        if np.any(y):
            self._last_contact = snapped[np.flatnonzero(y)[-1]]
        self._n_contacts += int(np.sum(y))
        valid_p = np.where(np.isnan(log_p), -np.inf, log_p)
        contradicted = bool(np.any(np.max(valid_p, axis=0) <= self.likelihood.log_floor + 1e-9))
        if contradicted or not np.any(np.isfinite(self._log_w)):
            self._recover()
        else:
            self._log_w -= np.max(self._log_w)
            resampled = self._maybe_resample()
            if np.any(y):
                self._contact_moves(self._last_contact)
            if resampled:
                self._random_walk_moves()
        if self._global is not None and self._n_contacts >= self._next_global:
            while self._next_global <= self._n_contacts:
                self._next_global *= 2
            self._global_moves()

    # -------------------------------------------------------------- internals
    @property
    def _hist_ll(self) -> np.ndarray:
        """Cached ``L_n`` of every particle, shape (P,)."""
        return self._ll_contact + self._ll_free

    def _target(self, theta: np.ndarray, readings: bool, where=None) -> np.ndarray:
        """Contact (``readings=True``) or free-space part of ``L_n``; ``-inf`` outside the
        prior box or where ``where`` is False; shape (M,)."""
        out = np.full(theta.shape[0], -np.inf)
        keep = self.prior.contains(theta)
        if where is not None:
            keep &= where
        if np.any(keep):
            ll = self.history_log_likelihood(theta[keep], readings)
            out[keep] = np.where(np.isfinite(ll), ll, -np.inf)
        return out

    def _maybe_resample(self) -> bool:
        if self.ess >= self.resample_threshold * self.n_particles:
            return False
        idx = systematic_resample(self.weights, self.rng)
        self._particles = self._particles[idx]
        self._ll_contact = self._ll_contact[idx]
        self._ll_free = self._ll_free[idx]
        self._log_w = np.zeros(self.n_particles)
        self._counts["resamples"] += 1
        return True

    def _metropolis(self, idx: np.ndarray, proposal: np.ndarray,
                    log_ratio: np.ndarray) -> np.ndarray:
        """Delayed-acceptance Metropolis-Hastings move of particles ``idx`` to ``proposal``.

        Stage 1 screens with the contact part of the history only (cheap: contacts
        are sparse), ``min(1, exp(dL_contact + log_ratio))``; survivors pass stage
        2 with ``min(1, exp(dL_free))``.  The product is a valid acceptance for the
        full target (Christen & Fox, 2005).  Returns the accepted mask.
        """
        u1, u2 = np.log(self.rng.random((2, idx.size)))
        contact = self._target(proposal, True)
        with np.errstate(invalid="ignore"):
            stage1 = u1 < contact - self._ll_contact[idx] + log_ratio
        free = self._target(proposal, False, where=stage1)
        with np.errstate(invalid="ignore"):
            accept = stage1 & (u2 < free - self._ll_free[idx])
        moved = idx[accept]
        self._particles[moved] = proposal[accept]
        self._ll_contact[moved] = contact[accept]
        self._ll_free[moved] = free[accept]
        return accept

    def _angle_spread(self) -> float:
        _, cov = self.estimate()
        return float(np.clip(np.sqrt(max(cov[2, 2], 0.0)), self.jitter_floor[2], np.pi))

    def _contact_moves(self, contact: np.ndarray) -> None:
        if self._proposal is None or not self._proposal.available:
            return
        m = int(round(self.proposal_fraction * self.n_particles))
        if m == 0:
            return
        rng = self.rng
        idx = rng.choice(self.n_particles, size=m, replace=False)
        local = rng.random(m) < 0.5
        phi = np.where(local, self._particles[idx, 2] + self._angle_spread() * rng.normal(size=m),
                       self.prior.sample_angle(m, rng))
        proposal, log_q_new = self._proposal.sample(contact, m, rng, phi=wrap_angle(phi))
        log_q_old = self._proposal.log_point_density(self._particles[idx], contact)
        accept = self._metropolis(idx, proposal, log_q_old - log_q_new)
        self._counts["contact_proposed"] += m
        self._counts["contact_accepted"] += int(np.sum(accept))

    def _random_walk_moves(self) -> None:
        cost = self.n_particles * max(len(self._history), 1)
        steps = min(self.mh_steps, max(1, self.mh_budget // cost))
        idx = np.arange(self.n_particles)
        for _ in range(steps):
            _, cov = self.estimate()
            cov = self._rw_scale ** 2 * cov + np.diag(self.jitter_floor ** 2)
            chol = np.linalg.cholesky(cov)
            proposal = self._particles + self.rng.normal(size=(self.n_particles, 3)) @ chol.T
            proposal[:, 2] = wrap_angle(proposal[:, 2])
            accept = self._metropolis(idx, proposal, np.zeros(self.n_particles))
            rate = float(np.mean(accept))
            self._last_rw_acceptance = rate
            self._counts["rw_proposed"] += self.n_particles
            self._counts["rw_accepted"] += int(np.sum(accept))
            if rate < _TARGET_ACCEPTANCE[0]:
                self._rw_scale = max(self._rw_scale * 0.7, _SCALE_RANGE[0])
            elif rate > _TARGET_ACCEPTANCE[1]:
                self._rw_scale = min(self._rw_scale * 1.4, _SCALE_RANGE[1])

    def _global_moves(self) -> None:
        """Independence sweeps with the pose-grid proposal; see the module docstring."""
        h = self._history
        contact = h.readings
        self._global.fit(self.likelihood, h.points[contact], h.counts[contact], self.rng)
        if not self._global.available:
            return
        self._counts["global_moves"] += 1
        self._maybe_resample()
        idx = np.arange(self.n_particles)
        for _ in range(self.global_sweeps):
            proposal, log_q_new = self._global.sample(self.n_particles, self.rng)
            log_q_old = self._global.log_density(self._particles)
            accept = self._metropolis(idx, proposal, log_q_old - log_q_new)
            self._counts["global_proposed"] += self.n_particles
            self._counts["global_accepted"] += int(np.sum(accept))

    def _mixture_log_density(self, theta: np.ndarray, share: float) -> np.ndarray:
        log_m = np.log1p(-share) + self.prior.log_pdf(theta) if share < 1 else np.full(
            theta.shape[0], -np.inf)
        if share > 0:
            log_q = np.log(share) + self._proposal.log_density(theta, self._last_contact)
            log_m = np.logaddexp(log_m, log_q)
        return log_m

    def _recover(self) -> None:
        """Search the prior and the contact set again; see the module docstring."""
        self._counts["collapse_recoveries"] += 1
        rng, n = self.rng, self.n_particles
        usable = (self._last_contact is not None and self._proposal is not None
                  and self._proposal.available)
        n_contact = int(round(self.proposal_fraction * n)) if usable else 0
        share = n_contact / n
        candidates = self.prior.sample(n - n_contact, rng)
        if n_contact:
            candidates = np.concatenate(
                [candidates, self._proposal.sample(self._last_contact, n_contact, rng)[0]])
        candidates = candidates[rng.permutation(n)]
        log_m = self._mixture_log_density(candidates, share)
        if not np.any(np.isfinite(self._log_w)):
            self._particles = candidates
            self._ll_contact = self._target(candidates, True)
            self._ll_free = self._target(candidates, False)
            with np.errstate(invalid="ignore"):
                log_iw = self._hist_ll - log_m
            log_iw[~np.isfinite(log_iw)] = -np.inf
            self._log_w = log_iw - np.max(log_iw) if np.any(np.isfinite(log_iw)) else np.zeros(n)
        else:
            self._log_w -= np.max(self._log_w)
            self._maybe_resample()
            log_ratio = self._mixture_log_density(self._particles, share) - log_m
            accept = self._metropolis(np.arange(n), candidates, log_ratio)
            self._counts["recovery_proposed"] += n
            self._counts["recovery_accepted"] += int(np.sum(accept))
        self._maybe_resample()
        self._random_walk_moves()
