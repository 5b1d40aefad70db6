"""Figures of the learned measurement model (stage 1, paper Sec. V).

* :func:`plot_likelihood_map` -- paper Fig. 3: the contact likelihood
  ``p(y = 1 | s)`` of a 2-D environment as dark regions beneath the purple
  object outlines, with the ergodic exploration trajectory (Algorithm 2) in
  red and the contact points marked.
* :func:`plot_likelihood_slices` -- paper Fig. 4(b): horizontal slices of a
  3-D likelihood.  The z-range is cut into ``n_slices`` equal bands
  ``[z_lo + k w, z_lo + (k + 1) w]``, ``w = (z_hi - z_lo) / n_slices``; panel
  ``k`` shows the grid layer containing the band centre and the part of the
  trajectory inside the band, optionally with the 0.5 contour of the true
  occupancy on the same layer.

Gridded inputs use the image convention of :mod:`ergoloc.grids` (axis 0 is the
last coordinate).  Each function writes its file atomically and returns the
path; the format follows the suffix (``.png``, ``.pdf`` or ``.svg``).

Recommended import::

    from ergoloc.viz import plot_likelihood_map, plot_likelihood_slices
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ergoloc.grids import cell_centres
from ergoloc.viz import _checks as check
from ergoloc.viz import _layers as layers
from ergoloc.viz import _panels as panels
from ergoloc.viz._io import STATIC_SUFFIXES, output_path, save_figure

MAX_COLUMNS = 4


def plot_likelihood_map(path: str | os.PathLike, likelihood: ArrayLike, lower: ArrayLike,
                        upper: ArrayLike, outlines: Sequence[ArrayLike], trajectory: ArrayLike,
                        contacts: ArrayLike | None = None, *, title: str | None = None,
                        vmax: float | None = None, dpi: float = 110) -> Path:
    """Contact likelihood map of a 2-D environment (paper Fig. 3).

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.  Its directory must exist.
    likelihood : array_like, shape (ny, nx)
        ``p(y = 1 | s)`` at the cell centres of the box, image convention, >= 0.
    lower, upper : array_like, shape (2,)
        Box bounds (x, y).
    outlines : list of array_like, each (n, 2), n >= 3
        Closed object outlines, drawn in purple.
    trajectory : array_like, shape (T, 2)
        Visited sensing points, drawn as a red line (T may be 0).
    contacts : array_like, shape (K, 2), optional
        Positions of the contact readings, drawn as orange crosses.
    title : str, optional
        Axes title; default names the quantity shown.
    vmax : float, optional
        Upper colour limit (> 0); default the largest likelihood value.
    dpi : float
        Resolution in dots per inch (> 0).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = output_path(path, STATIC_SUFFIXES)
    lo, hi = check.box(lower, upper, 2)
    lik = check.grid("likelihood", likelihood, 2, "ny, nx")
    outs = check.outline_list("outlines", outlines)
    traj = check.points("trajectory", trajectory, 2, "T")
    marks = None if contacts is None else check.points("contacts", contacts, 2, "K")
    top = panels.colour_limit(vmax, [lik])
    dpi = check.scalar("dpi", dpi, positive=True)

    fig = layers.new_figure((5.0, 4.6), dpi)
    ax = fig.add_subplot()
    image, _, _ = panels.draw_model(ax, lo, hi, lik, top, outs, traj, marks)
    layers.likelihood_colorbar(fig, image, ax)
    ax.set_title(title if title is not None else f"contact likelihood {layers.LIKELIHOOD_LABEL}")
    layers.legend_below(fig, panels.model_handles(marks is not None), 3)
    return save_figure(fig, out)


