"""SE(2) particle filter for a static environment pose (paper Sec. VI-B, Eq. 9).

The belief over ``theta = (t_x, t_y, phi)`` is a set of particles with
log-weights.  theta is static, so after ``n`` readings the target is known
in closed form, ``pi_n(theta) ∝ p_0(theta) exp(L_n(theta))`` with ``L_n``
the history log-likelihood (:class:`~ergoloc.localization.likelihood.ContactLikelihood`),
and every particle carries its ``L_n``.  The history is stored compactly
and decorrelated (:class:`~ergoloc.localization.history.MeasurementHistory`):
readings repeated in one cell of W count once.

This class only orchestrates; the prior is
:func:`~ergoloc.localization.prior.filter_prior`, the moves are the kernels
of :mod:`ergoloc.localization.moves`, every setting is a field of
:class:`~ergoloc.localization.filter_settings.FilterSettings`.  One
:meth:`ParticleFilter.update`:

1. **Weight** by the readings that are new to the history.
2. **Collapse check.**  If a new reading is at the clip floor under every
   particle, or no weight is finite, the set contradicts the data:
   **recovery** (the recovery kernel as importance sampler when no weight is
   finite, else as independence proposal), then resample and random walk.
3. Otherwise **resample** systematically when ``ESS < resample_threshold P``,
   **contact-set moves** after a contact, **random-walk** sweeps after a
   resample (as many of ``mh_steps`` as fit in ``mh_budget`` evaluations).
4. **Global moves** on their schedule: at ``global_first`` contacts and every
   doubling, every ``global_period`` readings, and whenever the best
   particle's ``L_n`` falls ``global_margin`` nats below that of the last
   search's optimum (tracked on the new readings), the certified global
   search runs and ``global_sweeps`` independence sweeps propose its modes.

Every move is a Metropolis-Hastings step with delayed acceptance (Christen &
Fox, 2005): screened with the contact part of ``L_n`` (sparse, cheap), then
the free part, so ``pi_n`` stays invariant and weights are untouched.

Recommended import::

    from ergoloc.localization.particle_filter import ParticleFilter
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.filter_settings import FilterSettings
from ergoloc.localization.global_search import GlobalSearch
from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.likelihood import ContactLikelihood, as_readings
from ergoloc.localization.moves import (
    ContactSetMove,
    GlobalMove,
    Move,
    MoveContext,
    ParticleState,
    RandomWalkMove,
    RecoveryMove,
)
from ergoloc.localization.prior import filter_prior, model_cell
from ergoloc.localization.proposals import ContactProposal
from ergoloc.localization.resampling import effective_sample_size, systematic_resample
from ergoloc.models import GridModel


def _history(model, cfg: FilterSettings) -> MeasurementHistory:
    """The filter's history with the settings' cell and decorrelation (defaults from the model)."""
    extent = float(np.min(np.asarray(model.upper) - np.asarray(model.lower)))
    cell = extent / 400 if cfg.history_cell is None else cfg.history_cell
    decorrelation = cfg.decorrelation
    if decorrelation == "model":
        decorrelation = model_cell(model) if hasattr(model, "values") else extent / 64
    return MeasurementHistory(cell, decorrelation)


class ParticleFilter:
    """Particle filter over theta = (t_x, t_y, phi) made of interchangeable move kernels.

    Parameters
    ----------
    likelihood : ContactLikelihood
    prior_lower, prior_upper : array_like, shape (3,)
        Uniform prior box; the angle range may be the whole circle.
    n_particles : int
        Number of particles P >= 2.
    rng : numpy.random.Generator
        Source of all randomness.
    search_box : tuple of array_like, optional
        ``(lower, upper)`` of W: restrict the prior to poses that keep the
        model's environment inside it (needs the model's ``values``).
    settings : FilterSettings, optional
    **overrides
        Fields of :class:`FilterSettings` (e.g. ``mh_steps=0``).
    """

    def __init__(self, likelihood: ContactLikelihood, prior_lower, prior_upper,
                 n_particles: int = 1000, *, rng: np.random.Generator, search_box=None,
                 settings: FilterSettings | None = None, **overrides):
        if not isinstance(likelihood, ContactLikelihood):
            raise ValueError("likelihood: must be a ContactLikelihood")
        if not isinstance(rng, np.random.Generator):
            raise ValueError("rng: must be a numpy.random.Generator")
        if int(n_particles) != n_particles or n_particles < 2:
            raise ValueError(f"n_particles: must be an integer >= 2, got {n_particles}")
        base = FilterSettings() if settings is None else settings
        self.settings = cfg = FilterSettings.from_mapping(
            {**{k: getattr(base, k) for k in base.__dataclass_fields__}, **overrides})
        self.likelihood = likelihood
        model = likelihood.model
        self.prior = filter_prior(model, prior_lower, prior_upper, search_box, cfg.support_level)
        self.rng = rng
        self.n_particles = int(n_particles)
        widths = np.r_[self.prior.upper[:2] - self.prior.lower[:2], self.prior.angle_width]
        floor = 1e-3 * widths if cfg.jitter_floor is None else np.asarray(cfg.jitter_floor)
        self.jitter_floor = floor
        self._context = MoveContext(self.prior, _history(model, cfg))
        contact = ContactProposal(model, self.prior) if hasattr(model, "values") else None
        self.moves = {"random_walk": RandomWalkMove(floor, cfg.jitter_scale),
                      "recovery": RecoveryMove(self.prior, contact, cfg.proposal_fraction)}
        if contact is not None:
            self.moves["contact_set"] = ContactSetMove(contact, cfg.proposal_fraction, floor[2])
        if cfg.global_sweeps and isinstance(model, GridModel):
            search = GlobalSearch(likelihood, self.prior, resolution=cfg.global_resolution)
            self.moves["global"] = GlobalMove(search, cfg.global_std, cfg.global_prior_share)
        self.state = ParticleState(self.prior.sample(self.n_particles, rng),
                                   np.zeros(self.n_particles), np.zeros(self.n_particles),
                                   np.zeros(self.n_particles))
        self._counts = dict(updates=0, resamples=0, collapse_recoveries=0)
        self._n_contacts = 0
        self._next_global = cfg.global_first
        self._last_search_readings = 0
        self._optimum: np.ndarray | None = None
        self._optimum_ll = -np.inf

    # ------------------------------------------------------------------ state
    @property
    def particles(self) -> np.ndarray:
        """Particles ``(t_x, t_y, phi)``, shape (P, 3) (a copy)."""
        return self.state.particles.copy()

    @property
    def log_weights(self) -> np.ndarray:
        """Unnormalized log-weights, shape (P,), largest 0 (``-inf`` = zero weight)."""
        return self.state.log_w.copy()

    @property
    def weights(self) -> np.ndarray:
        """Normalized weights, shape (P,)."""
        return self.state.weights

    @property
    def ess(self) -> float:
        """Effective sample size ``1 / sum w_i^2``."""
        return effective_sample_size(self.state.log_w)

    @property
    def history(self) -> MeasurementHistory:
        """The compact reading history."""
        return self._context.history

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Weighted mean pose (circular mean angle) and covariance, shapes (3,), (3, 3)."""
        return self.state.estimate()

    def best_particle(self) -> np.ndarray:
        """The particle of highest ``L_n``, shape (3,)."""
        return self.state.particles[int(np.argmax(self.state.log_likelihood))].copy()

    def history_log_likelihood(self, theta, readings: bool | None = None) -> np.ndarray:
        """``L_n(theta)`` over the stored history (only contacts or free readings if asked).

        Parameters
        ----------
        theta : array_like, shape (P, 3)
        readings : bool, optional

        Returns
        -------
        ndarray, shape (P,)
        """
        h = self.history
        keep = slice(None) if readings is None else h.readings == readings
        return self.likelihood.log_likelihood(theta, h.points[keep], h.readings[keep],
                                              h.counts[keep])

    def global_optimum(self):
        """Run the certified global search on the whole history now.

        Returns
        -------
        SearchResult or None
            None without a global kernel or before any reading.
        """
        move = self.moves.get("global")
        if move is None or len(self.history) == 0:
            return None
        h = self.history
        return move.search.search(h.points, h.readings, h.counts)

    def diagnostics(self) -> dict:
        """Filter health, to tell a search failure from a model error.

        Returns
        -------
        dict
            ``ess``, ``n_particles``, ``updates``, ``n_readings``,
            ``history_size``, ``resamples``, ``collapse_recoveries``,
            ``moves`` (per kernel: ``proposed``, ``accepted``, ``acceptance``),
            ``mh_proposed``, ``mh_acceptance``, ``mh_last_acceptance``,
            ``rw_scale``, ``contact_proposed``, ``contact_acceptance``,
            ``recovery_acceptance``, ``global_moves`` (searches run),
            ``global_acceptance``, ``n_invalid`` (particles with non-finite
            ``L_n``), ``history_ll_estimate`` (of the mean pose),
            ``history_ll_best`` (best particle) and ``best_particle``.
        """
        theta, _ = self.estimate()
        stats = {name: move.statistics() for name, move in self.moves.items()}
        nan = {"proposed": 0, "acceptance": float("nan")}
        rw = self.moves["random_walk"]
        return dict(
            ess=self.ess, n_particles=self.n_particles, **self._counts,
            n_readings=self.history.n_readings, history_size=len(self.history), moves=stats,
            mh_proposed=rw.proposed, mh_acceptance=rw.acceptance,
            mh_last_acceptance=rw.last_acceptance, rw_scale=rw.scale,
            contact_proposed=stats.get("contact_set", nan)["proposed"],
            contact_acceptance=stats.get("contact_set", nan)["acceptance"],
            recovery_acceptance=stats["recovery"]["acceptance"],
            global_moves=getattr(self.moves.get("global"), "searches", 0),
            global_acceptance=stats.get("global", nan)["acceptance"],
            n_invalid=int(np.sum(~np.isfinite(self.state.log_likelihood))),
            history_ll_estimate=float(self.history_log_likelihood(theta[None])[0]),
            history_ll_best=float(np.max(self.state.log_likelihood)),
            best_particle=self.best_particle().tolist())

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
        snapped, new = self.history.add_counted(pts, y)
        if np.any(y):
            self._context.last_contact = snapped[np.flatnonzero(y)[-1]]
        self._n_contacts += int(np.sum(y))
        contradicted = self._weight(snapped[new], y[new])
        st = self.state
        if contradicted or not np.any(np.isfinite(st.log_w)):
            self._recover()
        else:
            st.log_w -= np.max(st.log_w)
            resampled = self._maybe_resample()
            if np.any(y):
                self._run("contact_set")
            if resampled:
                self._random_walk()
        if self._global_due():
            self._global()

    # -------------------------------------------------------------- internals
    def _weight(self, points: np.ndarray, y: np.ndarray) -> bool:
        """Add the readings' log-likelihoods; whether one is at the floor for every particle."""
        st = self.state
        log_p = self.likelihood.log_prob(st.particles, points, y)
        inc_contact, inc_free = np.sum(log_p[:, y], axis=1), np.sum(log_p[:, ~y], axis=1)
        bad = ~np.isfinite(inc_contact + inc_free)
        inc_contact[bad] = inc_free[bad] = -np.inf
        st.ll_contact += inc_contact
        st.ll_free += inc_free
        st.log_w += inc_contact + inc_free
        if self._optimum is not None:
            self._optimum_ll += float(self.likelihood.log_likelihood(self._optimum[None],
                                                                     points, y)[0])
        valid = np.where(np.isnan(log_p), -np.inf, log_p)
        return bool(points.shape[0] and np.any(np.max(valid, axis=0)
                                               <= self.likelihood.log_floor + 1e-9))

    def _target(self, theta: np.ndarray, readings: bool, where=None) -> np.ndarray:
        """Contact or free part of ``L_n``, ``-inf`` outside the prior or where not ``where``."""
        out = np.full(theta.shape[0], -np.inf)
        keep = self.prior.contains(theta)
        if where is not None:
            keep &= where
        if np.any(keep):
            ll = self.history_log_likelihood(theta[keep], readings)
            out[keep] = np.where(np.isfinite(ll), ll, -np.inf)
        return out

    def _maybe_resample(self) -> bool:
        if self.ess >= self.settings.resample_threshold * self.n_particles:
            return False
        self.state.take(systematic_resample(self.weights, self.rng))
        self._counts["resamples"] += 1
        return True

    def _metropolis(self, idx: np.ndarray, proposal: np.ndarray,
                    log_ratio: np.ndarray) -> np.ndarray:
        """Delayed-acceptance Metropolis-Hastings step; returns the accepted mask."""
        st = self.state
        u1, u2 = np.log(self.rng.random((2, idx.size)))
        contact = self._target(proposal, True)
        with np.errstate(invalid="ignore"):
            stage1 = u1 < contact - st.ll_contact[idx] + log_ratio
        free = self._target(proposal, False, where=stage1)
        with np.errstate(invalid="ignore"):
            accept = stage1 & (u2 < free - st.ll_free[idx])
        moved = idx[accept]
        st.particles[moved] = proposal[accept]
        st.ll_contact[moved] = contact[accept]
        st.ll_free[moved] = free[accept]
        return accept

    def _run(self, name: str) -> bool:
        """Calibrate the kernel and make one move with it; whether it proposed."""
        move: Move | None = self.moves.get(name)
        if move is None or not move.calibrate(self.state, self._context, self.rng):
            return False
        idx, proposal, log_ratio = move.propose(self.state, self.rng)
        move.record(self._metropolis(idx, proposal, log_ratio))
        return True

    def _random_walk(self) -> None:
        cost = self.n_particles * max(len(self.history), 1)
        for _ in range(min(self.settings.mh_steps, max(1, self.settings.mh_budget // cost))):
            self._run("random_walk")

    def _global_due(self) -> bool:
        if "global" not in self.moves or self._n_contacts < self.settings.global_first:
            return False
        if self._n_contacts >= self._next_global:
            while self._next_global <= self._n_contacts:
                self._next_global *= 2
            return True
        n = self.history.n_readings
        if n - self._last_search_readings >= self.settings.global_period:
            return True
        return self._optimum_ll - float(np.max(self.state.log_likelihood)) > \
            self.settings.global_margin

    def _global(self) -> None:
        move = self.moves["global"]
        if not move.calibrate(self.state, self._context, self.rng):
            return
        self._last_search_readings = self.history.n_readings
        self._optimum = move.result.polished
        self._optimum_ll = move.result.polished_log_likelihood
        self._maybe_resample()
        for _ in range(self.settings.global_sweeps):
            idx, proposal, log_ratio = move.propose(self.state, self.rng)
            move.record(self._metropolis(idx, proposal, log_ratio))

    def _recover(self) -> None:
        """Search the prior and the contact set again (see the module docstring)."""
        self._counts["collapse_recoveries"] += 1
        st, move = self.state, self.moves["recovery"]
        move.calibrate(st, self._context, self.rng)
        if not np.any(np.isfinite(st.log_w)):
            theta, log_m = move.candidates(self.n_particles, self.rng)
            st.particles = theta
            st.ll_contact = self._target(theta, True)
            st.ll_free = self._target(theta, False)
            with np.errstate(invalid="ignore"):
                log_iw = st.log_likelihood - log_m
            log_iw[~np.isfinite(log_iw)] = -np.inf
            st.log_w = (log_iw - np.max(log_iw) if np.any(np.isfinite(log_iw))
                        else np.zeros(self.n_particles))
        else:
            st.log_w -= np.max(st.log_w)
            self._maybe_resample()
            self._run("recovery")
        self._maybe_resample()
        self._random_walk()
