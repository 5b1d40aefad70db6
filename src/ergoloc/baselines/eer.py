"""Expected entropy reduction (EER) baseline controller (paper Sec. VII-C, Fig. 6).

Greedy information gathering as compared against ergodic control in the
paper: at every replanning instant draw ``n_candidates`` (200 in the paper)
points uniformly in the search box with the caller's Generator, score each
with the expected entropy reduction ``H(theta) - E[H(theta | y)]`` (a scoring
function supplied by the caller, e.g. :func:`ergoloc.noise.
mutual_information` over the particle belief in stage 2 or
:func:`~ergoloc.baselines.entropy.prediction_entropy` of the model in stage 1),
and track the best point (first one on ties) with the discrete LQR
(:class:`~ergoloc.baselines.lqr.LQRTracker`, default
``Q = diag(1, 1, 0.1, 0.1)``, ``R = 0.01 I``) on the double integrator, or a
speed-limited P controller on the single integrator.  Each candidate is
scored at its end point (the reading expected there), not integrated along
the path to it.

Replanning rule (checked at each :meth:`EERController.control` call, in this
order):

1. ``"start"``: no target yet (after :meth:`~EERController.reset`);
2. ``"flip"``: a reading passed to :meth:`~EERController.observe` differs from
   the one before it (contact made or lost; the caller has updated the
   belief, so the scores changed);
3. ``"arrival"``: the sensing point is within ``arrival_tolerance`` (0.03) of
   the target;
4. ``"timeout"``: the target has been tracked for ``max_target_time`` (3 s).

Updating the model or the particle filter with the readings is the caller's
job; the controller only sees the scoring function, which it calls at
replanning time (so it must reflect the latest belief).

Recommended import::

    from ergoloc.baselines.eer import EERController
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ergoloc.baselines.plant import integrator_plant
from ergoloc.baselines.tracking import make_tracker
from ergoloc.validation import (
    check_box,
    check_generator,
    check_integer,
    check_number,
    check_positive,
)

ScoreFunction = Callable[[np.ndarray], np.ndarray]

_TIME_EPS = 1e-9


class EERController:
    """Greedy expected-entropy-reduction controller with LQR point tracking.

    Parameters
    ----------
    dynamics : ergoloc.dynamics.ControlAffine
        Double integrator (LQR tracking) or single integrator (P tracking).
    lower, upper : array_like, shape (v,)
        Search box; candidates are drawn uniformly inside it.
    dt : float
        Control period in seconds.
    rng : numpy.random.Generator
        Source of the candidate points.
    n_candidates : int
        Candidates per replanning (paper: 200).
    score : callable, optional
        ``score(points (N, v)) -> (N,)`` expected entropy reduction; can be
        set later with :meth:`set_score`.
    arrival_tolerance : float
        Replan when within this distance of the target (domain units).
    max_target_time : float
        Replan after tracking one target this long (seconds).
    replan_on_flip : bool
        Replan when the reading flips.
    Q, R : array_like, optional
        LQR weights (double integrator), see :class:`LQRTracker`.
    gain : float, optional
        P gain in 1/s (single integrator), default 5.
    """

    def __init__(self, dynamics, lower, upper, dt: float, rng: np.random.Generator,
                 n_candidates: int = 200, score: ScoreFunction | None = None,
                 arrival_tolerance: float = 0.03, max_target_time: float = 3.0,
                 replan_on_flip: bool = True, Q=None, R=None, gain: float | None = None):
        self.rng = check_generator("rng", rng)
        self.n_candidates = check_integer("n_candidates", n_candidates, 1)
        self.plant = integrator_plant(dynamics)
        self.lower, self.upper = check_box(lower, upper, names="bounds", dim=self.plant.dim)
        self.dt = check_positive("dt", dt)
        self.arrival_tolerance = check_positive("arrival_tolerance", arrival_tolerance)
        self.max_target_time = check_positive("max_target_time", max_target_time)
        self.replan_on_flip = bool(replan_on_flip)
        self.tracker = make_tracker(self.plant, self.dt, Q=Q, R=R, gain=gain)
        self._score: ScoreFunction | None = None
        if score is not None:
            self.set_score(score)
        self.t: float | None = None
        self.target: np.ndarray | None = None
        self.replan_reason: str | None = None
        self.n_replans = 0
        self.candidates: np.ndarray | None = None
        self.scores: np.ndarray | None = None
        self._target_time = 0.0
        self._last_reading: int | None = None
        self._flipped = False

    def set_score(self, fn: ScoreFunction) -> None:
        """Set the scoring function ``fn(points (N, v)) -> scores (N,)``."""
        if not callable(fn):
            raise ValueError(f"score: must be callable, got {type(fn).__name__}")
        self._score = fn

    def reset(self, x0, t0: float = 0.0) -> None:
        """Start a run at state ``x0`` (shape ``(n,)``) and time ``t0`` (s).

        Clears the target and the reading history; the next :meth:`control`
        plans with reason ``"start"``.
        """
        self.plant.check_state(x0, "x0")
        self.t = check_number("t0", t0)
        self.target = None
        self.replan_reason = None
        self.n_replans = 0
        self.candidates = None
        self.scores = None
        self._last_reading = None
        self._flipped = False

    def observe(self, readings) -> None:
        """Report binary reading(s) taken since the last call.

        Parameters
        ----------
        readings : int or array_like of int, shape (k,)
            Readings in time order, each 0 or 1.  A change of value with
            respect to the previous reading (also across calls) triggers a
            replan at the next :meth:`control` when ``replan_on_flip``.
        """
        arr = np.atleast_1d(np.asarray(readings))
        if arr.ndim != 1 or not np.all(np.isin(arr, (0, 1))):
            raise ValueError("readings: must be 0/1 values in a scalar or 1-D array")
        if arr.size == 0:
            return
        seq = arr.astype(int)
        if self._last_reading is not None:
            seq = np.concatenate([[self._last_reading], seq])
        if self.replan_on_flip and np.any(seq[1:] != seq[:-1]):
            self._flipped = True
        self._last_reading = int(seq[-1])

    def _replan_reason(self, position: np.ndarray) -> str | None:
        if self.target is None:
            return "start"
        if self._flipped:
            return "flip"
        if np.linalg.norm(position - self.target) <= self.arrival_tolerance:
            return "arrival"
        if self.t - self._target_time >= self.max_target_time - _TIME_EPS:
            return "timeout"
        return None

    def _plan(self) -> None:
        v = self.plant.dim
        points = self.rng.uniform(self.lower, self.upper, size=(self.n_candidates, v))
        scores = np.asarray(self._score(points), dtype=float)
        if scores.shape != (self.n_candidates,) or not np.all(np.isfinite(scores)):
            raise ValueError(f"score: must return {self.n_candidates} finite values, got "
                             f"shape {scores.shape}")
        self.candidates = points
        self.scores = scores
        self.target = points[int(np.argmax(scores))].copy()
        self._target_time = self.t
        self.n_replans += 1

    def control(self, x) -> np.ndarray:
        """Control for the next ``dt``, replanning first if the rule says so.

        Parameters
        ----------
        x : array_like, shape (n,)
            Current state.

        Returns
        -------
        u : ndarray, shape (m,)
            ``|u_i| <= u_max[i]``.  Sets :attr:`replan_reason` to the reason of
            a replan made in this call, or ``None``.
        """
        if self.t is None:
            raise RuntimeError("EERController: call reset(x0) before control(x)")
        if self._score is None:
            raise RuntimeError("EERController: call set_score(fn) before control(x)")
        x = self.plant.check_state(x)
        reason = self._replan_reason(self.plant.position(x))
        if reason is not None:
            self._plan()
            self._flipped = False
        self.replan_reason = reason
        u = self.tracker.control(x, self.target)
        self.t += self.dt
        return u
