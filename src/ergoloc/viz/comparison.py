"""Figures comparing controllers (paper Sec. VII-C, Fig. 6).

* :func:`plot_comparison_fig6` -- the layout of paper Fig. 6: one column per
  controller (e.g. ergodic control versus expected entropy reduction), model
  construction on top (contact likelihood, objects, trajectory, contacts) and
  localization with that model below (EID, belief shapes in cyan, ground
  truth, trajectory), for one seed.
* :func:`plot_median_error_bands` -- over many trials, the median error
  versus time with the interquartile range (25th to 75th percentile) as a
  band, one colour per controller, one panel per metric (e.g. translation and
  rotation error), success thresholds dashed.

Files are written atomically; the format follows the suffix (``.png``,
``.pdf`` or ``.svg``).

Recommended import::

    from ergoloc.viz import plot_comparison_fig6, plot_median_error_bands
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from numpy.typing import ArrayLike

from ergoloc.viz import _checks as check
from ergoloc.viz import _layers as layers
from ergoloc.viz import _panels as panels
from ergoloc.viz._io import STATIC_SUFFIXES, output_path, save_figure

FIG6_BELIEF_COLOR = "#00a6c8"
MODEL_REQUIRED = {"likelihood", "trajectory", "outlines"}
MODEL_OPTIONAL = {"contacts"}
LOCALIZATION_REQUIRED = {"belief_outlines", "true_outlines", "trajectory"}
LOCALIZATION_OPTIONAL = {"eid", "belief_alpha"}


def _check_model_panel(name: str, value: Any) -> dict[str, Any]:
    rec = check.record(name, value, MODEL_REQUIRED, MODEL_OPTIONAL)
    contacts = rec.get("contacts")
    return {
        "likelihood": check.grid(f"{name}['likelihood']", rec["likelihood"], 2, "ny, nx"),
        "trajectory": check.points(f"{name}['trajectory']", rec["trajectory"], 2, "T"),
        "outlines": check.outline_list(f"{name}['outlines']", rec["outlines"]),
        "contacts": None if contacts is None else check.points(f"{name}['contacts']", contacts,
                                                               2, "K"),
    }


def _check_localization_panel(name: str, value: Any) -> dict[str, Any]:
    rec = check.record(name, value, LOCALIZATION_REQUIRED, LOCALIZATION_OPTIONAL)
    eid = rec.get("eid")
    belief = check.belief(f"{name}['belief_outlines']", rec["belief_outlines"])
    return {
        "eid": None if eid is None else check.grid(f"{name}['eid']", eid, 2, "ny, nx"),
        "belief": belief,
        "alpha": check.alphas(f"{name}['belief_alpha']", rec.get("belief_alpha"), len(belief)),
        "truth": check.outline_list(f"{name}['true_outlines']", rec["true_outlines"]),
        "trajectory": check.points(f"{name}['trajectory']", rec["trajectory"], 2, "T"),
    }


def _controller_panels(name: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping) or not value:
        raise ValueError(f"{name}: must be a non-empty dict controller name -> panel dict")
    bad = [k for k in value if not isinstance(k, str)]
    if bad:
        raise ValueError(f"{name}: controller names must be str, got {bad[0]!r}")
    return value


def plot_comparison_fig6(path: str | os.PathLike, model_panels: Mapping[str, dict[str, Any]],
                         localization_panels: Mapping[str, dict[str, Any]], lower: ArrayLike,
                         upper: ArrayLike, search_lower: ArrayLike, search_upper: ArrayLike, *,
                         belief_color: str = FIG6_BELIEF_COLOR, vmax: float | None = None,
                         title: str | None = None, dpi: float = 110) -> Path:
    """Controllers side by side: model construction (top) and localization (bottom).

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    model_panels : dict str -> dict
        Per controller (one column each, in dict order), stage 1 results:
        ``"likelihood"`` ``(ny, nx)`` on the box ``[lower, upper]`` (>= 0),
        ``"trajectory"`` ``(T, 2)``, ``"outlines"`` list of ``(n, 2)`` and
        optional ``"contacts"`` ``(K, 2)`` or None.
    localization_panels : dict str -> dict
        The same controllers, stage 2 results: ``"belief_outlines"`` (list per
        sampled particle of lists of ``(n, 2)``), ``"true_outlines"`` list of
        ``(n, 2)``, ``"trajectory"`` ``(T, 2)``, optional ``"eid"``
        ``(ny, nx)`` on the search box or None, optional ``"belief_alpha"``
        (number or ``(P,)`` in ``[0, 1]``).
    lower, upper : array_like, shape (2,)
        Box of the model construction stage.
    search_lower, search_upper : array_like, shape (2,)
        Search box W of the localization stage.
    belief_color : str
        Colour of the belief shapes (cyan like the paper).
    vmax : float, optional
        Upper colour limit of the likelihood (> 0), shared by the top row;
        default the largest value over all controllers.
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
    models = _controller_panels("model_panels", model_panels)
    locs = _controller_panels("localization_panels", localization_panels)
    if list(models) != list(locs):
        raise ValueError(f"localization_panels: must have the same controllers in the same "
                         f"order as model_panels, got {list(locs)} and {list(models)}")
    lo, hi = check.box(lower, upper, 2)
    slo, shi = check.box(search_lower, search_upper, 2, ("search_lower", "search_upper"))
    top_rows = {k: _check_model_panel(f"model_panels[{k!r}]", v) for k, v in models.items()}
    bottom = {k: _check_localization_panel(f"localization_panels[{k!r}]", v)
              for k, v in locs.items()}
    top = panels.colour_limit(vmax, [p["likelihood"] for p in top_rows.values()])
    dpi = check.scalar("dpi", dpi, positive=True)

    n = len(top_rows)
    fig = layers.new_figure((3.0 * n + 1.1, 6.6), dpi)
    axes = fig.subplots(2, n, squeeze=False)
    with_contacts = False
    eid_image = None
    for j, name in enumerate(top_rows):
        m = top_rows[name]
        image, _, _ = panels.draw_model(axes[0, j], lo, hi, m["likelihood"], top, m["outlines"],
                                        m["trajectory"], m["contacts"])
        with_contacts |= m["contacts"] is not None
        axes[0, j].set_title(f"({chr(97 + j)}) {name}: model", fontsize=10)
        b = bottom[name]
        art = panels.draw_localization(axes[1, j], slo, shi, b["eid"], b["belief"], b["alpha"],
                                       b["truth"], b["trajectory"], belief_color)
        if b["eid"] is not None:
            eid_image = art.image
        axes[1, j].set_title(f"({chr(97 + n + j)}) {name}: localization", fontsize=10)
    layers.likelihood_colorbar(fig, image, axes[0, :])
    if eid_image is not None:
        layers.eid_colorbar(fig, eid_image, axes[1, :])
    handles = (panels.model_handles(with_contacts, "trajectory (model)")
               + panels.localization_handles(belief_color, "trajectory (localization)"))
    layers.legend_below(fig, handles, 3, fontsize=8)
    return save_figure(fig, out, title)


