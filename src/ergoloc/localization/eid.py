"""Expected information density (EID) of a frozen model under a pose belief (paper Lemma 1).

For a search-space point ``s`` and a pose ``theta`` the reading sees the
model at ``s_bar = g(theta)^{-1} s``.  With ``Gamma(s_bar)`` the contact
probability, the chain rule (paper Eq. 6-8) gives the Fisher information
about theta of one reading at ``s``,

    I(s, theta) = J^T I(s_bar) J,   J = d(g(theta)^{-1} s) / d theta   (v x k),
    I(s_bar)    = dGamma/ds_bar^T Sigma^{-1} dGamma/ds_bar,

and the EID of paper Eq. 5 is the D-optimality measure of its
expectation over the belief,

    M(s)   = E_theta[ J^T I(s_bar) J ]  (k x k),     phi(s) = det M(s),

with ``v = 2, k = 3`` in SE(2) and ``v = 3, k = 6`` in SE(3), where ``J``
is taken in the local parametrization of :mod:`ergoloc.world.transform3`
(translation, then a right rotation perturbation).

Choices made here (all documented parameters):

- ``Gamma = fp + (1 - fp - fn) p`` is the probability of a contact reading
  with the sensor's noise rates (``Gamma = p`` by default) and, by default,
  ``Sigma`` is its Bernoulli variance ``Gamma (1 - Gamma)``, floored at
  ``variance_floor``; then ``I(s_bar)`` is the Fisher information of a
  binary reading.  A constant noise standard deviation ``sigma`` can be
  given instead.
- The expectation is a Monte Carlo average over at most ``n_samples``
  particles, drawn by systematic resampling with the passed Generator (all
  particles with their weights when there are no more than ``n_samples``).
- Each ``J^T I J = g g^T / Sigma`` (``g = J^T dGamma/ds_bar``) has rank one,
  so ``det M`` vanishes when the belief concentrates (it is exactly 0 for a
  single particle).  It is regularized as
  ``det(M + delta I)`` with ``delta = regularization * tr(M) / k``; for a
  well-conditioned ``M`` this is ``det M (1 + O(regularization))``, for a rank
  one ``M`` it is ``~ regularization^(k-1) tr(M)^k / k^(k-1)``: the trace
  criterion, of the same degree in ``M``.  ``M`` is first divided by the largest trace over the
  points so the determinant cannot under- or overflow.
- The density returned for a set of points is normalized to mean 1 over the
  points (on a uniform grid, divide by the box area to integrate to one);
  if it is 0 everywhere (zero model gradient, or all points outside the
  moved model) the result is uniform.  It is always finite and >= 0.

Recommended import::

    from ergoloc.localization.eid import (
        expected_information_density, expected_information_grid)
"""

from __future__ import annotations

import numpy as np

from ergoloc.grids import as_box, grid_points
from ergoloc.localization.estimate import mode_labels
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.measurement import model_gradient
from ergoloc.localization.resampling import systematic_resample
from ergoloc.noise import mutual_information
from ergoloc.validation import (
    InvalidValue,
    check_array,
    check_instance,
    check_integer,
    check_interval,
    check_positive,
    check_positive_array,
    check_weights,
)

_BLOCK = 1 << 14


def _belief_sample(particles, weights, n_samples: int, rng: np.random.Generator,
                   pose_dim: int):
    th = np.asarray(particles, dtype=float)
    if th.ndim != 2 or th.shape[1] != pose_dim or th.shape[0] == 0:
        raise ValueError(f"particles: must have shape (P, {pose_dim}) with P >= 1, got "
                         f"{th.shape}")
    w = check_weights("weights", weights, th.shape[0])
    check_integer("n_samples", n_samples, 1)
    w = w / w.sum()
    if th.shape[0] <= n_samples:
        return th, w
    idx = systematic_resample(w, rng, n_samples)
    return th[idx], np.full(idx.size, 1.0 / idx.size)


