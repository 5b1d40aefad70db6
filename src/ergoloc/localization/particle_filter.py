"""SE(2) particle filter for a static environment pose (paper Sec. VI-B, Eq. 9).

theta = (t_x, t_y, phi) is static, so after ``n`` readings the target is
``pi_n(theta) ∝ p_0(theta) exp(L_n(theta))``, ``L_n`` the log-likelihood of
the compact, decorrelated history (:mod:`ergoloc.localization.history`);
every particle carries its ``L_n``.  This class only orchestrates: the prior
is :func:`~ergoloc.localization.prior.filter_prior`, the moves are the
kernels of :mod:`ergoloc.localization.moves` (each a Metropolis-Hastings step
that leaves ``pi_n`` invariant, weights untouched), the settings are
:class:`~ergoloc.localization.filter_settings.FilterSettings`.
:meth:`ParticleFilter.update`:

1. **weight** by the readings that count (log-weights, largest 0);
2. on a **collapse** (a new reading at the clip floor under every particle,
   or no finite weight): recovery from the prior and the contact set, as
   importance sampler when no weight is finite and as independence proposal
   otherwise, then resample and random walk;
3. otherwise **resample** when ``ESS < resample_threshold P``, **contact-set
   moves** after a contact, **random-walk** sweeps after a resample (as many
   of ``mh_steps`` as fit in ``mh_budget``);
4. **global moves** on their own schedule (:class:`~ergoloc.localization.moves.GlobalMove`):
   the certified global search of the whole history and independence
   sweeps around its modes;
5. **change points** (:mod:`~ergoloc.localization.change_point`): a
   windowed likelihood-ratio test of whether the environment has moved.
   When it declares a change at reading ``k``, the history restarts with
   the readings since ``k`` (the target becomes
   ``pi(theta) ∝ p_0(theta) exp(L_k..n(theta))``, the posterior given the
   readings since the change point), the global search runs on them, and
   the particles are drawn again by importance sampling from an even
   mixture of the search's modes (with the prior share) and the recovery
   proposal (prior and contact set), then resampled and moved.  Until a
   change is declared, nothing of this touches the particles or the random
   stream.

Recommended import::

    from ergoloc.localization.particle_filter import ParticleFilter
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.change_point import ChangePoint, make_detector
from ergoloc.localization.estimate import mode_estimate
from ergoloc.localization.filter_settings import FilterSettings
from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.likelihood import ContactLikelihood, as_readings
from ergoloc.localization.moves import Move, MoveContext, ParticleState, make_moves, metropolis
from ergoloc.localization.prior import filter_prior
from ergoloc.localization.resampling import effective_sample_size, systematic_resample
from ergoloc.validation import check_array, check_generator, check_instance, check_integer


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
        check_instance("likelihood", likelihood, ContactLikelihood)
        check_generator("rng", rng)
        check_integer("n_particles", n_particles, 2)
        self.settings = cfg = (FilterSettings() if settings is None else settings).updated(
            **overrides)
        self.likelihood = likelihood
        model = likelihood.model
        self.prior = filter_prior(model, prior_lower, prior_upper, search_box, cfg.support_level)
        self.rng = rng
        self.n_particles = int(n_particles)
        widths = np.r_[self.prior.upper[:2] - self.prior.lower[:2], self.prior.angle_width]
        self.jitter_floor = floor = (1e-3 * widths if cfg.jitter_floor is None
                                     else np.asarray(cfg.jitter_floor))
        self._context = MoveContext(self.prior, MeasurementHistory.for_model(
            model, cfg.history_cell, cfg.decorrelation))
        self.moves = make_moves(likelihood, self.prior, cfg, floor)
        self.detector = make_detector(self.moves, cfg, self.history)
        #: Readings (indices over the whole run) at which a change point was declared.
        self.change_points: list[int] = []
        zeros = np.zeros(self.n_particles)
        self.state = ParticleState(self.prior.sample(self.n_particles, rng), zeros,
                                   zeros.copy(), zeros.copy())
        self._counts = dict(updates=0, resamples=0, collapse_recoveries=0)
        self._n_contacts = 0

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
        """The compact reading history of the current segment (since the last change point)."""
        return self._context.history

    @property
    def segment_start(self) -> int:
        """Index of the first reading of the current segment (0 before any change point)."""
        return self.change_points[-1] if self.change_points else 0

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Weighted mean pose (circular mean angle) and covariance, shapes (3,), (3, 3)."""
        return self.state.estimate()

    def mode_estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean of the heaviest mode, never between two modes, and the covariance about it
        (:func:`~ergoloc.localization.estimate.mode_estimate`, ``settings.estimate_window``)."""
        return mode_estimate(self.state.particles, self.weights, self.settings.estimate_window)

    def best_particle(self) -> np.ndarray:
        """The particle of highest ``L_n``, shape (3,)."""
        return self.state.particles[int(np.argmax(self.state.log_likelihood))].copy()

    def history_log_likelihood(self, theta, readings: bool | None = None) -> np.ndarray:
        """``L_n(theta)``, shape (P,), for poses ``(P, 3)`` over the stored history (only its
        contacts, ``readings=True``, or free readings, ``False``, if asked)."""
        h = self.history
        keep = slice(None) if readings is None else h.readings == readings
        return self.likelihood.log_likelihood(theta, h.points[keep], h.readings[keep],
                                              h.counts[keep])

    def global_optimum(self):
        """The certified global search of the whole history now (a ``SearchResult``), or
        None without a global kernel or before any reading."""
        move = self.moves.get("global")
        if move is None or len(self.history) == 0:
            return None
        return move.search_history(self.state, self.history)

    def diagnostics(self) -> dict:
        """Filter health, to tell a search failure from a model error.

        Returns
        -------
        dict
            Counts (``updates``, ``n_readings``, ``history_size``,
            ``resamples``, ``collapse_recoveries``, ``global_moves`` = searches),
            ``ess``, ``moves`` (per kernel ``proposed``, ``accepted``,
            ``acceptance``; also flat: ``mh_*``, ``contact_*``, ``recovery_*``,
            ``global_acceptance``, ``rw_scale``), ``n_invalid`` (non-finite
            ``L_n``), ``history_ll_estimate`` (mean pose), ``history_ll_best``,
            ``best_particle``, ``change_points`` (reading indices),
            ``change_tests`` and ``change_gap`` (of the latest test, nats).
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
            best_particle=self.best_particle().tolist(),
            change_points=list(self.change_points),
            change_tests=0 if self.detector is None else self.detector.tests,
            change_gap=float("nan") if self.detector is None else self.detector.last_gap)

    # ----------------------------------------------------------------- update
    def update(self, points, readings) -> None:
        """Assimilate a batch of readings (paper Algorithm 3, line 6).

        Parameters
        ----------
        points : array_like, shape (N, 2)
            Search-space positions of the readings (N may be 0).
        readings : array_like of {0, 1}, shape (N,)
        """
        pts = check_array("points", points, (None, 2))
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
        self._global()
        self._detect(pts, y, contradicted)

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
        if "global" in self.moves:
            self.moves["global"].track(self.likelihood, points, y)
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

    def _run(self, name: str) -> bool:
        """Calibrate the kernel and make one move with it; whether it proposed."""
        move: Move | None = self.moves.get(name)
        if move is None or not move.calibrate(self.state, self._context, self.rng):
            return False
        self._move(move)
        return True

    def _move(self, move: Move) -> None:
        idx, proposal, log_ratio = move.propose(self.state, self.rng)
        move.record(metropolis(self.state, idx, proposal, log_ratio, self._target, self.rng,
                               delayed=move.delayed))

    def _random_walk(self) -> None:
        cost = self.n_particles * max(len(self.history), 1)
        for _ in range(min(self.settings.mh_steps, max(1, self.settings.mh_budget // cost))):
            self._run("random_walk")

    def _global(self) -> None:
        """Global moves when their schedule says so (see :class:`GlobalMove`)."""
        move = self.moves.get("global")
        if move is None:
            return
        due = move.due(self._n_contacts, self.history.n_readings,
                       float(np.max(self.state.log_likelihood)))
        if due is None or (due == "search" and not move.calibrate(self.state, self._context,
                                                                  self.rng)):
            return
        self._maybe_resample()
        for _ in range(self.settings.global_sweeps):
            self._move(move)

    def _importance(self, theta: np.ndarray, log_m: np.ndarray) -> None:
        """Replace the particles by candidates drawn from a density ``exp(log_m)``, weighted
        by ``pi / m``."""
        st = self.state
        st.particles = theta
        st.ll_contact = self._target(theta, True)
        st.ll_free = self._target(theta, False)
        with np.errstate(invalid="ignore"):
            log_iw = st.log_likelihood - log_m
        log_iw[~np.isfinite(log_iw)] = -np.inf
        st.log_w = (log_iw - np.max(log_iw) if np.any(np.isfinite(log_iw))
                    else np.zeros(self.n_particles))

    def _detect(self, points: np.ndarray, y: np.ndarray, contradicted: bool) -> None:
        """Test for a change point when due, and start a new segment at one."""
        detector = self.detector
        if detector is None:
            return
        detector.add(points, y)
        if not detector.due(contradicted):
            return
        st = self.state
        old = st.particles[int(np.argmax(st.log_likelihood))]
        change = detector.test(self.likelihood, st.particles, old)
        if change is not None:
            self._restart(change)

    def _restart(self, change: ChangePoint) -> None:
        """The new segment's history, search and particles (see the module docstring)."""
        self.change_points.append(change.reading)
        points, y = self.detector.restart(change.reading)
        history = MeasurementHistory(self.history.cell_size, self.history.decorrelation)
        snapped = history.add(points, y)
        self._context = MoveContext(self.prior, history,
                                    snapped[np.flatnonzero(y)[-1]] if np.any(y) else None)
        self._n_contacts = int(np.sum(y))
        st, rng = self.state, self.rng
        search, recovery = self.moves["global"], self.moves["recovery"]
        search.restart(st, self._context, self._n_contacts)
        recovery.calibrate(st, self._context, rng)
        n = self.n_particles // 2
        theta = np.concatenate([search.mixture.sample(n, rng)[0],
                                recovery.candidates(self.n_particles - n, rng)[0]])
        share = n / self.n_particles
        log_m = np.logaddexp(np.log(share) + search.mixture.log_density(theta),
                             np.log1p(-share) + recovery.log_density(theta))
        self._importance(theta, log_m)
        self._maybe_resample()
        self._random_walk()

    def _recover(self) -> None:
        """Search the prior and the contact set again (see the module docstring)."""
        self._counts["collapse_recoveries"] += 1
        st, move = self.state, self.moves["recovery"]
        move.calibrate(st, self._context, self.rng)
        if not np.any(np.isfinite(st.log_w)):
            self._importance(*move.candidates(self.n_particles, self.rng))
        else:
            st.log_w -= np.max(st.log_w)
            self._maybe_resample()
            self._run("recovery")
        self._maybe_resample()
        self._random_walk()
