"""Vectorised multilinear interpolation of cell-centred grids (image convention).

A grid over the box ``[lower, upper]`` stores one value per cell centre (see
:mod:`ergoloc.grids`: axis 0 is the last coordinate).  Between the cell
centres the value is the multilinear (bilinear in 2-D, trilinear in 3-D)
interpolant

    q(s) = sum_corners  prod_d w_d(s)  q[corner],   w_d in {f_d, 1 - f_d},

where ``f_d`` is the fractional position of ``s_d`` between the two
neighbouring centres along coordinate ``d``.  Between the outermost centres
and the box boundary (the outer half cell) the coordinate is clamped to the
outermost centre, so the interpolant is constant there along that coordinate.
Points outside the closed box get ``outside_value``.

The implementation computes one flat base index and one offset per
coordinate, gathers the ``2^v`` corners from the flattened grid and blends
them by nested linear interpolation (``2^v - 1`` lerps), so a call costs a few
passes over the points and no per-call setup (no
``scipy.interpolate.RegularGridInterpolator`` object, whose construction and
generic code path are slower at 10^6 points).

Recommended import::

    from ergoloc.models.interp import interpolate
"""

from __future__ import annotations

import numpy as np


def interpolate(grid: np.ndarray, lower: np.ndarray, upper: np.ndarray, points: np.ndarray,
                outside_value: float = 0.0) -> np.ndarray:
    """Multilinear interpolation of a cell-centred grid at arbitrary points.

    Parameters
    ----------
    grid : ndarray, shape (n_{v-1}, ..., n_0) or (n_{v-1}, ..., n_0, c)
        Cell-centre values in the image convention, optionally with one
        trailing channel axis (e.g. the ``v`` components of a gradient).
    lower, upper : ndarray, shape (v,)
        Box bounds in coordinate order (validated by the caller).
    points : ndarray, shape (N, v)
        Query points in coordinate order (validated, finite).
    outside_value : float
        Value of every channel at points outside the closed box.

    Returns
    -------
    values : ndarray, shape (N,) or (N, c)
        Interpolated values; shape ``(N,)`` for a grid without channel axis.
    """
    v = lower.size
    spatial = grid.shape[:v]
    base, offsets, fractions, outside = _stencil(spatial, lower, upper, points)
    channels = grid.reshape(int(np.prod(spatial)), -1)
    columns = [_lerp(np.ascontiguousarray(channels[:, c]), base, offsets, fractions, v - 1)
               for c in range(channels.shape[1])]
    out = np.stack(columns, axis=1) if grid.ndim > v else columns[0]
    out[outside] = outside_value
    return out


def _stencil(spatial: tuple[int, ...], lower: np.ndarray, upper: np.ndarray,
             points: np.ndarray) -> tuple[np.ndarray, list[int], list[np.ndarray], np.ndarray]:
    """Flat index of the lower corner, per-coordinate index offsets and fractions, outside mask."""
    v = lower.size
    n_points = points.shape[0]
    base = np.zeros(n_points, dtype=np.intp)
    outside = np.zeros(n_points, dtype=bool)
    offsets, fractions = [], []
    stride = 1
    for d in range(v):
        n = spatial[v - 1 - d]
        extent = upper[d] - lower[d]
        t = points[:, d] - lower[d]
        outside |= t < 0.0
        outside |= t > extent
        t *= n / extent
        t -= 0.5
        np.clip(t, 0.0, n - 1.0, out=t)
        i0 = t.astype(np.intp)
        np.minimum(i0, max(n - 2, 0), out=i0)
        t -= i0
        i0 *= stride
        base += i0
        offsets.append(stride if n > 1 else 0)
        fractions.append(t)
        stride *= n
    return base, offsets, fractions, outside


def _lerp(flat: np.ndarray, index: np.ndarray, offsets: list[int], fractions: list[np.ndarray],
          d: int) -> np.ndarray:
    """Gather the corners of coordinates ``0..d`` at ``index`` and blend them linearly."""
    if d < 0:
        return flat[index]
    low = _lerp(flat, index, offsets, fractions, d - 1)
    high = _lerp(flat, index + offsets[d], offsets, fractions, d - 1)
    high -= low
    high *= fractions[d]
    high += low
    return high