def expected_information_matrix(likelihood: ContactLikelihood, particles, weights, points, *,
                                rng: np.random.Generator, n_samples: int = 100,
                                sigma: float | None = None,
                                variance_floor: float = 1e-2) -> np.ndarray:
    """``M(s) = E_theta[J^T I(s_bar) J]`` at search-space points (paper Lemma 1).

    Parameters
    ----------
    likelihood : ContactLikelihood
        The reading model: the frozen measurement model, the sensor's noise
        rates (``Gamma`` is its :meth:`~ContactLikelihood.noisy_contact`) and
        the backend; on a 2-D :class:`~ergoloc.models.grid.GridModel` the
        compiled loop is used where the likelihood uses it
        (:mod:`ergoloc.localization.backends`).
    particles : array_like, shape (P, k)
        Belief particles: ``(t_x, t_y, phi)`` in SE(2), ``(t, r)`` in SE(3)
        (the likelihood's ``pose_dim``).
    weights : array_like, shape (P,)
        Non-negative weights (normalized here).
    points : array_like, shape (N, v)
        Search-space points s (the likelihood's ``dim``).
    rng : numpy.random.Generator
        Draws the particle subsample.
    n_samples : int
        Largest number of particles in the Monte Carlo average.
    sigma : float, optional
        Constant reading noise standard deviation (> 0); default: Bernoulli
        variance ``max(Gamma (1 - Gamma), variance_floor)``.
    variance_floor : float
        Floor of the Bernoulli variance, in (0, 0.25].

    Returns
    -------
    ndarray, shape (N, k, k)
        Symmetric positive semi-definite matrices, in units of
        1 / (length^2) for the translation block.
    """
    check_instance("likelihood", likelihood, ContactLikelihood)
    pts = check_array("points", points, (None, likelihood.dim))
    theta, w = _belief_sample(particles, weights, n_samples, rng, likelihood.pose_dim)
    return _information_matrix(likelihood, theta, w, pts, sigma, variance_floor)