def slice_planes(z_lower: float, z_upper: float, nz: int, n_slices: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Grid layers and band edges of the slices of :func:`plot_likelihood_slices`.

    Parameters
    ----------
    z_lower, z_upper : float
        The z-range of the box.
    nz : int
        Number of grid layers along z.
    n_slices : int
        Number of equal bands, ``1 <= n_slices <= nz``.

    Returns
    -------
    layer : ndarray of int, shape (n_slices,)
        Index along axis 0 of the layer containing each band centre.
    edges : ndarray, shape (n_slices + 1,)
        Band edges ``z_lower + k (z_upper - z_lower) / n_slices``.
    """
    layer = np.floor((np.arange(n_slices) + 0.5) * nz / n_slices).astype(int)
    return layer, np.linspace(z_lower, z_upper, n_slices + 1)


def in_band(z: np.ndarray, edges: np.ndarray, k: int) -> np.ndarray:
    """Mask of ``z`` inside band ``k`` (half-open, the last band closed)."""
    upper_ok = z <= edges[k + 1] if k == edges.size - 2 else z < edges[k + 1]
    return (z >= edges[k]) & upper_ok


def plot_likelihood_slices(path: str | os.PathLike, likelihood: ArrayLike, lower: ArrayLike,
                           upper: ArrayLike, trajectory: ArrayLike, n_slices: int = 4,
                           true_occupancy: ArrayLike | None = None, *, title: str | None = None,
                           vmax: float | None = None, dpi: float = 110) -> Path:
    """Horizontal slices of a 3-D contact likelihood (paper Fig. 4b).

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    likelihood : array_like, shape (nz, ny, nx)
        ``p(y = 1 | s)`` on the box, image convention, >= 0.
    lower, upper : array_like, shape (3,)
        Box bounds (x, y, z).
    trajectory : array_like, shape (T, 3)
        Visited sensing points; each panel shows the points inside its z-band.
    n_slices : int
        Number of slices, ``1 <= n_slices <= nz``; laid out in balanced rows of at
        most 4.
    true_occupancy : array_like, shape (mz, my, mx), optional
        True occupancy (0/1) on the same box at any resolution; its layer
        nearest to each slice is outlined at level 0.5.
    title : str, optional
        Figure title.
    vmax : float, optional
        Upper colour limit (> 0), shared by all panels; default the largest value.
    dpi : float
        Resolution in dots per inch (> 0).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = output_path(path, STATIC_SUFFIXES)
    lo, hi = check.box(lower, upper, 3)
    lik = check.grid("likelihood", likelihood, 3, "nz, ny, nx")
    traj = check.points("trajectory", trajectory, 3, "T")
    n = check.integer("n_slices", n_slices, 1, lik.shape[0])
    occ = None if true_occupancy is None else check.grid("true_occupancy", true_occupancy, 3,
                                                         "mz, my, mx")
    top = panels.colour_limit(vmax, [lik])
    dpi = check.scalar("dpi", dpi, positive=True)

    layer, edges = slice_planes(lo[2], hi[2], lik.shape[0], n)
    z_centres = cell_centres(lo[2], hi[2], lik.shape[0])
    fig, axes = layers.panel_grid(n, MAX_COLUMNS, (2.7, 2.8), (0.8, 0.7), dpi)
    image = None
    for k, ax in enumerate(axes.flat[:n]):
        layers.box_axes(ax, lo, hi)
        image = layers.draw_field(ax, lik[layer[k]], lo, hi, layers.LIKELIHOOD_CMAP, top)
        near = np.where(in_band(traj[:, 2], edges, k)[:, None], traj[:, :2], np.nan)
        layers.draw_path(ax, near, layers.EXPLORE_COLOR, linewidth=0.9)
        if occ is not None:
            layers.occupancy_contour(ax, occ, lo, hi, z_centres[layer[k]])
        ax.set_title(f"z = {z_centres[layer[k]]:.2f}  (band {edges[k]:.2f} to {edges[k + 1]:.2f})",
                     fontsize=8)
    layers.likelihood_colorbar(fig, image, axes)
    handles = [layers.line_handle(layers.EXPLORE_COLOR, "trajectory within band")]
    if occ is not None:
        handles.append(layers.outline_handle(layers.OBJECT_COLOR, "true occupancy"))
    layers.legend_below(fig, handles, 2)
    return save_figure(fig, out, title)
