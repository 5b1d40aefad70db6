"""Point estimate and covariance of a weighted SE(2) particle set.

The translation is averaged linearly; the angle with the circular mean
``phi_bar = atan2(sum_i w_i sin phi_i, sum_i w_i cos phi_i)``, so a belief
straddling the +-pi seam averages to the seam rather than to 0.  The
covariance uses the deviations ``(t_i - t_bar, wrap(phi_i - phi_bar))``:

    Sigma = sum_i w_i d_i d_i^T.

When the angles cancel exactly (resultant length 0) the circular mean is
undefined and 0 is returned; :func:`circular_resultant` gives the resultant
length so callers can tell.

The mean of a belief split between distant modes (a layout turned almost
onto itself) lies between them, where no pose explains the readings.
:func:`mode_estimate` returns instead the mean of the heaviest mode: among
candidate particles drawn at evenly spaced quantiles of the weights, the one
whose window (translation radius, angle half-width) holds the most weight;
the point estimate is the weighted mean of the particles in that window, and
the covariance is that of the whole belief about it, so it still reports
the other modes' spread.  A belief that fits in one window gives the plain
mean.

The filter's estimate is :func:`supported_estimate`: the weighted mean,
unless another summary of the belief (the heaviest mode's mean, the mean of
the best particle's window, the global search's optimum) explains the whole
history better by more than a margin in nats; then the best of them.  So no
summary of the same belief explains the readings better than the estimate by
more than the margin, and a belief the readings do not contradict keeps the
paper's expectation.

**SE(3).**  Poses ``(t, r)`` (``r`` a rotation vector,
:mod:`ergoloc.world.transform3`) are averaged by :func:`se3_estimate`: the
translation linearly, the rotation as the unit quaternion ``q_bar``
maximizing ``sum_i w_i (q_bar . q_i)^2``, the eigenvector of the largest
eigenvalue of ``sum_i w_i q_i q_i^T`` (blind to the sign of each ``q_i``).
Deviations are taken in the local parametrization,
``d_i = (t_i - t_bar, log(R_bar^T R_i))``, and a mode's window tests the
translation distance and the geodesic angle.  :func:`mode_estimate` and
:func:`mode_labels` take either kind of pose (3 or 6 columns).

Recommended import::

    from ergoloc.localization.estimate import (
        mode_estimate, supported_estimate, weighted_estimate)
"""

from __future__ import annotations

import numpy as np

from ergoloc.world import transform3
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
    return mean, _covariance_about(th, w, mean)


