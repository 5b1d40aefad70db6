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

The information one reading carries about a set of weighted hypotheses,
``I(theta; y) = H_b(sum_i w_i p_i) - sum_i w_i H_b(p_i)`` with the binary
entropy ``H_b`` in nats (:func:`mutual_information`), lives here too: it
scores the EER baseline's stage 2 and the information density's mode term.

Recommended import::

    from ergoloc.noise import reading_probability
"""

from __future__ import annotations

import numpy as np
from scipy.special import xlogy

from ergoloc.validation import check_probabilities, check_weights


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


#: Floor of a reading's probability: the stage-2 likelihood's default clip (``ContactLikelihood``'s
#: ``eps``), and so the false-negative rate :func:`evidence_ratio` floors at.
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


def binary_entropy(p) -> np.ndarray:
    """Entropy in nats of a Bernoulli(p) variable, elementwise.

    Parameters
    ----------
    p : array_like, any shape
        Probabilities in ``[0, 1]``.

    Returns
    -------
    ndarray, same shape as ``p``
        ``-p log p - (1 - p) log(1 - p)``, exactly 0 at ``p = 0`` and ``p = 1``
        and ``log 2`` at ``p = 1/2``.
    """
    arr = check_probabilities("p", p)
    return -xlogy(arr, arr) - xlogy(1.0 - arr, 1.0 - arr)


def mutual_information(p, weights) -> np.ndarray:
    """``I(theta; y)`` of one binary reading at each point, for a weighted set of hypotheses.

    The information a reading carries about which hypothesis holds: the
    EER baseline's stage-2 score over the particles, and the information
    density's mode term over the belief's modes.

    Parameters
    ----------
    p : array_like, shape (P, N)
        ``p[i, j] = p(y = 1 | theta_i, s_j)`` for hypothesis ``i`` at point ``j``.
    weights : array_like, shape (P,)
        Hypothesis weights, ``>= 0`` with a positive sum; normalised here.

    Returns
    -------
    scores : ndarray, shape (N,)
        ``H_b(sum_i w_i p_ij) - sum_i w_i H_b(p_ij)`` in nats, in ``[0, log 2]``
        (non-negative by concavity of ``H_b``; rounding below 0 is set to 0).
    """
    prob = check_probabilities("p", p, 2)
    w = check_weights("weights", weights, prob.shape[0])
    w = w / w.sum()
    marginal = np.clip(w @ prob, 0.0, 1.0)
    conditional = w @ binary_entropy(prob)
    return np.maximum(binary_entropy(marginal) - conditional, 0.0)
