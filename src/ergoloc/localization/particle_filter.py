"""Particle filter for a static environment pose in SE(2) or SE(3) (paper Sec. VI-B, Eq. 9).

theta = (t_x, t_y, phi) for a 2-D model, theta = (t, r) (``r`` a rotation
vector, :mod:`ergoloc.world.transform3`) for a 3-D one, is static, so after
``n`` readings the target is ``pi_n(theta) ∝ p_0(theta) exp(L_n(theta))``,
``L_n`` the log-likelihood of the compact, decorrelated history
(:mod:`ergoloc.localization.history`); every particle carries its ``L_n``.
This class only orchestrates: the prior is
:func:`~ergoloc.localization.prior3.pose_prior` (in SE(3) a translation box
times a rotation ball), the moves are the kernels of
:mod:`ergoloc.localization.moves` (each a Metropolis-Hastings step that
leaves ``pi_n`` invariant, weights untouched; in SE(3) they compose on the
group), the estimate averages angles on the circle or rotations as
quaternions (:mod:`ergoloc.localization.estimate`), the settings are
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
   sweeps around its modes (in SE(3) a randomized search,
   :mod:`ergoloc.localization.se3_search`);
5. **change points** in SE(2) (:mod:`~ergoloc.localization.change_point`):
   when the environment is found to have moved at reading ``k``, the history
   restarts at ``k`` and the particles are drawn again; until then nothing of
   it touches the particles or the random stream.

Recommended import::

    from ergoloc.localization.particle_filter import ParticleFilter
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.change_point import make_detector, restart_candidates
from ergoloc.localization.diagnostics import filter_diagnostics
from ergoloc.localization.estimate import supported_estimate
from ergoloc.localization.filter_settings import FilterSettings
from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.likelihood import ContactLikelihood, as_readings
from ergoloc.localization.moves import Move, MoveContext, ParticleState, make_moves, metropolis
from ergoloc.localization.prior3 import pose_prior
from ergoloc.localization.resampling import effective_sample_size, systematic_resample
from ergoloc.validation import check_array, check_generator, check_instance, check_integer


class ParticleFilter:
    """Particle filter over theta made of interchangeable move kernels.

    Parameters
    ----------
    likelihood : ContactLikelihood
        Its model's dimension sets the group: SE(2) poses ``(t_x, t_y, phi)``
        for a 2-D model, SE(3) poses ``(t, r)`` for a 3-D one.
    prior_lower, prior_upper : array_like, shape (3,)
        Uniform prior box: SE(2) over ``(t_x, t_y, phi)``, the angle range
        possibly the whole circle; SE(3) over the translation ``t``.
    n_particles : int
        Number of particles P >= 2.
    rng : numpy.random.Generator
        Source of all randomness.
    search_box : tuple of array_like, optional
        ``(lower, upper)`` of W: restrict the prior to poses that keep the
        model's environment inside it (needs the model's ``values``).
    settings : FilterSettings, optional
    prior_max_angle : float, optional
        SE(3) only: rotations within this geodesic angle of the identity
        (rad, in (0, pi]); default uniform over SO(3).
    **overrides
        Fields of :class:`FilterSettings` (e.g. ``mh_steps=0``).
    """

    def __init__(self, likelihood: ContactLikelihood, prior_lower, prior_upper,
                 n_particles: int = 1000, *, rng: np.random.Generator, search_box=None,
                 settings: FilterSettings | None = None, prior_max_angle: float | None = None,
                 **overrides):
        check_instance("likelihood", likelihood, ContactLikelihood)
        check_generator("rng", rng)
        check_integer("n_particles", n_particles, 2)
        self.settings = cfg = (FilterSettings() if settings is None else settings).updated(
            **overrides)
        self.likelihood = likelihood
        model = likelihood.model
        self.rng = rng
        self.prior, widths = pose_prior(model, likelihood.pose_dim, prior_lower, prior_upper,
                                        search_box, prior_max_angle, cfg.support_level, rng)
        self.n_particles = int(n_particles)
        self.jitter_floor = floor = cfg.floor_for(widths)
        self._context = MoveContext(self.prior, MeasurementHistory.for_model(
            model, cfg.history_cell, cfg.decorrelation))
        self.moves = make_moves(likelihood, self.prior, cfg, floor)
        self.detector = make_detector(self.moves, cfg, self.history)
        #: Readings (indices over the whole run) at which a change point was declared.
        self.change_points: list[int] = []
        zeros = np.zeros(self.n_particles)
        self.state = ParticleState(self.prior.sample(self.n_particles, rng), zeros,
                                   zeros.copy(), zeros.copy())
        #: Updates, resamples and collapse recoveries so far (see :meth:`diagnostics`).
        self.counts = dict(updates=0, resamples=0, collapse_recoveries=0)
        self._n_contacts = 0

    # ------------------------------------------------------------------ state
    @property
    def particles(self) -> np.ndarray:
        """Particles ``(t_x, t_y, phi)`` or ``(t, r)``, shape (P, k) (a copy)."""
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
        """Weighted mean pose, unless the history contradicts it by ``estimate_margin`` nats
        (:func:`~ergoloc.localization.estimate.supported_estimate`), and the covariance
        about it, shapes (k,), (k, k)."""
        s, st, found = self.settings, self.state, getattr(self.moves.get("global"), "result", None)
        return supported_estimate(st.particles, st.weights, st.log_likelihood,
                                  self.history_log_likelihood, s.estimate_window,
                                  s.estimate_margin, () if found is None else (found.polished,))

    def best_particle(self) -> np.ndarray:
        """The particle of highest ``L_n``, shape (k,)."""
        return self.state.particles[int(np.argmax(self.state.log_likelihood))].copy()

    def history_log_likelihood(self, theta, readings: bool | None = None) -> np.ndarray:
        """``L_n(theta)``, shape (P,), for poses ``(P, k)`` over the stored history (only its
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
        return move.search_history(self.state, self.history, self.rng)

    def diagnostics(self) -> dict:
        """Filter health (:func:`~ergoloc.localization.diagnostics.filter_diagnostics`)."""
        return filter_diagnostics(self)

    # ----------------------------------------------------------------- update
    def update(self, points, readings) -> None:
        """Assimilate a batch of readings (paper Algorithm 3, line 6).

        Parameters
        ----------
        points : array_like, shape (N, v)
            Search-space positions of the readings (N may be 0).
        readings : array_like of {0, 1}, shape (N,)
        """
        pts = check_array("points", points, (None, self.likelihood.dim))
        y = as_readings(readings, pts.shape[0])
        if pts.shape[0] == 0:
            return
        self.counts["updates"] += 1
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
        log_p = self.likelihood.log_prob(self.state.particles, points, y)
        self.state.assimilate(log_p, y)
        if "global" in self.moves:
            self.moves["global"].track(self.likelihood, points, y)
        return self.likelihood.ruled_out(log_p)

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
        self.counts["resamples"] += 1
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
        if move is None or not move.ready(self.state, self._context, self._n_contacts, self.rng):
            return
        self._maybe_resample()
        for _ in range(self.settings.global_sweeps):
            self._move(move)

    def _importance(self, theta: np.ndarray, log_m: np.ndarray) -> None:
        """Replace the particles by candidates drawn from ``exp(log_m)`` (weights ``pi / m``)."""
        self.state.replace(theta, self._target(theta, True), self._target(theta, False), log_m)

    def _detect(self, points: np.ndarray, y: np.ndarray, contradicted: bool) -> None:
        """Test for a change point when due, and start a new segment at one."""
        detector = self.detector
        if detector is None:
            return
        detector.add(points, y)
        if not detector.due(contradicted):
            return
        change = detector.test(self.likelihood, self.state.particles, self.best_particle())
        if change is None:
            return
        self.change_points.append(change.reading)
        history, last_contact, self._n_contacts = detector.segment(change.reading)
        self._context = MoveContext(self.prior, history, last_contact)
        search, recovery = self.moves["global"], self.moves["recovery"]
        search.restart(self.state, self._context, self._n_contacts)
        recovery.calibrate(self.state, self._context, self.rng)
        self._importance(*restart_candidates(search, recovery, self.n_particles, self.rng))
        self._maybe_resample()
        self._random_walk()

    def _recover(self) -> None:
        """Search the prior and the contact set again (see the module docstring)."""
        self.counts["collapse_recoveries"] += 1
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
