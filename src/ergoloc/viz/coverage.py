"""Figure of an ergodic coverage run (``ergoloc cover``).

The target density is drawn as an image over the box with the trajectory on
top.  For a 3-D box the figure has three panels: the density summed along z,
y and x (projections onto the xy, xz and yz planes) with the trajectory
projected onto each plane.

Gridded inputs use the image convention of :mod:`ergoloc.grids`.

Recommended import::

    from ergoloc.viz.coverage import plot_coverage
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ergoloc.viz import _layers as layers
from ergoloc.viz._io import STATIC_SUFFIXES, output_path, save_figure

DENSITY_CMAP = "Greys"

# 3-D projections: (name, coordinate on the horizontal axis, on the vertical axis,
# array axis summed over); arrays are (z, y, x).
_PROJECTIONS = (("xy", 0, 1, 0), ("xz", 0, 2, 1), ("yz", 1, 2, 2))
_AXIS_NAMES = ("x", "y", "z")


def plot_coverage(path: str | os.PathLike, density: ArrayLike, lower: ArrayLike,
                  upper: ArrayLike, trajectory: ArrayLike, *, title: str | None = None,
                  dpi: float = 110) -> Path:
    """Target density with the coverage trajectory over it.

    Parameters
    ----------
    path : str or os.PathLike
        Output file, ``.png``, ``.pdf`` or ``.svg``; its directory must exist.
    density : array_like, shape (ny, nx) or (nz, ny, nx)
        Non-negative density at the cell centres of the box (image convention).
    lower, upper : array_like, shape (v,)
        Box bounds, v = density.ndim.
    trajectory : array_like, shape (T, v)
        Visited positions.
    title : str, optional
    dpi : float

    Returns
    -------
    pathlib.Path
    """
    out = output_path(path, STATIC_SUFFIXES)
    dens = np.asarray(density, dtype=float)
    if dens.ndim not in (2, 3):
        raise ValueError(f"density: must be 2-D or 3-D, got {dens.ndim}-D")
    v = dens.ndim
    lo = np.asarray(lower, dtype=float).reshape(-1)
    hi = np.asarray(upper, dtype=float).reshape(-1)
    if lo.shape != (v,) or hi.shape != (v,) or np.any(lo >= hi):
        raise ValueError(f"lower: lower and upper must have {v} entries with lower < upper")
    traj = np.asarray(trajectory, dtype=float)
    if traj.ndim != 2 or traj.shape[1] != v:
        raise ValueError(f"trajectory: must have shape (T, {v}), got {traj.shape}")

    panels = [("xy", 0, 1, None)] if v == 2 else list(_PROJECTIONS)
    fig = layers.new_figure((4.6 * len(panels), 4.4), dpi)
    for i, (name, a, b, summed) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), i + 1)
        field = dens if summed is None else dens.sum(axis=summed)
        image = layers.draw_field(ax, field, lo[[a, b]], hi[[a, b]], DENSITY_CMAP,
                                  layers.resolve_vmax(None, [field]))
        layers.box_axes(ax, lo[[a, b]], hi[[a, b]])
        ax.set_xlabel(_AXIS_NAMES[a])
        ax.set_ylabel(_AXIS_NAMES[b])
        layers.draw_path(ax, traj[:, [a, b]], layers.EXPLORE_COLOR, linewidth=0.8)
        layers.draw_head(ax, traj[:, [a, b]], layers.EXPLORE_COLOR)
        if v == 3:
            ax.set_title(f"{name} projection")
        label = "target density" if v == 2 else \
            f"density summed over {_AXIS_NAMES[v - 1 - summed]}"
        fig.colorbar(image, ax=ax, shrink=0.8, label=label)
    fig.suptitle(title if title is not None else "ergodic coverage")
    return save_figure(fig, out)