def _information_matrix(likelihood: ContactLikelihood, theta: np.ndarray, w: np.ndarray,
                        pts: np.ndarray, sigma: float | None,
                        variance_floor: float) -> np.ndarray:
    """``sum_j w_j J_j^T I J_j`` over the poses ``theta`` (m, k), shape (N, k, k)."""
    if sigma is not None:
        check_positive("sigma", sigma)
    check_interval("variance_floor", variance_floor, 0.0, 0.25, closed="right")
    model, centre, gain = likelihood.model, likelihood.centre, likelihood.gain
    if likelihood.uses_compiled:
        grids = ((model.gradient,) if likelihood.dim == 2 else
                 tuple(np.ascontiguousarray(model.gradient[..., d]) for d in range(3)))
        return likelihood.kernel("information_matrix")(
            *likelihood.kernel_poses(theta), w, pts, model.values, *grids, model.lower,
            model.upper, centre, likelihood.false_positive, gain,
            -1.0 if sigma is None else sigma ** 2, variance_floor)
    k = likelihood.pose_dim
    out = np.zeros((pts.shape[0], k, k))
    step = max(1, _BLOCK // theta.shape[0])
    for j in range(0, pts.shape[0], step):
        block = pts[j:j + step]
        s_bar = likelihood.to_model(theta, block)
        p, grad = model_gradient(model, s_bar)
        gamma = np.clip(likelihood.noisy_contact(p), 0.0, 1.0)
        g = gain * likelihood.pullback(theta, block, s_bar, grad)
        var = (sigma ** 2 if sigma is not None
               else np.maximum(gamma * (1.0 - gamma), variance_floor))
        weighted = g * (w[:, None] / var)[..., None]
        if k == 6:
            out[j:j + step] = np.matmul(weighted.transpose(1, 2, 0), g.transpose(1, 0, 2))
            continue
        for a in range(k):
            for b in range(a, k):
                out[j:j + step, a, b] = out[j:j + step, b, a] = np.einsum(
                    "sn,sn->n", weighted[..., a], g[..., b])
    return out


def _symmetric_det3(m: np.ndarray) -> np.ndarray:
    """Determinants of symmetric 3 x 3 matrices ``(N, 3, 3)`` by cofactors, shape (N,)
    (a batched LU costs ten times more at this size)."""
    a, b, c = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    d, e, f = m[:, 1, 1], m[:, 1, 2], m[:, 2, 2]
    return a * (d * f - e * e) - b * (b * f - c * e) + c * (b * e - c * d)


def _symmetric_det(m: np.ndarray) -> np.ndarray:
    """Determinants of symmetric matrices ``(N, k, k)``, shape (N,): cofactors for k = 3."""
    return _symmetric_det3(m) if m.shape[1] == 3 else np.linalg.det(m)


def information_density_from_matrix(matrix, regularization: float = 1e-2) -> np.ndarray:
    """Regularized D-optimality ``det(M + delta I)``, normalized to mean 1.

    Parameters
    ----------
    matrix : array_like, shape (N, k, k)
        Expected information matrices ``M(s)``, ``k`` = 3 (SE(2)) or 6 (SE(3)).
    regularization : float
        ``delta = regularization * tr(M) / k``; in (0, 1].

    Returns
    -------
    ndarray, shape (N,)
        Finite, >= 0, mean 1 (uniform when every ``M`` is zero or non-finite).
    """
    m = np.asarray(matrix, dtype=float)
    if m.ndim != 3 or m.shape[1:] not in ((3, 3), (6, 6)):
        raise ValueError(f"matrix: must have shape (N, 3, 3) or (N, 6, 6), got {m.shape}")
    check_interval("regularization", regularization, 0.0, 1.0, closed="right")
    if m.shape[0] == 0:
        return np.zeros(0)
    finite = np.all(np.isfinite(m), axis=(1, 2))
    if not np.all(finite):
        m = np.where(finite[:, None, None], m, 0.0)
    trace = np.trace(m, axis1=1, axis2=2)
    top = float(np.max(trace))
    if not top > 0:
        return np.ones(m.shape[0])
    # Only the points with information need a determinant: det(0 + 0 I) = 0.
    k = m.shape[1]
    live = np.flatnonzero(trace > 0)
    delta = regularization * trace[live] / top / float(k)
    density = np.zeros(m.shape[0])
    density[live] = np.maximum(_symmetric_det(m[live] / top + delta[:, None, None] * np.eye(k)),
                               0.0)
    total = float(np.sum(density))
    if not (np.isfinite(total) and total > 0):
        return np.ones(m.shape[0])
    return density * (m.shape[0] / total)


def expected_information_density(likelihood: ContactLikelihood, particles, weights, points, *,
                                 rng: np.random.Generator, n_samples: int = 100,
                                 regularization: float = 1e-2, sigma: float | None = None,
                                 variance_floor: float = 1e-2, mode_window=None,
                                 mode_share: float = 0.05, max_modes: int = 8,
                                 disagreement: float = 0.0) -> np.ndarray:
    """EID ``phi(s)`` of paper Eq. 5 at search-space points, normalized to mean 1.

    With ``mode_window`` the belief sample is first grouped into its modes
    and a diffuse remainder (:func:`~ergoloc.localization.estimate.mode_labels`)
    and the density is the mixture ``sum_c w_c phi_c(s)`` of the groups' own
    normalized EIDs, ``w_c`` the weight of group ``c``: each hypothesis gets
    exploration time in proportion to its probability where its own model
    is informative.  Without it (or with a single group, then the result is
    the same) ``M(s)`` averages over the whole belief; the determinant,
    cubic in ``M``, then rewards the places where all the modes agree (an
    object that looks the same under every mode) and starves the places
    that would tell the modes apart.

    The mixture still puts each group's time where *its own* model is
    informative, which may be where the groups predict the same readings.
    With ``disagreement = beta > 0`` a share ``beta`` of the density goes to
    the information a reading carries about which group holds,

        D(s) = H_b(sum_c w_c Gamma_c(s)) - sum_c w_c H_b(Gamma_c(s)),

    ``Gamma_c(s)`` the group's mean probability of a contact reading at ``s``
    and ``H_b`` the binary entropy (:func:`ergoloc.noise.mutual_information`,
    the EER score over the groups instead of the particles): the result is
    ``(1 - beta) sum_c w_c phi_c(s) + beta D(s) / mean(D)``.  ``D`` is zero
    for a single group, and then (or where ``D`` vanishes everywhere) the
    result is the mixture alone.

    Parameters
    ----------
    likelihood, particles, weights, points, rng, n_samples, sigma, variance_floor
        As in :func:`expected_information_matrix`.
    regularization : float
        As in :func:`information_density_from_matrix`.
    mode_window : tuple of float, optional
        Translation radius and angle half-width (rad) of a mode.
    mode_share : float
        Least weight of a mode, in (0, 1].
    max_modes : int
        Most modes, >= 1.
    disagreement : float
        Share ``beta`` of the groups' disagreement ``D``, in [0, 1]; it needs
        ``mode_window``.

    Returns
    -------
    ndarray, shape (N,)
        Finite, >= 0, mean 1 over the points.
    """
    check_instance("likelihood", likelihood, ContactLikelihood)
    pts = check_array("points", points, (None, likelihood.dim))
    check_interval("disagreement", disagreement, 0.0, 1.0, closed="both")
    if disagreement > 0 and mode_window is None:
        raise InvalidValue("disagreement", "needs mode_window (the groups it compares)")
    theta, w = _belief_sample(particles, weights, n_samples, rng, likelihood.pose_dim)
    if mode_window is None:
        labels = np.zeros(theta.shape[0], dtype=int)
    else:
        check_positive_array("mode_window", mode_window, (2,))
        check_interval("mode_share", mode_share, 0.0, 1.0, closed="right")
        check_integer("max_modes", max_modes, 1)
        labels = mode_labels(theta, w, mode_window, min_share=mode_share,
                             max_modes=max_modes)
    groups = [labels == group for group in np.unique(labels)]
    share = np.array([np.sum(w[keep]) for keep in groups]) / np.sum(w)
    density = np.zeros(pts.shape[0])
    for keep, w_c in zip(groups, share, strict=True):
        m = _information_matrix(likelihood, theta[keep], w[keep], pts, sigma, variance_floor)
        density += w_c * information_density_from_matrix(m, regularization)
    if disagreement > 0 and len(groups) > 1:
        split = _group_disagreement(likelihood, theta, w, groups, share, pts)
        if split is not None:
            density = (1.0 - disagreement) * density + disagreement * split
    return density


def _group_disagreement(likelihood: ContactLikelihood, theta, w, groups, share,
                        pts) -> np.ndarray | None:
    """``D(s)`` of :func:`expected_information_density`, normalized to mean 1 (``None`` if
    it vanishes at every point)."""
    gamma = likelihood.noisy_contact(likelihood.prob_contact(theta, pts))
    per_group = np.stack([w[keep] @ gamma[keep] / np.sum(w[keep]) for keep in groups])
    d = mutual_information(np.clip(per_group, 0.0, 1.0), share)
    total = float(np.sum(d))
    return d * (d.size / total) if total > 0 else None


def expected_information_grid(likelihood: ContactLikelihood, particles, weights, lower, upper,
                              shape, *,
                              rng: np.random.Generator, **kwargs) -> np.ndarray:
    """EID on the cell centres of a grid over W, integrating to one.

    Parameters
    ----------
    lower, upper : array_like, shape (v,)
        The search-space box W.
    shape : tuple of int
        Grid shape ``(n_y, n_x)`` or ``(n_z, n_y, n_x)`` (image convention of
        :mod:`ergoloc.grids`).
    **kwargs
        Passed to :func:`expected_information_density`.

    Returns
    -------
    ndarray, shape ``shape``
        Density values with ``sum * cell_volume = 1`` (midpoint rule).
    """
    lo, hi = as_box(lower, upper)
    pts = grid_points(lo, hi, shape)
    density = expected_information_density(likelihood, particles, weights, pts, rng=rng,
                                           **kwargs)
    return (density / float(np.prod(hi - lo))).reshape(tuple(int(n) for n in shape))