def median_and_quartiles(errors: np.ndarray) -> np.ndarray:
    """Per-time 25th, 50th and 75th percentiles of ``(n_trials, T)`` errors, shape ``(3, T)``."""
    return np.percentile(errors, [25.0, 50.0, 75.0], axis=0)


def _check_metrics(value: Any, n_times: int) -> dict[str, dict[str, np.ndarray]]:
    if not isinstance(value, Mapping) or not value:
        raise ValueError("metrics: must be a non-empty dict label -> dict controller -> "
                         "(n_trials, T) array")
    out = {}
    for label, per_controller in value.items():
        name = f"metrics[{label!r}]"
        if not isinstance(label, str):
            raise ValueError(f"metrics: labels must be str, got {label!r}")
        if not isinstance(per_controller, Mapping) or not per_controller:
            raise ValueError(f"{name}: must be a non-empty dict controller -> (n_trials, T) array")
        out[label] = {}
        for ctrl, errs in per_controller.items():
            if not isinstance(ctrl, str):
                raise ValueError(f"{name}: controller names must be str, got {ctrl!r}")
            arr = check.as_float(f"{name}[{ctrl!r}]", errs)
            if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] != n_times:
                raise ValueError(f"{name}[{ctrl!r}]: must have shape (n_trials, T) = "
                                 f"(>= 1, {n_times}), got {arr.shape}")
            out[label][ctrl] = check.finite(f"{name}[{ctrl!r}]", arr)
    return out


def plot_median_error_bands(path: str | os.PathLike, t: ArrayLike,
                            metrics: Mapping[str, Mapping[str, ArrayLike]],
                            thresholds: Mapping[str, float] | None = None, *,
                            title: str | None = None, dpi: float = 110) -> Path:
    """Median error over time with interquartile bands, per controller and metric.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    t : array_like, shape (T,)
        Non-decreasing times in seconds, ``T >= 1``.
    metrics : dict str -> dict str -> array_like (n_trials, T)
        One stacked panel per metric, labelled by its key (used as y label,
        e.g. ``"translation error"``, ``"rotation error [rad]"``); inside, the
        finite errors of every trial of each controller.  A controller keeps
        its colour across panels.
    thresholds : dict str -> float, optional
        Dashed success threshold (> 0) per metric label.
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
    data = _check_metrics(metrics, time.size)
    limits = {} if thresholds is None else dict(thresholds)
    for label in limits:
        if label not in data:
            raise ValueError(f"thresholds: unknown metric {label!r}; metrics are {list(data)}")
        limits[label] = check.scalar(f"thresholds[{label!r}]", limits[label], positive=True)
    dpi = check.scalar("dpi", dpi, positive=True)

    controllers = list(dict.fromkeys(c for per in data.values() for c in per))
    palette = colormaps["tab10"]
    colour = {c: palette(i % palette.N) for i, c in enumerate(controllers)}
    fig = layers.new_figure((6.0, 2.3 * len(data) + 0.6), dpi)
    axes = fig.subplots(len(data), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (label, per) in zip(axes, data.items(), strict=True):
        for ctrl, errs in per.items():
            q25, q50, q75 = median_and_quartiles(errs)
            ax.fill_between(time, q25, q75, color=colour[ctrl], alpha=0.25, linewidth=0)
            ax.plot(time, q50, color=colour[ctrl], linewidth=1.6,
                    label=f"{ctrl} (n = {errs.shape[0]})")
        layers.finish_error_axes(ax, label, limits.get(label))
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title if title is not None else "median and interquartile range over trials",
                 fontsize=10)
    return save_figure(fig, out)
