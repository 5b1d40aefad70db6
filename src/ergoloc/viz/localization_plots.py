"""Figures of active localization (stage 2, paper Sec. VI, Algorithm 3).

* :func:`plot_localization_snapshots` -- paper Fig. 5: a row of panels at
  several times, each with the expected information density (EID, Eq. 5) in
  the background (divided by the 99th percentile of its nonzero cells, on a
  square-root colour scale that saturates above 1), the belief ``p(theta)``
  drawn as the objects transformed by a few sampled particles (transparent
  green), the true objects in black and the trajectory up to that time in
  blue.
* :func:`plot_error_vs_time` -- the translation error ``||t_hat - t||`` and
  the rotation error ``|wrap(phi_hat - phi)|`` of the estimate over time, on
  two stacked axes with the success thresholds dashed, and the times at which
  the world moved and the filter declared change points as vertical lines.
* :func:`plot_eid_slices` -- 3-D localization: at several times the slice of
  the 3-D EID through the true translation's height (scaled as in the
  snapshots), the sampled particles' translations (green), the true
  translation (black star), the true objects' outline on that slice and the
  trajectory up to that time.

The caller transforms the outlines (``ergoloc.world.transform.apply``); these
functions only draw arrays.  Files are written atomically; the format
follows the suffix (``.png``, ``.pdf`` or ``.svg``).

Recommended import::

    from ergoloc.viz import plot_eid_slices, plot_error_vs_time, plot_localization_snapshots
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from ergoloc.viz import _checks as check
from ergoloc.viz import _layers as layers
from ergoloc.viz import _panels as panels
from ergoloc.viz._io import STATIC_SUFFIXES, output_path, save_figure

MAX_COLUMNS = 5


def plot_localization_snapshots(path: str | os.PathLike, snapshots: Sequence[dict[str, Any]],
                                search_lower: ArrayLike, search_upper: ArrayLike,
                                true_outlines: Sequence[ArrayLike], trajectory: ArrayLike,
                                traj_t: ArrayLike, *, belief_color: str = layers.BELIEF_COLOR,
                                title: str | None = None, dpi: float = 110) -> Path:
    """Snapshots of the belief during localization (paper Fig. 5).

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    snapshots : list of dict
        One panel each, in non-decreasing time, with keys

        - ``"t"`` : float, time in seconds;
        - ``"belief_outlines"`` : list (one per sampled particle) of lists of
          ``(n, 2)`` arrays, the objects transformed by that particle;
        - ``"eid"`` (optional) : ``(ny, nx)`` EID on the search box (image
          convention, >= 0) or None;
        - ``"belief_alpha"`` (optional) : opacity, a number or ``(P,)`` in
          ``[0, 1]``; default ``clip(2 / P, 0.04, 0.5)``;
        - ``"true_outlines"`` (optional) : the true outlines at ``t``, for a
          world that moved during the run; default ``true_outlines``.

        Laid out in balanced rows of at most 5 panels.
    search_lower, search_upper : array_like, shape (2,)
        Bounds of the search box W.
    true_outlines : list of array_like, each (n, 2)
        Ground-truth object outlines in W, drawn in black.
    trajectory : array_like, shape (T, 2)
        Robot positions; each panel shows those with ``traj_t <= t``.
    traj_t : array_like, shape (T,)
        Non-decreasing times of ``trajectory`` in seconds.
    belief_color : str
        Matplotlib colour of the belief shapes.
    title : str, optional
        Figure title.
    dpi : float
        Resolution in dots per inch (> 0).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = output_path(path, STATIC_SUFFIXES)
    snaps = panels.check_snapshots("snapshots", snapshots)
    lo, hi, truth, traj, traj_t = panels.check_scene(search_lower, search_upper, true_outlines,
                                                     trajectory, traj_t)
    dpi = check.scalar("dpi", dpi, positive=True)

    fig, axes = layers.panel_grid(len(snaps), MAX_COLUMNS, (2.45, 2.75), (0.9, 0.7), dpi)
    image = None
    for snap, ax in zip(snaps, axes.flat, strict=False):
        shown = panels.until(traj, traj_t, snap.t)
        art = panels.draw_localization(ax, lo, hi, snap.eid, snap.belief, snap.alpha,
                                       truth if snap.truth is None else snap.truth, shown,
                                       belief_color)
        ax.set_title(f"t = {snap.t:.2f} s", fontsize=10)
        if snap.eid is not None:
            image = art.image
    if image is not None:
        layers.eid_colorbar(fig, image, axes)
    # One entry per column at most per panel, so a single panel's legend is not cut off.
    layers.legend_below(fig, panels.localization_handles(belief_color), min(3, len(snaps)))
    return save_figure(fig, out, title)


