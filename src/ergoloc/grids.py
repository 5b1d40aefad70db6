"""Cell-centred grids over axis-aligned boxes.

Every gridded array in ergoloc uses the *image* convention: for a box in
``v`` dimensions the array has shape ``(n_{v-1}, ..., n_1, n_0)``, i.e. axis 0
runs along the **last** coordinate (y in 2-D, z in 3-D) and the last axis runs
along x.  ``values[i, j]`` of a 2-D array is the value at ``y = centre i``,
``x = centre j``.  Cell ``j`` along coordinate ``d`` has its centre at
``lower[d] + (j + 1/2) * (upper[d] - lower[d]) / n_d``.

Recommended import::

    from ergoloc.grids import cell_centres, grid_points
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_box


def as_box(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """Validate and return a box as two float arrays of shape ``(v,)``.

    Raises
    ------
    ValueError
        If the bounds differ in length, are not finite, or ``lower >= upper``
        along any coordinate.
    """
    return check_box(lower, upper, names="bounds")


def cell_centres(lower: float, upper: float, n: int) -> np.ndarray:
    """Centres of ``n`` equal cells covering ``[lower, upper]``, shape ``(n,)``."""
    width = (upper - lower) / n
    return lower + (np.arange(n) + 0.5) * width


def grid_points(lower, upper, shape) -> np.ndarray:
    """Cell centres of a grid in the image convention, flattened in C order.

    Parameters
    ----------
    lower, upper : array_like, shape (v,)
        Box bounds in coordinate order (x, y[, z]).
    shape : sequence of int, length v
        Array shape in the image convention ``(n_{v-1}, ..., n_0)``.

    Returns
    -------
    points : ndarray, shape (prod(shape), v)
        ``points[r]`` is the centre of the cell at flat C-order index ``r`` of
        an array of shape ``shape``, with columns in coordinate order.
    """
    lo, hi = as_box(lower, upper)
    v = lo.size
    shape = tuple(int(s) for s in shape)
    if len(shape) != v:
        raise ValueError(f"shape: expected {v} entries for a {v}-D box, got {len(shape)}")
    axes = [cell_centres(lo[d], hi[d], shape[v - 1 - d]) for d in range(v)]
    # meshgrid over array axes (last coordinate first), then reorder columns to (x, y[, z]).
    mesh = np.meshgrid(*axes[::-1], indexing="ij")
    return np.stack([m.reshape(-1) for m in mesh[::-1]], axis=1)


def cell_volume(lower, upper, shape) -> float:
    """Volume (area in 2-D) of one grid cell."""
    lo, hi = as_box(lower, upper)
    n = np.asarray(shape[::-1], dtype=float)
    return float(np.prod((hi - lo) / n))
