"""Figures and animations in the style of the paper (Figs. 3 to 6).

Every function takes plain arrays (gridded fields in the image convention of
:mod:`ergoloc.grids`, points as ``(N, v)``, outlines as lists of ``(n, 2)``
arrays already transformed by the caller) and an output path, writes the file
atomically and returns the path.  Rendering uses matplotlib figures on an Agg
canvas directly (no pyplot state) and Pillow for GIFs.

Recommended import::

    from ergoloc.viz import plot_likelihood_map, animate_localization
"""

from ergoloc.viz.animations import (
    animate_eid_slices,
    animate_localization,
    animate_model_building,
)
from ergoloc.viz.comparison import plot_comparison_fig6, plot_median_error_bands
from ergoloc.viz.gallery import plot_layout_gallery
from ergoloc.viz.localization_plots import (
    plot_eid_slices,
    plot_error_vs_time,
    plot_localization_snapshots,
)
from ergoloc.viz.model_maps import plot_likelihood_map, plot_likelihood_slices

__all__ = [
    "animate_eid_slices",
    "animate_localization",
    "animate_model_building",
    "plot_comparison_fig6",
    "plot_eid_slices",
    "plot_error_vs_time",
    "plot_layout_gallery",
    "plot_likelihood_map",
    "plot_likelihood_slices",
    "plot_localization_snapshots",
    "plot_median_error_bands",
]
