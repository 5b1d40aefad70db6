"""IMU-based collision detection the way a Sphero SPRK does it (paper Sec. VIII).

The SPRK has no contact switch: its firmware watches the accelerometer and
reports a collision when the horizontal acceleration exceeds a threshold
(Sphero's "configure collision detection" command: ``Xt, Yt`` thresholds,
``Xspd, Yspd`` speed terms and a ``Dead`` time).  The simulated detector
does the same with thresholds in SI units (m/s^2; the firmware's raw units
are not published, so no conversion is attempted):

- The IMU sits on the internal carriage, which faces the commanded heading
  ``psi``: body axis ``y`` is forward ``(cos psi, sin psi)``, body axis
  ``x`` is to the right ``(sin psi, -cos psi)``.
- Every ``1 / imu_rate_hz`` seconds the IMU reports the mean horizontal
  acceleration of the shell centre over the last period (an averaging
  anti-alias filter), plus white Gaussian noise of ``noise_sd`` per axis and
  *vibration spikes*: with probability ``spike_rate * f * dt_imu`` per
  period, where ``f = speed / max_speed`` is the commanded speed fraction, a
  Gaussian kick of ``spike_sd`` per axis is added.  Spikes model the
  sensitivity to quick movements noted in the paper (Sec. VIII-A).
- A collision is reported when ``|a_x| > x_threshold + x_speed f`` or
  ``|a_y| > y_threshold + y_speed f`` and at least ``dead_time`` seconds
  have passed since the previous report.

So there are missed detections (slow or grazing contacts whose deceleration
stays under the threshold, contacts during the dead time) and spurious ones
(spikes, hard braking).  The physics engine's contact list is never used
here; it is only ground truth for :func:`detection_metrics`.

Recommended import::

    from ergoloc.world.physics.collision import (
        CollisionConfig, CollisionDetector, detection_metrics)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ergoloc.validation import check_non_negative, check_positive


@dataclass(frozen=True)
class CollisionConfig:
    """Accelerometer and detector settings (SI units).

    Attributes
    ----------
    x_threshold, y_threshold : float
        Base thresholds on the lateral / forward acceleration (m/s^2), > 0.
    x_speed, y_speed : float
        Threshold added at full commanded speed (m/s^2), >= 0.
    dead_time : float
        Minimum time between two reports (s), >= 0.
    imu_rate_hz : float
        Accelerometer sample rate (Hz), > 0.
    noise_sd : float
        White accelerometer noise per axis (m/s^2), >= 0.
    spike_rate : float
        Vibration spikes per second at full speed (1/s), >= 0.
    spike_sd : float
        Spike size per axis (m/s^2), >= 0.
    """

    x_threshold: float = 5.0
    y_threshold: float = 5.0
    x_speed: float = 3.0
    y_speed: float = 3.0
    dead_time: float = 0.2
    imu_rate_hz: float = 100.0
    noise_sd: float = 0.3
    spike_rate: float = 0.5
    spike_sd: float = 4.0

    def __post_init__(self):
        for name in ("x_threshold", "y_threshold", "imu_rate_hz"):
            check_positive(f"collision.{name}", getattr(self, name))
        for name in ("x_speed", "y_speed", "dead_time", "noise_sd", "spike_rate", "spike_sd"):
            check_non_negative(f"collision.{name}", getattr(self, name))


def body_frame(a_world, heading: float) -> np.ndarray:
    """Horizontal acceleration in the carriage frame.

    Parameters
    ----------
    a_world : array_like, shape (2,)
        Acceleration in the world x-y plane.
    heading : float
        Carriage yaw ``psi`` (rad, counter-clockwise from +x).

    Returns
    -------
    ndarray, shape (2,)
        ``(a_x, a_y)``: lateral (right positive) and forward components.
    """
    c, s = math.cos(heading), math.sin(heading)
    ax, ay = float(a_world[0]), float(a_world[1])
    return np.array([s * ax - c * ay, c * ax + s * ay])


class CollisionDetector:
    """Threshold detector on noisy accelerometer samples.

    Parameters
    ----------
    config : CollisionConfig
    """

    def __init__(self, config: CollisionConfig | None = None):
        self.config = config or CollisionConfig()
        self._last_event = -math.inf
        self.last_reading = np.zeros(2)

    def reset(self) -> None:
        """Forget the previous report (no dead time pending)."""
        self._last_event = -math.inf
        self.last_reading = np.zeros(2)

    def thresholds(self, speed_fraction: float) -> tuple[float, float]:
        """Lateral and forward thresholds (m/s^2) at commanded speed fraction ``f``."""
        f = min(max(float(speed_fraction), 0.0), 1.0)
        c = self.config
        return c.x_threshold + c.x_speed * f, c.y_threshold + c.y_speed * f

    def measure(self, a_body, speed_fraction: float, rng: np.random.Generator) -> np.ndarray:
        """One accelerometer sample: true ``a_body`` (2,) plus noise and spikes."""
        c = self.config
        f = min(max(float(speed_fraction), 0.0), 1.0)
        noise = c.noise_sd * rng.standard_normal(2)
        spike = rng.random() < c.spike_rate * f / c.imu_rate_hz
        if spike:
            noise = noise + c.spike_sd * rng.standard_normal(2)
        return np.asarray(a_body, dtype=float) + noise

    def process(
        self, t: float, a_body, speed_fraction: float, rng: np.random.Generator
    ) -> bool:
        """Take an IMU sample at time ``t`` (s) and say whether a collision is reported.

        Parameters
        ----------
        t : float
            Sample time (s).
        a_body : array_like, shape (2,)
            True mean horizontal acceleration over the IMU period, carriage frame.
        speed_fraction : float
            Commanded speed over top speed, in [0, 1].
        rng : numpy.random.Generator
            Source of the IMU noise.

        Returns
        -------
        bool
        """
        reading = self.measure(a_body, speed_fraction, rng)
        self.last_reading = reading
        if t - self._last_event < self.config.dead_time:
            return False
        tx, ty = self.thresholds(speed_fraction)
        if abs(reading[0]) > tx or abs(reading[1]) > ty:
            self._last_event = t
            return True
        return False


def detection_metrics(
    detection_t,
    bump_start,
    bump_end,
    duration: float,
    window: float = 0.15,
    lead: float = 0.02,
) -> dict:
    """Score reported collisions against ground-truth contact episodes.

    A bump counts as detected when a report falls within
    ``[start - lead, start + window]`` of its onset; a report is a false
    alarm when it falls outside ``[start - lead, end + window]`` of every
    episode (a report while the robot is still pressing on an object is a
    true contact reading, just not a new detection).

    Parameters
    ----------
    detection_t : array_like, shape (E,)
        Times of reported collisions (s).
    bump_start, bump_end : array_like, shape (B,)
        Start and end of each true contact episode (s).
    duration : float
        Length of the run (s), > 0.
    window : float
        Allowed delay of a report after an onset or an episode end (s), >= 0.
    lead : float
        Allowed advance of a report before an onset (s), >= 0.

    Returns
    -------
    dict
        ``n_bumps``, ``n_detected_bumps``, ``detection_rate`` (NaN without
        bumps), ``n_reports``, ``n_false_alarms``, ``false_alarms_per_min``.
    """
    check_positive("duration", duration)
    check_non_negative("window", window)
    check_non_negative("lead", lead)
    det = np.asarray(detection_t, dtype=float).reshape(-1, 1)
    start = np.asarray(bump_start, dtype=float).reshape(1, -1)
    end = np.asarray(bump_end, dtype=float).reshape(1, -1)
    if start.shape != end.shape:
        raise ValueError("bump_start, bump_end: must have the same length")
    onset = (det >= start - lead) & (det <= start + window)
    during = (det >= start - lead) & (det <= end + window)
    detected = np.any(onset, axis=0)
    false = ~np.any(during, axis=1)
    n_bumps = int(start.size)
    return {
        "n_bumps": n_bumps,
        "n_detected_bumps": int(detected.sum()),
        "detection_rate": float(detected.mean()) if n_bumps else float("nan"),
        "n_reports": int(det.size),
        "n_false_alarms": int(false.sum()),
        "false_alarms_per_min": float(false.sum()) / (duration / 60.0),
    }
