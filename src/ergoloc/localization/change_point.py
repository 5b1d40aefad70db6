"""Change points of theta: noticing that the environment has moved during stage 2.

The filter's model (paper Sec. VI) takes theta as static.  A world that is
bumped during the run breaks that: the readings after the move come from a
new pose ``theta'``, and the history before it no longer holds for
``theta'``.  The filter therefore models theta as piecewise constant with
change points, at a small prior rate ``h`` per reading, each drawing a new
pose from the prior ``p_0``, and tracks the most probable segmentation
online (Adams and MacKay, 2007, truncated to the most probable run length):

- **Test.**  Every ``period`` readings (and at once after a reading that
  every particle rules out, at most every ``period // 4`` readings),
  :class:`ChangeDetector` compares, on the last ``window`` readings ``R``
  of the current segment (decorrelated like the history), the best
  particle's log-likelihood ``max_i L_R(theta_i)`` with the optimum
  ``L_R*`` of the certified global search over ``R`` alone
  (:class:`~ergoloc.localization.global_search.GlobalSearch`).  The gap is
  the generalized likelihood ratio of "the pose changed before these
  readings" against "the belief's pose still holds" (Willsky and Jones,
  1976); a change is declared when it exceeds the prior log-odds against
  a change at a given reading, ``-ln h`` nats.  Without a change the gap
  only measures how much better a pose fitted to ``R`` alone explains ``R``,
  a few nats.  The test runs in two passes: a screening search whose
  certificate slack is half the threshold, which prunes every node that
  cannot beat the best particle by that much and so stops early; only when
  its optimum comes within half the threshold of a change (or it is not
  certified) does the certified search to ``epsilon`` decide.  A window
  without a change is settled by the screen alone.
- **Time.**  The generalized likelihood ratio is maximized over the change
  time as well, on :data:`CANDIDATES` evenly spaced readings ``k`` of the
  window: ``L_{<k}(theta_old) + max_theta L_{>=k}(theta)``, ``theta_old``
  the particle of highest segment log-likelihood and the maximum the
  global search's over the readings from ``k`` on (a pose fitted to the
  whole window also fits the readings before the move, and would pull the
  change too early).  With that candidate's optimum as ``theta_new`` the
  change is then placed at the reading ``k`` that maximizes
  ``sum_{i >= k} [l_i(theta_new) - l_i(theta_old)]``, the log-likelihood
  the new pose gains over the old one from ``k`` on (``l_i`` the
  log-probability of reading ``i``), the latest within :data:`TIME_SLACK`
  nats of the maximum (readings that both poses explain alike, such as
  free space far from every object, do not tell when the move happened;
  counting them to the old segment loses little, while a reading of the
  old pose counted to the new one biases its posterior).
- **After.**  The readings before ``k`` are dropped: the filter's posterior
  becomes ``p(theta | y_k..n) ∝ p_0(theta) prod_{i >= k} p(y_i | theta, x_i)``,
  the posterior given the readings since the declared change point
  (:meth:`ChangeDetector.segment`).  The global search runs on them, and the
  particles are drawn again by importance sampling from an even mixture of
  the search's modes (with the prior share) and the recovery proposal (prior
  and contact set) (:func:`restart_candidates`), then resampled and moved.

The detector does not use random numbers, so until it declares a change it
leaves the filter's results exactly as without it.  It tests SE(2) poses
only (a world that moves is planar): an SE(3) filter has none.

Recommended import::

    from ergoloc.localization.change_point import ChangeDetector
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ergoloc.localization.global_search import GlobalSearch, SearchResult
from ergoloc.localization.history import MeasurementHistory
from ergoloc.validation import check_integer, check_interval

#: Nats: the change is placed at the latest reading that is this close to the best split.
TIME_SLACK = 1.0
#: Candidate change times per window for the likelihood ratio's maximum over the time.
CANDIDATES = 8
#: Slack of the screening search, as a share of the threshold ``-ln h``.
SCREEN = 0.5


@dataclass(frozen=True)
class ChangePoint:
    """A declared change of theta.

    Attributes
    ----------
    reading : int
        Index (over every reading given to the filter) of the first reading
        of the new segment.
    gap : float
        ``L_R* - max_i L_R(theta_i)`` of the test, nats.
    theta : ndarray, shape (3,)
        The new pose the change was timed with (the global search's optimum of
        the readings after the best candidate change time).
    """

    reading: int
    gap: float
    theta: np.ndarray


class ChangeDetector:
    """Windowed generalized likelihood-ratio test for a change of theta (module docstring).

    Parameters
    ----------
    search : GlobalSearch
        The certified global search (shared with the global kernel).
    rate : float
        Prior probability ``h`` of a change per reading, in (0, 1).
    window : int
        Readings ``W`` of the test window (>= 1).
    period : int
        Readings between tests (>= 1).
    cell_size, decorrelation : float
        Of the filter's history (:class:`~ergoloc.localization.history.MeasurementHistory`),
        applied to the window alike.
    """

    def __init__(self, search: GlobalSearch, rate: float, window: int, period: int,
                 cell_size: float, decorrelation: float | None):
        check_interval("change_rate", rate, 0.0, 1.0, closed="neither")
        self.search = search
        self.threshold = -math.log(rate)
        self.window = check_integer("change_window", window, 1)
        self.period = check_integer("change_period", period, 1)
        self.cell_size, self.decorrelation = cell_size, decorrelation
        self.tests = 0
        self.last_gap = float("nan")
        self.n_readings = 0  # every reading seen, over every segment
        self._points = np.empty((0, 2))
        self._readings = np.empty(0, dtype=bool)
        self._last_test = 0

    def add(self, points: np.ndarray, readings: np.ndarray) -> None:
        """Keep the newest ``window`` readings (raw positions) of the current segment."""
        self._points = np.concatenate([self._points, points])[-self.window:]
        self._readings = np.concatenate([self._readings, readings])[-self.window:]
        self.n_readings += len(readings)

    def due(self, contradicted: bool) -> bool:
        """Whether to test now: ``period`` readings since the last test, or a reading that
        every particle rules out and ``period // 4`` since."""
        since = self.n_readings - self._last_test
        return since >= self.period or (contradicted and since >= max(1, self.period // 4))

    def window_history(self, part: slice = slice(None)) -> MeasurementHistory:
        """The test window (or a part of it), decorrelated like the filter's history."""
        history = MeasurementHistory(self.cell_size, self.decorrelation)
        history.add(self._points[part], self._readings[part])
        return history

    def _new_pose(self, likelihood, old: np.ndarray, whole: SearchResult) -> np.ndarray:
        """The optimum after the best candidate change time (see the module docstring)."""
        n = len(self._readings)
        best, theta = whole.polished_log_likelihood, whole.polished
        for k in range(max(1, n // CANDIDATES), n, max(1, n // CANDIDATES)):
            before, after = self.window_history(slice(None, k)), self.window_history(slice(k, None))
            result = self.search.search(after.points, after.readings, after.counts)
            score = result.polished_log_likelihood + float(likelihood.log_likelihood(
                old[None], before.points, before.readings, before.counts)[0])
            if score > best:
                best, theta = score, result.polished
        return theta

    def _split(self, likelihood, snapped: np.ndarray, old: np.ndarray, new: np.ndarray) -> int:
        """Window index from which ``new`` explains the readings best against ``old``."""
        gain = np.diff(likelihood.log_prob(np.stack([old, new]), snapped, self._readings),
                       axis=0)[0]
        total = np.cumsum(gain[::-1])[::-1]
        return int(np.flatnonzero(total >= total.max() - TIME_SLACK)[-1])

    def test(self, likelihood, particles: np.ndarray, old: np.ndarray) -> ChangePoint | None:
        """Test the window against the particles; a change point when the gap exceeds
        ``-ln h``.

        Parameters
        ----------
        likelihood : ContactLikelihood
        particles : ndarray, shape (P, 3)
        old : ndarray, shape (3,)
            The belief's pose before a change (the particle of highest segment
            log-likelihood), against which the change is timed.
        """
        self._last_test = self.n_readings
        self.tests += 1
        h = self.window_history()
        ll = likelihood.log_likelihood(particles, h.points, h.readings, h.counts)
        best = int(np.argmax(ll))
        screen = self.search.search(h.points, h.readings, h.counts,
                                    incumbents=particles[best][None],
                                    epsilon=SCREEN * self.threshold)
        self.last_gap = gap = screen.polished_log_likelihood - float(ll[best])
        if screen.certified and gap <= (1.0 - SCREEN) * self.threshold:
            return None
        result = self.search.search(h.points, h.readings, h.counts,
                                    incumbents=np.stack([particles[best], screen.theta]))
        self.last_gap = gap = result.polished_log_likelihood - float(ll[best])
        if gap <= self.threshold:
            return None
        theta = self._new_pose(likelihood, old, result)
        k = self._split(likelihood, h.snap(self._points), old, theta)
        return ChangePoint(self.n_readings - len(self._readings) + k, gap, theta)

    def restart(self, reading: int) -> tuple[np.ndarray, np.ndarray]:
        """Start a segment at ``reading``: drop the older readings; return the kept ones
        (raw positions ``(m, 2)`` and readings ``(m,)``)."""
        keep = max(0, reading - (self.n_readings - len(self._readings)))
        self._points, self._readings = self._points[keep:], self._readings[keep:]
        self._last_test = self.n_readings
        return self._points.copy(), self._readings.copy()

    def segment(self, reading: int) -> tuple[MeasurementHistory, np.ndarray | None, int]:
        """Start a segment at ``reading`` (:meth:`restart`).

        Returns
        -------
        history : MeasurementHistory
            The kept readings, decorrelated like the filter's history.
        last_contact : ndarray, shape (2,), or None
            The latest kept contact (snapped), None without one.
        n_contacts : int
            Contacts among the kept readings.
        """
        points, y = self.restart(reading)
        history = self.window_history()
        contacts = np.flatnonzero(y)
        last = history.snap(points[contacts[-1:]])[0] if contacts.size else None
        return history, last, int(contacts.size)


def restart_candidates(search, recovery, n: int,
                       rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Particles of a new segment and their log density (see the module docstring).

    Parameters
    ----------
    search : GlobalMove
        After its search of the new segment (its ``modes_proposal``).
    recovery : RecoveryMove
        Calibrated on the new segment.
    n : int
        Number of particles; ``n // 2`` come from the modes, the rest from
        the recovery proposal.
    rng : numpy.random.Generator

    Returns
    -------
    theta : ndarray, shape (n, 3)
    log_m : ndarray, shape (n,)
        Log density of the even mixture the candidates were drawn from.
    """
    modes, half = search.modes_proposal, n // 2
    theta = np.concatenate([modes.sample(half, rng)[0], recovery.candidates(n - half, rng)[0]])
    share = half / n
    return theta, np.logaddexp(np.log(share) + modes.log_density(theta),
                               np.log1p(-share) + recovery.log_density(theta))


def make_detector(moves: dict, settings, history: MeasurementHistory) -> ChangeDetector | None:
    """The filter's detector from its settings
    (:class:`~ergoloc.localization.filter_settings.FilterSettings`), sharing the global
    kernel's search; None without a planar global kernel (SE(3) poses have none) or with
    ``change_rate = 0``."""
    glob = moves.get("global")
    if glob is None or history.dim != 2 or settings.change_rate == 0:
        return None
    return ChangeDetector(glob.search, settings.change_rate, settings.change_window,
                          settings.change_period, history.cell_size, history.decorrelation)
