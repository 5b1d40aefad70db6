"""The ergodic metric and its gradient (paper Eq. 3).

For trajectory coefficients ``c_k`` and target coefficients ``phi_k``

    E = q sum_k Lambda_k (c_k - phi_k)^2.

If the trajectory spends the fraction ``w`` of its duration at the state
``x`` (``w = dt / T`` for one sample of a uniformly sampled trajectory of
duration ``T``), then ``c_k`` depends on ``x`` through ``w F_k(x)`` and

    dE/dx = 2 q w sum_k Lambda_k (c_k - phi_k) dF_k/dx (x),

the term that drives the adjoint equation of the ergodic controller.

Recommended import::

    from ergoloc.ergodic import ergodic_metric, metric_gradient
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_positive


def _pair(ck, phik, lambda_k) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c = np.asarray(ck, dtype=float)
    p = np.asarray(phik, dtype=float)
    lam = np.asarray(lambda_k, dtype=float)
    if c.ndim != 1 or c.shape != p.shape or c.shape != lam.shape:
        raise ValueError(f"ck: ck, phik and lambda_k must be 1-D of equal length, got shapes "
                         f"{c.shape}, {p.shape}, {lam.shape}")
    return c, p, lam


def ergodic_metric(ck, phik, lambda_k, q: float = 1.0) -> float:
    """Ergodic metric ``q sum_k Lambda_k (c_k - phi_k)^2`` (Eq. 3).

    Parameters
    ----------
    ck, phik, lambda_k : array_like, shape (n,)
        Trajectory coefficients, target coefficients and weights.
    q : float
        Metric weight, > 0.
    """
    c, p, lam = _pair(ck, phik, lambda_k)
    check_positive("q", q)
    diff = c - p
    return float(q * (lam @ (diff * diff)))


def metric_gradient(basis, ck, phik, x, weight: float, q: float = 1.0) -> np.ndarray:
    """Gradient of the ergodic metric with respect to one visited state.

    Parameters
    ----------
    basis : CosineBasis
    ck, phik : array_like, shape (n,)
        Coefficients of the whole trajectory (including ``x``) and of the target.
    x : array_like, shape (v,) or (N, v)
        Visited point(s) in the explored coordinates.
    weight : float
        Fraction ``w`` of the trajectory duration spent at each point.
    q : float
        Metric weight.

    Returns
    -------
    ndarray, shape (v,) or (N, v)
        ``2 q w sum_k Lambda_k (c_k - phi_k) dF_k/dx``.
    """
    c, p, lam = _pair(ck, phik, basis.lambda_k)
    grad = basis.series_gradient(2.0 * q * weight * lam * (c - p), x)
    return grad[0] if np.ndim(x) == 1 else grad
