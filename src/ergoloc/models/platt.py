"""Platt's sigmoid calibration of SVM decision values (paper Sec. V-A, ref. Platt 1999).

An SVM decision value ``f`` is mapped to a probability by

    p(y = 1 | f) = 1 / (1 + exp(A f + B)),

with ``A, B`` minimising the (weighted) cross-entropy against Platt's
*smoothed* targets, which act as a Bayesian prior against over-fitting,

    t_+ = (N_+ + 1) / (N_+ + 2),    t_- = 1 / (N_- + 2),

where ``N_+`` and ``N_-`` are the (weighted) class totals.  The decision
values should come from held-out data (cross-validation); in-sample values
give over-confident sigmoids.

The fit is monotone: ``A <= 0``, so that a larger decision value never
means a smaller contact probability.  Held-out values can rank the free
readings above the contacts when the contacts are isolated (false contacts
of a noisy sensor, each surrounded by free readings, with the few true ones
among them); Platt's unconstrained fit then turns the map inside out (a
stage-1 AUC of 0.02 was measured so).  The objective is convex, so when its
minimum has ``A > 0`` the constrained minimum lies on ``A = 0``: the
constant probability ``sum(w t) / sum(w)``, which says honestly that the
decision values carry no information.  The minimiser is Newton's method with a
backtracking line search, following Lin, Lin and Weng, "A note on Platt's
probabilistic outputs for support vector machines" (2007), which is
numerically stable for any decision-value scale.

Recommended import::

    from ergoloc.models.platt import fit_sigmoid
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

_MAX_ITER = 100
_MIN_STEP = 1e-10
_RIDGE = 1e-12


def platt_objective(a: float, b: float, f: np.ndarray, t: np.ndarray,
                    w: np.ndarray) -> float:
    """Weighted cross-entropy of the sigmoid ``(A, B) = (a, b)`` against targets ``t``.

    Uses ``-[t log p + (1 - t) log(1 - p)] = log(1 + e^z) - (1 - t) z`` with
    ``z = a f + b``, evaluated without overflow.
    """
    z = a * f + b
    return float(np.sum(w * (np.logaddexp(0.0, z) - (1.0 - t) * z)))


def smoothed_targets(y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Platt's smoothed targets ``t_+`` / ``t_-`` for labels ``y (N,)`` and weights ``w (N,)``."""
    n_pos = float(np.sum(w[y == 1]))
    n_neg = float(np.sum(w[y == 0]))
    return np.where(y == 1, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))


def fit_sigmoid(f, y, sample_weight=None) -> tuple[float, float]:
    """Fit Platt's sigmoid ``p = 1 / (1 + exp(A f + B))`` to decision values.

    Parameters
    ----------
    f : array_like, shape (N,)
        Decision values (positive = contact side), preferably held-out.
    y : array_like of int, shape (N,)
        Labels in {0, 1}; both must occur.
    sample_weight : array_like, shape (N,), optional
        Non-negative weights (sample counts); default all ones.

    Returns
    -------
    a, b : float
        Slope ``A <= 0`` (negative when larger ``f`` means more contact;
        zero when the decision values do not rank contacts first) and offset
        ``B``.

    Raises
    ------
    ValueError
        If shapes differ, or a class is missing.
    """
    f = np.asarray(f, dtype=float).reshape(-1)
    y = np.asarray(y).reshape(-1)
    w = np.ones_like(f) if sample_weight is None else np.asarray(sample_weight, float).reshape(-1)
    if y.shape != f.shape or w.shape != f.shape:
        raise ValueError(f"y: decision values, labels and weights must have equal lengths, got "
                         f"{f.size}, {y.size}, {w.size}")
    if not (np.any(y == 1) and np.any(y == 0)):
        raise ValueError("y: both labels 0 and 1 are needed to fit a sigmoid")
    t = smoothed_targets(y, w)
    n_pos = float(np.sum(w[y == 1]))
    n_neg = float(np.sum(w[y == 0]))
    a, b = 0.0, float(np.log((n_neg + 1.0) / (n_pos + 1.0)))
    value = platt_objective(a, b, f, t, w)
    tol = 1e-5 * float(np.mean(w))
    for _ in range(_MAX_ITER):
        p = expit(-(a * f + b))
        d1 = w * (t - p)
        d2 = w * p * (1.0 - p)
        g1, g2 = float(f @ d1), float(np.sum(d1))
        if max(abs(g1), abs(g2)) < tol:
            break
        h11 = float((f * f) @ d2) + _RIDGE
        h22 = float(np.sum(d2)) + _RIDGE
        h21 = float(f @ d2)
        det = h11 * h22 - h21 * h21
        da = -(h22 * g1 - h21 * g2) / det
        db = -(-h21 * g1 + h11 * g2) / det
        slope = g1 * da + g2 * db
        step = 1.0
        while step >= _MIN_STEP:
            new_value = platt_objective(a + step * da, b + step * db, f, t, w)
            if new_value < value + 1e-4 * step * slope:
                a, b, value = a + step * da, b + step * db, new_value
                break
            step /= 2.0
        else:
            break
    if a > 0.0:  # the minimum over A <= 0 is on the boundary (module docstring)
        mean_target = float(np.sum(w * t) / np.sum(w))
        return 0.0, float(np.log((1.0 - mean_target) / mean_target))
    return a, b
