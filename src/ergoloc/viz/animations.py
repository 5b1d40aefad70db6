"""GIF animations of model construction (stage 1) and localization (stage 2).

* :func:`animate_model_building` -- the contact likelihood being learned
  while the robot explores (paper Fig. 3 / Fig. 4b over time, Algorithm 2):
  frame ``i`` shows the likelihood grid at time ``t_i`` and the trajectory
  recorded up to ``t_i``.  A 3-D model is shown by its middle z-layer with
  the x-y projection of the trajectory.
* :func:`animate_localization` -- the belief ``p(theta)`` contracting onto
  the true pose while the robot explores the expected information density
  (paper Fig. 5 over time, Algorithm 3).
* :func:`animate_eid_slices` -- the same for a 3-D localization: the EID's
  slice through the true translation's height, the sampled particles'
  translations, the true translation and objects' outline on that slice
  (as :func:`ergoloc.viz.plot_eid_slices`).

The figure is built once with the first frame's content and its layout is
frozen, so nothing jitters; each later frame redraws only the artists inside
the axes over a saved background (see ``FrameRecorder``).  A
thin progress bar along the bottom edge makes every frame distinct, so the
GIF has exactly one frame per input frame.  Keep animations light: at most
``max_frames`` (default 60) frames at a low resolution (default 72 dpi).

Recommended import::

    from ergoloc.viz import animate_eid_slices, animate_localization, animate_model_building
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ergoloc.grids import cell_centres
from ergoloc.names import MAX_FRAMES
from ergoloc.viz import _checks as check
from ergoloc.viz import _layers as layers
from ergoloc.viz import _panels as panels
from ergoloc.viz._io import GIF_SUFFIXES, output_path, save_gif


def _check_gif_options(fps: float, dpi: float, max_frames: int) -> tuple[float, float, int]:
    return (check.scalar("fps", fps, positive=True), check.scalar("dpi", dpi, positive=True),
            check.integer("max_frames", max_frames, 1, 10_000))


def _model_frames(value: Any, dim: int, max_frames: int) -> list[tuple[float, np.ndarray]]:
    """Validate ``[(t, grid), ...]``: non-decreasing times, one grid shape."""
    value = check.frame_list("frames", value, "(t, likelihood grid) pairs", max_frames)
    labels = "ny, nx" if dim == 2 else "nz, ny, nx"
    out = []
    for i, item in enumerate(value):
        if isinstance(item, np.ndarray | str) or not isinstance(item, Sequence) or len(item) != 2:
            raise ValueError(f"frames[{i}]: must be a pair (t, likelihood grid)")
        out.append((check.scalar(f"frames[{i}][0]", item[0]),
                    check.grid(f"frames[{i}][1]", item[1], dim, labels)))
    if any(b[0] < a[0] for a, b in zip(out, out[1:], strict=False)):
        raise ValueError("frames: times must be non-decreasing")
    if len({g.shape for _, g in out}) > 1:
        raise ValueError("frames: every likelihood grid must have the same shape")
    return out


def _record(fig: Figure, ax: Axes, n_frames: int, show: Callable[[int], None]
            ) -> list[np.ndarray]:
    """RGB frames ``(H, W, 3) uint8`` of ``fig`` after ``show(i)`` for ``i < n_frames``.

    ``show`` changes only artists inside ``ax`` and its title; a progress bar
    at ``(i + 1) / n_frames`` makes every frame distinct.  Clears ``fig``.
    """
    bar = layers.add_progress_bar(fig)
    recorder = layers.FrameRecorder(fig, ax, [bar])
    rgb = []
    for i in range(n_frames):
        show(i)
        bar.set_width((i + 1) / n_frames)
        rgb.append(recorder.grab())
    fig.clear()
    return rgb


def _model_title(t: float, suffix: str) -> str:
    return f"model construction, t = {t:.2f} s{suffix}"


def _localization_title(t: float) -> str:
    return f"localization, t = {t:.2f} s"


def animate_model_building(path: str | os.PathLike, frames: Sequence[tuple[float, ArrayLike]],
                           lower: ArrayLike, upper: ArrayLike, outlines: Sequence[ArrayLike],
                           trajectory: ArrayLike, traj_t: ArrayLike, *, fps: float = 8,
                           vmax: float | None = None, dpi: float = 72,
                           max_frames: int = MAX_FRAMES) -> Path:
    """GIF of the contact likelihood being built during exploration.

    Parameters
    ----------
    path : str or os.PathLike
        Output ``.gif`` file.
    frames : list of (float, array_like)
        ``(t, likelihood)`` pairs in non-decreasing time, at most
        ``max_frames``; every likelihood has the same shape ``(ny, nx)`` for a
        2-D box or ``(nz, ny, nx)`` for a 3-D box (image convention, >= 0).
    lower, upper : array_like, shape (2,) or (3,)
        Box bounds; their length selects 2-D or 3-D.
    outlines : list of array_like, each (n, 2)
        Object outlines in x-y (for 3-D, cross-sections at the middle layer).
    trajectory : array_like, shape (T, v)
        Visited sensing points; frame ``i`` shows those with ``traj_t <= t_i``.
    traj_t : array_like, shape (T,)
        Non-decreasing times of ``trajectory`` in seconds.
    fps : float
        Frames per second (> 0); GIF rounds durations to 10 ms.
    vmax : float, optional
        Upper colour limit (> 0); default the largest value over all frames.
    dpi : float
        Resolution in dots per inch (> 0); the figure is 4.6 x 4.2 inches.
    max_frames : int
        Largest number of frames accepted.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = output_path(path, GIF_SUFFIXES)
    fps, dpi, max_frames = _check_gif_options(fps, dpi, max_frames)
    dim = check.as_float("lower", lower).size
    if dim not in (2, 3):
        raise ValueError(f"lower: must have shape (2,) or (3,), got {np.shape(lower)}")
    lo, hi = check.box(lower, upper, dim)
    seq = _model_frames(frames, dim, max_frames)
    outs = check.outline_list("outlines", outlines)
    traj, traj_t = check.timed_path(trajectory, traj_t, dim)
    top = panels.colour_limit(vmax, [g for _, g in seq])
    if dim == 3:
        layer = seq[0][1].shape[0] // 2
        z_mid = cell_centres(lo[2], hi[2], seq[0][1].shape[0])[layer]
        seq = [(t, g[layer]) for t, g in seq]
        suffix = f", layer z = {z_mid:.2f}"
    else:
        suffix = ""
    flat = traj[:, :2]

    fig = layers.new_figure((4.6, 4.2), dpi)
    ax = fig.add_subplot()
    t0, grid0 = seq[0]
    image, line, head = panels.draw_model(ax, lo, hi, grid0, top, outs,
                                          panels.until(flat, traj_t, t0), None)
    layers.likelihood_colorbar(fig, image, ax, shrink=0.8)
    title = ax.set_title(_model_title(t0, suffix))

    def show(i: int) -> None:
        t, grid = seq[i]
        image.set_data(grid)
        layers.set_path(line, head, panels.until(flat, traj_t, t))
        title.set_text(_model_title(t, suffix))

    return save_gif(_record(fig, ax, len(seq), show), out, fps)