def plot_error_vs_time(path: str | os.PathLike, t: ArrayLike, translation_error: ArrayLike,
                       rotation_error: ArrayLike,
                       thresholds: tuple[float | None, float | None] | None = (0.05, 0.1), *,
                       moves: ArrayLike = (), change_points: ArrayLike = (),
                       title: str | None = None, dpi: float = 110) -> Path:
    """Localization error over time on two stacked axes.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    t : array_like, shape (T,)
        Non-decreasing times in seconds, ``T >= 1``.
    translation_error : array_like, shape (T,)
        Distance between estimated and true translation, in length units, >= 0.
    rotation_error : array_like, shape (T,)
        Rotation error in radians (finite).
    thresholds : (float or None, float or None) or None
        Success thresholds (translation, rotation) drawn as dashed lines;
        None, or a None entry, draws none.  Each given threshold must be > 0.
    moves : array_like, shape (M,)
        Times (s) at which the world moved, drawn as solid vertical lines.
    change_points : array_like, shape (C,)
        Times (s) of the change points the filter declared, dotted vertical lines.
    title : str, optional
        Figure title.
    dpi : float
        Resolution in dots per inch (> 0).

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = output_path(path, STATIC_SUFFIXES)
    time = check.nonempty_times("t", t)
    # A change point is placed at the reading where the new pose starts to explain the
    # data, often within a second of the move: its own colour keeps it visible on top.
    marks = {"world moved": (check.times("moves", moves, label="M"), "-", layers.MOVE_COLOR),
             "change point": (check.times("change_points", change_points, label="C"), ":",
                              layers.CHANGE_COLOR)}
    trans = check.series("translation_error", translation_error, time.size)
    if (trans < 0).any():
        raise ValueError("translation_error: must be >= 0")
    rot = check.series("rotation_error", rotation_error, time.size)
    limits = _thresholds(thresholds)
    dpi = check.scalar("dpi", dpi, positive=True)

    fig = layers.new_figure((5.6, 4.4), dpi)
    ax_t, ax_r = fig.subplots(2, 1, sharex=True)
    for ax, err, limit, label in ((ax_t, trans, limits[0], "translation error"),
                                  (ax_r, rot, limits[1], "rotation error [rad]")):
        ax.plot(time, err, color=layers.LOCALIZE_COLOR, linewidth=1.4, label="error")
        for name, (times, style, color) in marks.items():
            for k, at in enumerate(times):
                ax.axvline(at, color=color, linestyle=style, linewidth=1.6,
                           label=name if k == 0 else None)
        layers.finish_error_axes(ax, label, limit)
    ax_r.set_xlabel("time [s]")
    return save_figure(fig, out, title)


def _thresholds(value: Any) -> tuple[float | None, float | None]:
    if value is None:
        return None, None
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != 2:
        raise ValueError(f"thresholds: must be None or a pair (translation, rotation), "
                         f"got {value!r}")
    names = ("thresholds[0]", "thresholds[1]")
    return tuple(None if v is None else check.scalar(n, v, positive=True)
                 for n, v in zip(names, value, strict=True))


def plot_eid_slices(path: str | os.PathLike, snapshots: Sequence[dict[str, Any]],
                    search_lower: ArrayLike, search_upper: ArrayLike, true_translation: ArrayLike,
                    true_occupancy: ArrayLike, trajectory: ArrayLike, traj_t: ArrayLike, *,
                    title: str | None = None, dpi: float = 110) -> Path:
    """Slices of a 3-D localization's EID with the belief and the truth.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    snapshots : list of dict
        One panel each, with keys ``"t"`` (s), ``"eid"`` (``(nz, ny, nx)`` on
        the search box, >= 0, or None) and ``"particles"`` (``(P, q)`` sampled
        poses, translation first).
    search_lower, search_upper : array_like, shape (3,)
        Bounds of the search box W.
    true_translation : array_like, shape (3,)
        The true translation; the slice is the EID layer containing its height.
    true_occupancy : array_like, shape (mz, my, mx)
        The moved objects' occupancy (0/1) on W, outlined at the slice.
    trajectory : array_like, shape (T, 3)
        Robot positions; each panel shows those with ``traj_t <= t`` in (x, y).
    traj_t : array_like, shape (T,)
        Non-decreasing times of ``trajectory`` in seconds.
    title : str, optional
    dpi : float
        Resolution in dots per inch (> 0).

    Returns
    -------
    pathlib.Path
    """
    out = output_path(path, STATIC_SUFFIXES)
    lo, hi, truth, occ, traj, times = panels.check_slice_scene(
        search_lower, search_upper, true_translation, true_occupancy, trajectory, traj_t)
    snaps = check.frame_list("snapshots", snapshots, "snapshots")
    dpi = check.scalar("dpi", dpi, positive=True)
    fig, axes = layers.panel_grid(len(snaps), MAX_COLUMNS, (2.7, 2.8), (0.8, 0.7), dpi)
    for ax, snap in zip(axes.flat, snaps, strict=False):
        eid = panels.check_slice_eid("eid", snap.get("eid"))
        panels.draw_slice(ax, lo, hi, eid, occ, truth, snap["particles"],
                          panels.until_xy(traj, times, snap["t"]))
        ax.set_title(f"t = {snap['t']:.1f} s, z = {truth[2]:.2f}", fontsize=8)
    layers.legend_below(fig, [layers.line_handle(layers.BELIEF_COLOR,
                                                 "belief samples (translation)",
                                                 linestyle="none", marker="o"),
                              layers.outline_handle(layers.TRUTH_COLOR, "ground truth"),
                              layers.line_handle(layers.LOCALIZE_COLOR, "trajectory")], 3)
    return save_figure(fig, out, title)
