"""Point estimate and covariance of a weighted SE(2) particle set.

The translation is averaged linearly; the angle with the circular mean
``phi_bar = atan2(sum_i w_i sin phi_i, sum_i w_i cos phi_i)``, so a belief
straddling the +-pi seam averages to the seam rather than to 0.  The
covariance uses the deviations ``(t_i - t_bar, wrap(phi_i - phi_bar))``:

    Sigma = sum_i w_i d_i d_i^T.

When the angles cancel exactly (resultant length 0) the circular mean is
undefined and 0 is returned; :func:`circular_resultant` gives the resultant
length so callers can tell.

Recommended import::

    from ergoloc.localization.estimate import circular_mean, weighted_estimate
"""

from __future__ import annotations

import numpy as np

from ergoloc.world.transform import wrap_angle


def circular_resultant(angles, weights) -> tuple[float, float]:
    """Weighted circular mean and mean resultant length.

    Parameters
    ----------
    angles : array_like, shape (P,)
        Radians.
    weights : array_like, shape (P,)
        Normalized non-negative weights.

    Returns
    -------
    mean : float
        In ``[-pi, pi)``.
    length : float
        In ``[0, 1]``: 1 when all angles agree, 0 when they cancel.
    """
    a = np.asarray(angles, dtype=float)
    w = np.asarray(weights, dtype=float)
    c, s = float(w @ np.cos(a)), float(w @ np.sin(a))
    return float(wrap_angle(np.arctan2(s, c))), float(np.hypot(c, s))


def circular_mean(angles, weights) -> float:
    """Weighted circular mean in ``[-pi, pi)`` (0 if the angles cancel exactly)."""
    return circular_resultant(angles, weights)[0]


def weighted_estimate(particles, weights) -> tuple[np.ndarray, np.ndarray]:
    """Mean pose and covariance of a weighted particle set.

    Parameters
    ----------
    particles : array_like, shape (P, 3)
        Poses ``(t_x, t_y, phi)``.
    weights : array_like, shape (P,)
        Normalized non-negative weights.

    Returns
    -------
    mean : ndarray, shape (3,)
        ``(t_x, t_y, phi)`` with the circular mean angle.
    cov : ndarray, shape (3, 3)
        Weighted covariance with wrapped angle deviations.
    """
    th = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    if th.ndim != 2 or th.shape[1] != 3 or w.shape != (th.shape[0],):
        raise ValueError(f"particles: must have shape (P, 3) matching weights (P,), got "
                         f"{th.shape} and {w.shape}")
    mean = np.empty(3)
    mean[:2] = w @ th[:, :2]
    mean[2] = circular_mean(th[:, 2], w)
    d = th - mean
    d[:, 2] = wrap_angle(d[:, 2])
    cov = (d * w[:, None]).T @ d
    return mean, 0.5 * (cov + cov.T)