def _covariance_about(th: np.ndarray, w: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """``sum_i w_i d_i d_i^T`` with wrapped angle deviations from ``mean``, symmetrized."""
    d = th - mean
    d[:, 2] = wrap_angle(d[:, 2])
    cov = (d * w[:, None]).T @ d
    return 0.5 * (cov + cov.T)


def _rotation_deviations(quaternions: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """``log(R_mean^T R_i)`` of quaternions ``(P, 4)`` about a mean ``(4,)``, shape (P, 3)."""
    rel = transform3.quaternion_multiply(transform3.quaternion_conjugate(mean), quaternions)
    return transform3.rotvec_from_quaternion(rel)


def se3_estimate(particles, weights) -> tuple[np.ndarray, np.ndarray]:
    """Mean SE(3) pose and covariance of a weighted particle set (module docstring).

    Parameters
    ----------
    particles : array_like, shape (P, 6)
        Poses ``(t, r)``.
    weights : array_like, shape (P,)
        Normalized non-negative weights.

    Returns
    -------
    mean : ndarray, shape (6,)
        Weighted mean translation and the rotation vector of the mean quaternion.
    cov : ndarray, shape (6, 6)
        ``sum_i w_i d_i d_i^T`` in the local parametrization.
    """
    th = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    if th.ndim != 2 or th.shape[1] != 6 or w.shape != (th.shape[0],):
        raise ValueError(f"particles: must have shape (P, 6) matching weights (P,), got "
                         f"{th.shape} and {w.shape}")
    q = transform3.quaternion_from_rotvec(th[:, 3:])
    scatter = (q * w[:, None]).T @ q
    q_bar = np.linalg.eigh(0.5 * (scatter + scatter.T))[1][:, -1]
    mean = np.r_[w @ th[:, :3], transform3.rotvec_from_quaternion(q_bar)]
    return mean, _se3_covariance_about(th, w, mean, q)


def _se3_covariance_about(th: np.ndarray, w: np.ndarray, mean: np.ndarray,
                          quaternions: np.ndarray | None = None) -> np.ndarray:
    """``sum_i w_i d_i d_i^T`` about ``mean`` (the particles' quaternions, if known, save
    their conversion)."""
    q = transform3.quaternion_from_rotvec(th[:, 3:]) if quaternions is None else quaternions
    d = np.column_stack([th[:, :3] - mean[:3], _rotation_deviations(
        q, transform3.quaternion_from_rotvec(mean[3:]))])
    cov = (d * w[:, None]).T @ d
    return 0.5 * (cov + cov.T)


def _se3_window_members(centres: np.ndarray, particles: np.ndarray, window) -> np.ndarray:
    """``(K, P)`` mask of SE(3) poses within a window (translation radius, geodesic angle):
    the angle test is ``|q_c . q_p| >= cos(h / 2)``."""
    d = centres[:, None, :3] - particles[None, :, :3]
    near = np.einsum("kpi,kpi->kp", d, d) <= window[0] ** 2
    if window[1] >= np.pi:
        return near
    qc = transform3.quaternion_from_rotvec(centres[:, 3:])
    qp = transform3.quaternion_from_rotvec(particles[:, 3:])
    return near & (np.abs(qc @ qp.T) >= np.cos(0.5 * window[1]))


#: Candidate particles examined by :func:`mode_estimate`.
MODE_CANDIDATES = 64


def _window_members(centres: np.ndarray, particles: np.ndarray, window) -> np.ndarray:
    """``(K, P)`` mask: particle ``j`` lies within the window of centre ``k``
    (``|wrap(a - b)| <= h`` is tested as ``cos(a - b) >= cos h``, for ``h < pi``);
    SE(3) poses (6 columns) by :func:`_se3_window_members`."""
    if particles.shape[1] == 6:
        return _se3_window_members(centres, particles, window)
    dx = centres[:, None, 0] - particles[None, :, 0]
    dy = centres[:, None, 1] - particles[None, :, 1]
    near = dx * dx + dy * dy <= window[0] ** 2
    if window[1] >= np.pi:
        return near
    cos_c, sin_c = np.cos(centres[:, 2]), np.sin(centres[:, 2])
    cos_p, sin_p = np.cos(particles[:, 2]), np.sin(particles[:, 2])
    return near & (np.outer(cos_c, cos_p) + np.outer(sin_c, sin_p) >= np.cos(window[1]))


def mode_estimate(particles, weights, window) -> tuple[np.ndarray, np.ndarray]:
    """Mean of the heaviest mode and the belief's covariance about it.

    Parameters
    ----------
    particles : array_like, shape (P, k)
        SE(2) poses (k = 3) or SE(3) poses (k = 6).
    weights : array_like, shape (P,)
        Normalized non-negative weights.
    window : tuple of float
        Translation radius (length units) and angle half-width (rad) of a
        mode (in SE(3) the geodesic angle).

    Returns
    -------
    mean : ndarray, shape (k,)
    cov : ndarray, shape (k, k)
        ``sum_i w_i d_i d_i^T`` with ``d_i`` the deviations from ``mean``.
    """
    th = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    mean, cov = _mean_and_covariance(th, w)
    mode = _heaviest_mode(th, w, window, mean)
    return (mean, cov) if mode is mean else (mode, covariance_about(th, w, mode))


def _mean_and_covariance(th: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`weighted_estimate`, or :func:`se3_estimate` for poses of 6 columns."""
    se3 = th.ndim == 2 and th.shape[1] == 6
    return (se3_estimate if se3 else weighted_estimate)(th, w)


def _heaviest_mode(th: np.ndarray, w: np.ndarray, window, mean: np.ndarray) -> np.ndarray:
    """The mean of the heaviest mode (:func:`mode_estimate`), or ``mean`` itself (the same
    object) when the whole belief fits in the window about it."""
    if np.all(_window_members(mean[None], th, window)[0] | (w == 0)):
        return mean
    cdf = np.cumsum(w)
    quantiles = (np.arange(MODE_CANDIDATES) + 0.5) / MODE_CANDIDATES * cdf[-1]
    idx = np.unique(np.minimum(np.searchsorted(cdf, quantiles), th.shape[0] - 1))
    members = _window_members(th[idx], th, window)
    best = int(np.argmax(members @ w))
    return _window_mean(th, w, members[best], th[idx[best]])


def _window_mean(th: np.ndarray, w: np.ndarray, members: np.ndarray,
                 centre: np.ndarray) -> np.ndarray:
    """Weighted mean of the particles ``members`` (a mask) about ``centre``, a pose of the
    window (the angle averaged as deviations from the centre's); the centre itself if the
    window holds no weight."""
    local = np.where(members, w, 0.0)
    if local.sum() <= 0.0:
        return centre.copy()
    local /= local.sum()
    if th.shape[1] == 6:
        return se3_estimate(th, local)[0]
    mode = np.empty(3)
    mode[:2] = local @ th[:, :2]
    mode[2] = wrap_angle(centre[2] + circular_mean(wrap_angle(th[:, 2] - centre[2]), local))
    return mode


def covariance_about(particles, weights, centre) -> np.ndarray:
    """``sum_i w_i d_i d_i^T`` of the deviations ``d_i`` of the particles ``(P, k)`` from a
    pose ``centre`` (k = 3: wrapped angle; k = 6: local parametrization), shape (k, k)."""
    th = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    centre = np.asarray(centre, dtype=float)
    if th.shape[1] == 6:
        return _se3_covariance_about(th, w, centre)
    return _covariance_about(th, w, centre)


def supported_estimate(particles, weights, log_likelihood, score, window, margin,
                       extra=()) -> tuple[np.ndarray, np.ndarray]:
    """The weighted mean, unless the history explains another summary of the belief better
    by more than ``margin`` nats; then that summary.

    The candidates are the weighted mean (:func:`weighted_estimate` or
    :func:`se3_estimate`), the mean of the heaviest mode (:func:`mode_estimate`),
    the mean of the best particle's window (the particle of highest ``L_n``) and
    the poses ``extra`` (the global search's last optimum).  Each is scored by the
    history log-likelihood ``L_n``; the mean stands unless a candidate's ``L_n``
    exceeds its own by more than ``margin``, and then the highest-scoring
    candidate is the estimate.  So a belief split between modes, whose mean lies
    where no pose explains the readings, is summarized by a pose of one of its
    modes, while a belief the history does not contradict keeps the paper's
    expectation.

    Parameters
    ----------
    particles, weights, window
        As in :func:`mode_estimate`.
    log_likelihood : array_like, shape (P,)
        ``L_n`` of every particle.
    score : callable
        ``score(poses (K, k)) -> (K,)``: ``L_n`` of poses over the history.
    margin : float
        Nats (> 0; ``inf`` always keeps the mean).
    extra : sequence of array_like, shape (k,)
        Further candidate poses.

    Returns
    -------
    estimate : ndarray, shape (k,)
    cov : ndarray, shape (k, k)
        The belief's covariance about the estimate.
    """
    th = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    mean, cov = _mean_and_covariance(th, w)
    if not np.isfinite(margin):
        return mean, cov
    best = th[int(np.argmax(log_likelihood))]
    around_best = _window_mean(th, w, _window_members(best[None], th, window)[0], best)
    candidates = np.vstack([mean, _heaviest_mode(th, w, window, mean), around_best,
                            *(np.asarray(e, dtype=float) for e in extra)])
    ll = np.asarray(score(candidates), dtype=float)
    top = int(np.argmax(np.where(np.isfinite(ll), ll, -np.inf)))
    if not ll[top] - ll[0] > margin:
        return mean, cov
    return candidates[top].copy(), covariance_about(th, w, candidates[top])


def mode_labels(particles, weights, window, *, min_share: float, max_modes: int) -> np.ndarray:
    """Group a weighted particle set into its modes and a diffuse remainder.

    Greedy: the particle whose window (translation radius, angle half-width)
    holds the most of the weight not yet grouped becomes a mode's centre and
    its window's ungrouped particles the mode, until ``max_modes`` modes or
    until the heaviest window holds less than ``min_share`` of the weight.
    Costs ``O(P^2)``: meant for a subsample of the belief.

    Parameters
    ----------
    particles, weights, window
        As in :func:`mode_estimate`.
    min_share : float
        Least weight of a mode, in (0, 1].
    max_modes : int
        Most modes, >= 1.

    Returns
    -------
    ndarray of int, shape (P,)
        Mode index ``0 .. K-1`` (heaviest first), or ``K`` for the particles in
        no mode (the remainder, possibly empty).
    """
    th = np.asarray(particles, dtype=float)
    w = np.asarray(weights, dtype=float)
    members = _window_members(th, th, window)
    labels = np.full(th.shape[0], -1)
    for k in range(int(max_modes)):
        free = labels < 0
        mass = members @ np.where(free, w, 0.0)
        best = int(np.argmax(np.where(free, mass, -1.0)))
        if not free[best] or mass[best] < min_share:
            break
        labels[members[best] & free] = k
    labels[labels < 0] = labels.max() + 1
    return labels
