"""The inner loop of the global search: bounds of ``L_n`` over many nodes at once.

For node ``b`` (an angle interval of half-width ``a_b`` around ``phi_b``
times a ``u`` cell of half-width ``e_b`` around ``u_b``) and reading ``i``
(offset ``v_i`` from the readings' centroid, ``|v_i| = r_i``), the model-frame
point ``R(-phi_b) v_i + u_b`` is looked up in the pooled map whose window
covers ``rho = e_b + a_b r_i`` (see :mod:`ergoloc.localization.global_search`),
and the bound is ``sum_i c_i map[k(rho), j_y, j_x]``.

Every term is a log-probability, at most its value in the global map (the
extreme of ``p`` over the whole lattice), so the sum over the first ``i``
readings plus the global values of the rest (``suffix[i]``) is an upper bound
too.  Most nodes of a search are pruned, so both implementations give a node
up at the first check where that bound falls below the pruning ``floor``: the
search orders the readings contacts first (a contact that falls in free
space costs several nats) and checks after them and then every
:data:`CHECK_EVERY` free readings.

Two implementations compute the same numbers (up to the order of the
floating-point sum): :func:`node_bounds_numpy`, vectorized, and a compiled
loop (:func:`ergoloc.localization._compiled.node_bounds`) that avoids the
``(B, N)`` temporaries.  :func:`node_bounds` chooses between them as
:mod:`ergoloc.localization.backends` says.

Recommended import::

    from ergoloc.localization.bound_kernel import node_bounds
"""

from __future__ import annotations

import itertools

import numpy as np

from ergoloc.localization.backends import compiled, use_compiled

#: Free readings between two checks of :func:`node_bounds_numpy` (and the compiled loop).
CHECK_EVERY = 64


def node_bounds_numpy(phi, half_angle, uc, half_width, v, radius, contact, counts, maps_contact,
                      maps_free, origin, step, window_index, floor, checks,
                      suffix) -> np.ndarray:
    """Upper bounds of ``L_n`` over ``B`` nodes, shape ``(B,)`` (vectorized).

    Parameters
    ----------
    phi, half_angle, half_width : ndarray, shape (B,)
        Angle-interval centres and half-widths (rad), ``u``-cell half-widths.
    uc : ndarray, shape (B, 2)
        ``u``-cell centres.
    v : ndarray, shape (N, 2)
        Reading offsets from their centroid; ``radius = |v|``, shape (N,).
    contact : ndarray of bool, shape (N,)
    counts : ndarray, shape (N,)
    maps_contact, maps_free : ndarray, shape (K, H, W)
        Pooled log-probability maps, window ``k`` covering ``k``-th window size.
    origin, step : ndarray, shape (2,)
        Lattice of the maps: node ``(j_x, j_y)`` at ``origin + step * j``.
    window_index : ndarray of int, shape (M,)
        Map index for a required window of ``m`` nodes (``m >= M - 1``: the last entry).
    floor : float
        Bounds below it are not needed exactly (the search prunes them);
        ``-inf`` for every bound in full.
    checks : ndarray of int, shape (C,)
        Increasing reading counts ``0 < i < N`` after which a node may be given up.
    suffix : ndarray, shape (N + 1,)
        ``suffix[i]`` bounds the terms of readings ``i`` onwards over any pose (the
        global maps' values).

    Returns
    -------
    ndarray, shape (B,)
        Each node's bound; a node whose partial sum over the first ``i`` readings
        plus ``suffix[i]`` fell below ``floor`` at a check gets that value
        instead, still an upper bound (every term is a log-probability, <= its
        global value) and below ``floor``.
    """
    out = np.zeros(phi.size)
    alive = np.arange(phi.size)
    edges = [0, *np.asarray(checks, dtype=np.intp).tolist(), v.shape[0]]
    for first, stop in itertools.pairwise(edges):
        rows = slice(first, stop)
        out[alive] += _terms(phi[alive], half_angle[alive], uc[alive], half_width[alive],
                             v[rows], radius[rows], contact[rows], counts[rows], maps_contact,
                             maps_free, origin, step, window_index)
        if stop < v.shape[0]:
            given_up = out[alive] + suffix[stop] < floor
            out[alive[given_up]] += suffix[stop]
            alive = alive[~given_up]
    return out


def _terms(phi, half_angle, uc, half_width, v, radius, contact, counts, maps_contact,
           maps_free, origin, step, window_index) -> np.ndarray:
    """``sum_i c_i map[k_i, j_i]`` over the given readings for each node, shape (B,)."""
    c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
    sx = c * v[:, 0] + s * v[:, 1] + uc[:, 0:1]
    sy = -s * v[:, 0] + c * v[:, 1] + uc[:, 1:2]
    rho = half_width[:, None] + half_angle[:, None] * radius
    need = np.ceil(rho / float(np.min(step)) + 0.5).astype(np.intp)
    k = window_index[np.minimum(need, window_index.size - 1)]
    h, w = maps_contact.shape[1:]
    jx = np.clip(np.rint((sx - origin[0]) / step[0]).astype(np.intp), 0, w - 1)
    jy = np.clip(np.rint((sy - origin[1]) / step[1]).astype(np.intp), 0, h - 1)
    out = np.zeros(phi.size)
    if np.any(contact):
        out += maps_contact[k[:, contact], jy[:, contact], jx[:, contact]] @ counts[contact]
    if not np.all(contact):
        free = ~contact
        out += maps_free[k[:, free], jy[:, free], jx[:, free]] @ counts[free]
    return out


def node_bounds(*args, backend: str = "auto") -> np.ndarray:
    """Node bounds with the compiled loop when available (``backend``: auto | numpy | numba).

    Arguments as in :func:`node_bounds_numpy`.
    """
    if use_compiled(backend):
        return compiled("node_bounds")(*args)
    return node_bounds_numpy(*args)
