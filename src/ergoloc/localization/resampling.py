"""Importance weights: normalization, effective sample size, systematic resampling.

A particle set ``{theta_i, w_i}`` approximates the belief p(theta) of paper
Eq. 9.  Weights are kept as log-weights ``l_i`` and normalized with the
log-sum-exp shift, ``w_i = exp(l_i - max l) / sum_j exp(l_j - max l)``.
The effective sample size is ``ESS = 1 / sum_i w_i^2`` (between 1 and P).
Systematic resampling draws one uniform ``u ~ U[0, 1)`` and selects the
particles whose cumulative-weight interval contains ``(u + k) / P`` for
``k = 0..P-1``: particle ``i`` is copied ``floor(P w_i)`` or
``ceil(P w_i)`` times, with expectation exactly ``P w_i`` (``n`` draws
instead of ``P``: ``n w_i``).

Recommended import::

    from ergoloc.localization.resampling import (
        effective_sample_size, normalize_log_weights, systematic_resample)
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_integer


def normalize_log_weights(log_weights) -> np.ndarray:
    """Normalized weights from log-weights.

    Parameters
    ----------
    log_weights : array_like, shape (P,)
        Finite values or ``-inf`` (zero weight); at least one must be finite.

    Returns
    -------
    ndarray, shape (P,)
        Non-negative weights summing to one.
    """
    lw = np.asarray(log_weights, dtype=float)
    if lw.ndim != 1 or lw.size == 0:
        raise ValueError(f"log_weights: must be a non-empty 1-D array, got shape {lw.shape}")
    if np.any(np.isnan(lw)) or np.any(lw == np.inf):
        raise ValueError("log_weights: must not contain NaN or +inf")
    top = np.max(lw)
    if not np.isfinite(top):
        raise ValueError("log_weights: at least one must be finite")
    w = np.exp(lw - top)
    return w / np.sum(w)


def effective_sample_size(log_weights) -> float:
    """``1 / sum_i w_i^2`` of the normalized weights, in ``[1, P]``."""
    w = normalize_log_weights(log_weights)
    return float(1.0 / np.sum(w * w))


def systematic_resample(weights, rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """Indices of a systematic resample.

    Parameters
    ----------
    weights : array_like, shape (P,)
        Normalized non-negative weights.
    rng : numpy.random.Generator
    n : int, optional
        Number of draws (>= 1); default P.

    Returns
    -------
    ndarray of int, shape (n,)
        Sorted indices into the particle set; index ``i`` appears
        ``floor(n w_i)`` or ``ceil(n w_i)`` times.
    """
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1 or w.size == 0 or np.any(w < 0) or not np.isclose(np.sum(w), 1.0):
        raise ValueError("weights: must be a non-empty 1-D array of non-negative numbers "
                         "summing to 1")
    n = w.size if n is None else check_integer("n", n, 1)
    positions = (rng.random() + np.arange(n)) / n
    cumulative = np.cumsum(w)
    cumulative[np.flatnonzero(w)[-1]:] = 1.0
    return np.minimum(np.searchsorted(cumulative, positions, side="right"), w.size - 1)