def animate_localization(path: str | os.PathLike, frames: Sequence[dict[str, Any]],
                         search_lower: ArrayLike, search_upper: ArrayLike,
                         true_outlines: Sequence[ArrayLike], trajectory: ArrayLike,
                         traj_t: ArrayLike, *, belief_color: str = layers.BELIEF_COLOR,
                         fps: float = 8, dpi: float = 72, max_frames: int = MAX_FRAMES) -> Path:
    """GIF of the belief during localization.

    Parameters
    ----------
    path : str or os.PathLike
        Output ``.gif`` file.
    frames : list of dict
        Snapshots as in :func:`ergoloc.viz.plot_localization_snapshots`
        (keys ``t``, ``belief_outlines`` and optional ``eid``,
        ``belief_alpha``, ``true_outlines``), non-decreasing in ``t``, at most
        ``max_frames``.
    search_lower, search_upper : array_like, shape (2,)
        Bounds of the search box W.
    true_outlines : list of array_like, each (n, 2)
        Ground-truth object outlines in W.
    trajectory : array_like, shape (T, 2)
        Robot positions; frame ``i`` shows those with ``traj_t <= t_i``.
    traj_t : array_like, shape (T,)
        Non-decreasing times of ``trajectory`` in seconds.
    belief_color : str
        Matplotlib colour of the belief shapes.
    fps : float
        Frames per second (> 0); GIF rounds durations to 10 ms.
    dpi : float
        Resolution in dots per inch (> 0); the figure is 4.6 x 4.2 inches.
    max_frames : int
        Largest number of frames accepted.

    Returns
    -------
    pathlib.Path
        The written file.
    """
    out = output_path(path, GIF_SUFFIXES)
    fps, dpi, max_frames = _check_gif_options(fps, dpi, max_frames)
    snaps = panels.check_snapshots("frames", frames, max_frames)
    lo, hi, truth, traj, traj_t = panels.check_scene(search_lower, search_upper, true_outlines,
                                                     trajectory, traj_t)

    fig = layers.new_figure((4.6, 4.2), dpi)
    ax = fig.add_subplot()
    first = snaps[0]
    art = panels.draw_localization(ax, lo, hi, first.eid, first.belief, first.alpha,
                                   truth if first.truth is None else first.truth,
                                   panels.until(traj, traj_t, first.t), belief_color)
    if any(s.eid is not None for s in snaps):
        layers.eid_colorbar(fig, art.image, ax, shrink=0.8)
    title = ax.set_title(_localization_title(first.t))

    def show(i: int) -> None:
        snap = snaps[i]
        layers.set_eid(art.image, snap.eid)
        polys, face, edge = layers.belief_style(snap.belief, snap.alpha, belief_color)
        art.belief.set_verts(polys)
        art.belief.set_facecolor(face)
        art.belief.set_edgecolor(edge)
        layers.set_path(art.path, art.head, panels.until(traj, traj_t, snap.t))
        if snap.truth is not None:
            art.truth.set_verts(snap.truth)
        title.set_text(_localization_title(snap.t))

    return save_gif(_record(fig, ax, len(snaps), show), out, fps)


