"""A gallery of localization results on many layouts.

:func:`plot_layout_gallery` draws one small panel per run: the true objects
in the search space W (black), the objects placed at the final estimate
(dashed, green for a successful run and red otherwise) and the run's label.
It shows at a glance which layouts failed and how (a wrong pose that keeps
the layout's shape is a search or symmetry failure; a distorted fit points
to the model).

Recommended import::

    from ergoloc.viz import plot_layout_gallery
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from numpy.typing import ArrayLike

from ergoloc.viz import _checks as check
from ergoloc.viz import _layers as layers
from ergoloc.viz._io import STATIC_SUFFIXES, output_path, save_figure

MAX_COLUMNS = 10
SUCCESS_COLOR = "#2ca02c"
FAILURE_COLOR = "#d62728"


def plot_layout_gallery(path: str | os.PathLike, panels: Sequence[dict[str, Any]],
                        search_lower: ArrayLike, search_upper: ArrayLike, *,
                        title: str | None = None, dpi: float = 80) -> Path:
    """One panel per run: truth against the final estimate.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; ``.png``, ``.pdf`` or ``.svg``.
    panels : list of dict
        Each with ``"label"`` (str), ``"true_outlines"`` and
        ``"estimate_outlines"`` (lists of ``(n, 2)`` arrays in W) and
        ``"success"`` (bool).
    search_lower, search_upper : array_like, shape (2,)
        Bounds of W.
    title : str, optional
    dpi : float

    Returns
    -------
    pathlib.Path
    """
    out = output_path(path, STATIC_SUFFIXES)
    items = check.frame_list("panels", panels, "panel")
    lo, hi = check.box(search_lower, search_upper, 2, ("search_lower", "search_upper"))
    dpi = check.scalar("dpi", dpi, positive=True)
    checked = []
    for i, panel in enumerate(items):
        rec = check.record(f"panels[{i}]", panel,
                           {"label", "true_outlines", "estimate_outlines", "success"}, set())
        checked.append((str(rec["label"]),
                        check.outline_list(f"panels[{i}].true_outlines", rec["true_outlines"]),
                        check.outline_list(f"panels[{i}].estimate_outlines",
                                           rec["estimate_outlines"]),
                        bool(rec["success"])))
    fig, axes = layers.panel_grid(len(checked), MAX_COLUMNS, (1.5, 1.6), (0.3, 0.6), dpi)
    for (label, truth, estimate, ok), ax in zip(checked, axes.flat, strict=False):
        layers.box_axes(ax, lo, hi)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_xticks([])
        ax.set_yticks([])
        layers.draw_outlines(ax, truth, layers.TRUTH_COLOR, linewidth=1.0)
        coll = layers.draw_outlines(ax, estimate, SUCCESS_COLOR if ok else FAILURE_COLOR,
                                    linewidth=1.0)
        coll.set_linestyle("--")
        ax.set_title(label, fontsize=7, color="black" if ok else FAILURE_COLOR)
    layers.legend_below(fig, [layers.line_handle(layers.TRUTH_COLOR, "truth"),
                              layers.line_handle(SUCCESS_COLOR, "estimate (success)",
                                                 linestyle="--"),
                              layers.line_handle(FAILURE_COLOR, "estimate (failure)",
                                                 linestyle="--")], 3, fontsize=8)
    return save_figure(fig, out, title)
