"""The reading model of a noisy binary sensor (paper Eq. 1, with a bit for a reading).

A sensing point whose contact probability is ``p`` reports a contact with
probability

    P(y = 1) = fp + (1 - fp - fn) p,

with the false-positive rate ``fp = P(y = 1 | no contact)`` and the
false-negative rate ``fn = P(y = 0 | contact)``, each in [0, 1) with
``fp + fn < 1`` (:func:`ergoloc.validation.check_noise_rates`).  The sensor
draws its readings with it, the stage-2 likelihood and its information
density evaluate it, and a frozen model, learned from noisy readings, is
turned back into a contact probability by its inverse.  The SVM learner caps
the weight of a contact by the evidence a contact carries against that of a
free reading (:func:`evidence_ratio`).
This module is the one place of the formula; like :mod:`ergoloc.validation`
every layer may import it.

Recommended import::

    from ergoloc.noise import reading_probability
"""

from __future__ import annotations

import numpy as np


def contact_gain(false_positive: float, false_negative: float) -> float:
    """``1 - fp - fn``: how much of the contact probability a noisy reading shows.

    It is ``d P(y = 1) / d p``, the factor the noise puts on every derivative
    of the reading probability.
    """
    return 1.0 - false_positive - false_negative


def reading_probability(p, false_positive: float, false_negative: float):
    """Probability of a contact reading where the contact probability is ``p``.

    Parameters
    ----------
    p : float or ndarray
        Probability that the sensing point is in contact.
    false_positive, false_negative : float
        The noise rates (see :func:`ergoloc.validation.check_noise_rates`).

    Returns
    -------
    float or ndarray
        ``fp + (1 - fp - fn) p``, the shape of ``p``.
    """
    return false_positive + contact_gain(false_positive, false_negative) * p


def contact_probability(reading, false_positive: float, false_negative: float):
    """The inverse of :func:`reading_probability`: ``(P(y = 1) - fp) / (1 - fp - fn)``.

    Not clipped: a reading probability outside ``[fp, 1 - fn]`` (one a learner
    estimated without knowing the rates) maps outside [0, 1], and the caller
    decides what to do with it.
    """
    return (reading - false_positive) / contact_gain(false_positive, false_negative)


#: Floor of the false-negative rate in :func:`evidence_ratio` (the stage-2 likelihood's
#: default clip).
RATE_FLOOR = 1e-3


def evidence_ratio(false_positive: float, false_negative: float) -> float:
    """How many free readings a contact outweighs: ``log((1 - fn) / fp) / log((1 - fp) / fn)``.

    The numerator is the log-likelihood ratio of occupied against free space
    that one contact carries, the denominator that of free against occupied
    space that one free reading carries (``fn`` floored at :data:`RATE_FLOOR`).
    Needs ``fp > 0``.
    """
    fp, fn = float(false_positive), max(float(false_negative), RATE_FLOOR)
    return float(np.log((1.0 - fn) / fp) / np.log((1.0 - fp) / fn))
