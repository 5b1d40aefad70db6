"""Sparse binary contact sensor (paper Sec. III, Eq. 1).

The sensor reports ``y in {0, 1}``.  In ``"overlap"`` mode the true reading
is 1 while the sensing point lies inside an object (the robot passes over
it, as in the paper's simulations); in ``"collision"`` mode the reading is a
physical impact, which only a physics or hardware backend can produce.

Readings are corrupted independently with a false-positive rate
``fp = P(report 1 | true 0)`` and a false-negative rate
``fn = P(report 0 | true 1)``, so a point with contact probability ``p``
reports 1 with probability

    P(y = 1) = fp + (1 - fp - fn) p.

One uniform number is drawn per reading whatever the rates, so the same
generator state gives the same underlying draws at every noise level
(common random numbers across noise settings).  ``fp + fn < 1`` is
required: at ``fp + fn = 1`` the report is independent of contact.

Recommended import::

    from ergoloc.world.sensor import ContactSensor
"""

from __future__ import annotations

import numpy as np

from ergoloc.names import SENSOR_MODES
from ergoloc.noise import reading_probability
from ergoloc.validation import check_choice, check_noise_rates, check_positive


class ContactSensor:
    """Binary contact sensor sampled at a fixed rate.

    Parameters
    ----------
    mode : {"overlap", "collision"}
        What a contact is, see the module docstring.
    rate_hz : float
        Samples per second, > 0.
    false_positive : float
        ``P(report 1 | true 0)``, in [0, 1).
    false_negative : float
        ``P(report 0 | true 1)``, in [0, 1); ``false_positive + false_negative < 1``.
    """

    def __init__(self, mode: str = "overlap", rate_hz: float = 20.0,
                 false_positive: float = 0.0, false_negative: float = 0.0):
        self.mode = check_choice("mode", mode, SENSOR_MODES)
        self.rate_hz = check_positive("rate_hz", rate_hz)
        self.false_positive, self.false_negative = check_noise_rates(false_positive,
                                                                     false_negative)

    def __repr__(self) -> str:
        return (f"ContactSensor(mode={self.mode!r}, rate_hz={self.rate_hz}, "
                f"false_positive={self.false_positive}, false_negative={self.false_negative})")

    @property
    def period(self) -> float:
        """Time between samples in seconds, ``1 / rate_hz``."""
        return 1.0 / self.rate_hz

    def corrupt(self, truth, rng: np.random.Generator) -> np.ndarray:
        """Apply the noise rates to true readings.

        Parameters
        ----------
        truth : array_like of bool or {0, 1}, shape (N,)
            Noise-free readings (from geometry or from a physics backend).
        rng : numpy.random.Generator
            Source of the ``N`` uniform draws.

        Returns
        -------
        ndarray of int, shape (N,)
        """
        t = np.asarray(truth)
        if t.ndim != 1 or not np.all((t == 0) | (t == 1)):
            raise ValueError("truth: must be a 1-D array of 0/1 or bool values")
        u = rng.random(t.shape[0])
        hit = t.astype(bool)
        return np.where(hit, u >= self.false_negative, u < self.false_positive).astype(int)

    def read(self, environment, points, rng: np.random.Generator) -> np.ndarray:
        """Noisy overlap readings at sensing points.

        Parameters
        ----------
        environment : Environment or MovedEnvironment
            Anything with ``contains(points) -> bool (N,)``.
        points : array_like, shape (N, v)
            Sensing-point positions.
        rng : numpy.random.Generator

        Returns
        -------
        ndarray of int, shape (N,)

        Raises
        ------
        ValueError
            In ``"collision"`` mode, whose readings need a physics backend.
        """
        if self.mode != "overlap":
            raise ValueError(f"mode: geometric readings exist for 'overlap' only; '{self.mode}' "
                             "readings come from a physics or hardware backend (use corrupt())")
        return self.corrupt(environment.contains(points), rng)

    def reading_likelihood(self, p_contact) -> np.ndarray:
        """Probability of reporting 1, ``fp + (1 - fp - fn) p``; same shape as ``p_contact``."""
        p = np.asarray(p_contact, dtype=float)
        if np.any(~((p >= 0.0) & (p <= 1.0))):
            raise ValueError("p_contact: must be probabilities in [0, 1]")
        return reading_probability(p, self.false_positive, self.false_negative)
