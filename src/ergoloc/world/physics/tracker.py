"""Simulated overhead position tracker and the state estimate built on it.

In the paper's experiment (Sec. VIII) the robot's position comes from a
camera above the arena (OpenCV on a Kinect image); the controller's state is
estimated from those positions alone.

:class:`OverheadTracker` models the camera: frames are captured at
``rate_hz`` (times ``j / rate_hz``); frame ``j`` measures the true position
plus isotropic Gaussian noise of standard deviation ``noise_sd``; it is
delivered ``latency`` seconds after capture.  Defaults: 30 Hz, 2 mm, 50 ms,
typical of a Kinect colour stream with blob tracking.  In the simulation a
frame is taken at the first physics step at or after its nominal time and
stamped with that step's time.

:class:`AlphaBetaFilter` turns delivered positions ``z_j`` into a position
and velocity estimate (a steady-state Kalman filter for a constant-velocity
target).  With ``dt_j`` the time between frames::

    p_pred = p + v dt_j
    r      = z_j - p_pred
    p      = p_pred + alpha r
    v      = v + (beta / dt_j) r

Default ``alpha = 0.5`` and the critically damped (Benedict-Bordner) choice
``beta = alpha^2 / (2 - alpha) = 1/6``.

By default the estimate is reported as of the last delivered frame, as a
plain camera pipeline would: it lags the robot by the latency plus up to one
frame period, and the data-driven measurement model absorbs that lag (paper
Sec. VIII-A).  With ``predict = True`` the tracker compensates the latency:
the estimate asked for at time ``t`` is the filter state predicted forward
with its velocity from the capture time ``t_j`` of the last delivered frame,

    p(t) = p + v (t - t_j),

exact for a robot moving at constant velocity.  It overshoots for at most
one latency after a sudden stop (an impact), which is why it suits the
position of a collision at the instant the IMU reports it: up to the impact
the robot moved at the velocity the filter has.

Recommended import::

    from ergoloc.world.physics.tracker import AlphaBetaFilter, OverheadTracker, TrackerConfig
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ergoloc.validation import check_flag, check_interval, check_non_negative, check_positive


@dataclass(frozen=True)
class TrackerConfig:
    """Overhead tracker settings.

    Attributes
    ----------
    rate_hz : float
        Frame rate (Hz), > 0.
    noise_sd : float
        Standard deviation of the position noise per axis (m), >= 0.
    latency : float
        Delay from capture to delivery (s), >= 0.
    alpha, beta : float
        Alpha-beta filter gains, ``0 < alpha <= 1``, ``0 <= beta < 2``;
        ``beta=None`` picks ``alpha^2 / (2 - alpha)``.
    predict : bool
        Compensate the latency by predicting the estimate forward to the
        time it is asked for (see the module docstring).
    """

    rate_hz: float = 30.0
    noise_sd: float = 0.002
    latency: float = 0.05
    alpha: float = 0.5
    beta: float | None = None
    predict: bool = False

    def __post_init__(self):
        check_positive("tracker.rate_hz", self.rate_hz)
        check_non_negative("tracker.noise_sd", self.noise_sd)
        check_non_negative("tracker.latency", self.latency)
        check_interval("tracker.alpha", self.alpha, 0.0, 1.0, closed="right")
        if self.beta is not None:
            check_interval("tracker.beta", self.beta, 0.0, 2.0)
        check_flag("tracker.predict", self.predict)

    @property
    def beta_value(self) -> float:
        """The beta gain in use."""
        return self.alpha**2 / (2.0 - self.alpha) if self.beta is None else float(self.beta)


class AlphaBetaFilter:
    """Position/velocity estimate from timed position measurements.

    Parameters
    ----------
    alpha, beta : float
        Gains (see the module docstring).
    """

    def __init__(self, alpha: float = 0.5, beta: float | None = None):
        cfg = TrackerConfig(alpha=alpha, beta=beta)
        self.alpha = cfg.alpha
        self.beta = cfg.beta_value
        self.position = np.zeros(2)
        self.velocity = np.zeros(2)
        self.t: float | None = None

    def reset(self, t: float, position, velocity=None) -> None:
        """Start from ``position`` (shape (v,)) at time ``t``, at rest unless given."""
        self.position = np.asarray(position, dtype=float).copy()
        self.velocity = (
            np.zeros_like(self.position) if velocity is None else np.asarray(velocity, float).copy()
        )
        self.t = float(t)

    def update(self, t: float, z) -> None:
        """Fold in a measurement ``z`` (shape (v,)) taken at time ``t`` (s).

        A measurement not newer than the last one is ignored.
        """
        if self.t is None:
            self.reset(t, z)
            return
        dt = float(t) - self.t
        if dt <= 0.0:
            return
        pred = self.position + self.velocity * dt
        r = np.asarray(z, dtype=float) - pred
        self.position = pred + self.alpha * r
        self.velocity = self.velocity + (self.beta / dt) * r
        self.t = float(t)


class OverheadTracker:
    """Camera frames of the true position with noise and latency.

    Parameters
    ----------
    config : TrackerConfig
    """

    def __init__(self, config: TrackerConfig | None = None):
        self.config = config or TrackerConfig()
        self.filter = AlphaBetaFilter(self.config.alpha, self.config.beta)
        self._pending: deque[tuple[float, np.ndarray]] = deque()
        self._next_frame = 0
        self.last_frame: np.ndarray | None = None

    def reset(self, t: float, position) -> None:
        """Start at time ``t`` with the robot at rest at ``position`` (m)."""
        self._pending.clear()
        self.filter.reset(t, position)
        self.last_frame = np.asarray(position, dtype=float).copy()
        self._next_frame = math.floor(t * self.config.rate_hz + 1e-9) + 1

    def frame_due(self, t: float) -> bool:
        """Whether a frame is captured at or before time ``t`` (s)."""
        return self._next_frame / self.config.rate_hz <= t + 1e-9

    def capture(self, t: float, true_position, rng: np.random.Generator) -> None:
        """Capture a frame of ``true_position`` (m) at time ``t`` if one is due.

        The frame is stamped ``t``; frames that fell due since the previous
        call collapse into this one (the caller calls at least once a frame).
        """
        if not self.frame_due(t):
            return
        noise = self.config.noise_sd * rng.standard_normal(2)
        self._pending.append((float(t), np.asarray(true_position, dtype=float) + noise))
        self._next_frame = math.floor(t * self.config.rate_hz + 1e-9) + 1

    def deliver(self, t: float) -> None:
        """Feed the filter every frame whose delivery time is at or before ``t``."""
        while self._pending and self._pending[0][0] + self.config.latency <= t + 1e-9:
            t_frame, z = self._pending.popleft()
            self.filter.update(t_frame, z)
            self.last_frame = z

    def estimate(self, t: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Current ``(position (2,), velocity (2,))`` estimate (m, m/s).

        Parameters
        ----------
        t : float, optional
            Time (s) the estimate is for.  With ``predict`` the position is
            predicted forward from the last delivered frame's capture time to
            ``t``; without ``predict``, or without ``t``, it is the estimate
            as of that frame.
        """
        f = self.filter
        position = f.position.copy()
        if self.config.predict and t is not None and f.t is not None:
            position += f.velocity * max(float(t) - f.t, 0.0)
        return position, f.velocity.copy()