def animate_eid_slices(path: str | os.PathLike, frames: Sequence[dict[str, Any]],
                       search_lower: ArrayLike, search_upper: ArrayLike,
                       true_translation: ArrayLike, true_occupancy: ArrayLike,
                       trajectory: ArrayLike, traj_t: ArrayLike, *, fps: float = 8,
                       dpi: float = 72, max_frames: int = MAX_FRAMES) -> Path:
    """GIF of a 3-D localization: one panel of :func:`ergoloc.viz.plot_eid_slices` per frame.

    Parameters
    ----------
    path : str or os.PathLike
        Output ``.gif`` file.
    frames : list of dict
        Keys ``t``, ``eid`` (``(nz, ny, nx)`` or None) and ``particles``
        (``(P, q)``, translation first), non-decreasing in ``t``, at most
        ``max_frames``.
    search_lower, search_upper, true_translation, true_occupancy, trajectory, traj_t
        As in :func:`ergoloc.viz.plot_eid_slices`.
    fps, dpi, max_frames
        As in :func:`animate_localization`.

    Returns
    -------
    pathlib.Path
    """
    out = output_path(path, GIF_SUFFIXES)
    fps, dpi, max_frames = _check_gif_options(fps, dpi, max_frames)
    snaps = check.frame_list("frames", frames, "dicts", max_frames)
    lo, hi, truth, occ, traj, times = panels.check_slice_scene(
        search_lower, search_upper, true_translation, true_occupancy, trajectory, traj_t)
    eids = [panels.check_slice_eid(f"frames[{i}].eid", f.get("eid")) for i, f in enumerate(snaps)]

    fig = layers.new_figure((4.6, 4.2), dpi)
    ax = fig.add_subplot()
    upto = panels.until_xy(traj, times, snaps[0]["t"])
    image, dots, line = panels.draw_slice(ax, lo, hi, eids[0], occ, truth, snaps[0]["particles"],
                                          upto, animated=True)
    head = layers.draw_head(ax, upto, layers.LOCALIZE_COLOR)
    title = ax.set_title(_localization_title(snaps[0]["t"]))

    def show(i: int) -> None:
        layers.set_eid(image, layers.eid_slice(eids[i], lo, hi, truth[2]))
        part = np.asarray(snaps[i]["particles"], dtype=float)
        dots.set_data(part[:, 0], part[:, 1])
        layers.set_path(line, head, panels.until_xy(traj, times, snaps[i]["t"]))
        title.set_text(_localization_title(snaps[i]["t"]))

    return save_gif(_record(fig, ax, len(snaps), show), out, fps)
