"""Drawing primitives and the shared style of every figure.

Gridded fields follow the image convention of :mod:`ergoloc.grids`: axis 0
runs along y and the last axis along x, so a field is drawn with
``imshow(origin="lower", extent=(x0, x1, y0, y1))``.  Figures are plain
:class:`matplotlib.figure.Figure` objects on an Agg canvas; no pyplot state is
touched.

Colours follow the paper: objects outlined in purple over a dark contact
likelihood with the exploration trajectory in red (Fig. 3); during
localization the belief is drawn as transparent green shapes, the ground
truth in black and the trajectory in blue (Fig. 5).

Recommended import::

    from ergoloc.viz import _layers as layers
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.colors import Colormap, ListedColormap, Normalize, PowerNorm, to_rgba
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from ergoloc.grids import cell_centres

LIKELIHOOD_CMAP = "Greys"
# The light 70 % of YlOrBr, so black and green stay readable on the densest regions.
EID_CMAP = ListedColormap(colormaps["YlOrBr"](np.linspace(0.0, 0.7, 256)), name="eid")
OBJECT_COLOR = "#8e44ad"
TRUTH_COLOR = "black"
EXPLORE_COLOR = "#d62728"
LOCALIZE_COLOR = "#1f4fd1"
CONTACT_COLOR = "#ff8c00"
BELIEF_COLOR = "#2ca02c"
MOVE_COLOR = "#b8860b"
CHANGE_COLOR = "#17becf"
PROGRESS_COLOR = "0.35"
LIKELIHOOD_LABEL = "p(y = 1 | s)"
# The EID is divided by the 99th percentile of its nonzero cells and coloured by the square
# root (saturating above 1), so that a sharp peak does not wash out the rest of the density.
EID_PERCENTILE = 99.0
EID_GAMMA = 0.5
EID_LABEL = "EID / 99th pct. of nonzero cells (sqrt scale)"


def new_figure(figsize: tuple[float, float], dpi: float) -> Figure:
    """A constrained-layout figure attached to its own Agg canvas."""
    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def panel_grid(n: int, max_columns: int, panel_size: tuple[float, float],
               margin: tuple[float, float], dpi: float) -> tuple[Figure, np.ndarray]:
    """A figure with ``n >= 1`` panels in balanced rows of at most ``max_columns``.

    The figure is ``panel_size * (ncols, nrows) + margin`` inches.  Returns it
    and the ``(nrows, ncols)`` array of axes; the axes after the first ``n``
    (row-major) are hidden.
    """
    nrows = math.ceil(n / max_columns)
    ncols = math.ceil(n / nrows)
    fig = new_figure((panel_size[0] * ncols + margin[0], panel_size[1] * nrows + margin[1]), dpi)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes


class FrameRecorder:
    """Fast rendering of animation frames in which only the data of one axes change.

    On construction the figure is drawn in full (fixing the constrained layout,
    which is then frozen) and again without the changing artists: everything
    inside ``ax`` (images, collections, lines, patches, spines), its title and
    ``extra`` figure-level artists.  That background is kept; :meth:`grab`
    restores it and draws only the changing artists in z-order, which avoids
    re-rendering ticks, labels and colour bars for every frame.
    """

    def __init__(self, fig: Figure, ax: Axes, extra: Sequence = ()):
        self._fig = fig
        fig.canvas.draw()
        fig.set_layout_engine("none")
        changing = [*ax.images, *ax.collections, *ax.lines, *ax.patches,
                    *ax.spines.values(), ax.title, *extra]
        self._changing = sorted(changing, key=lambda artist: artist.get_zorder())
        for artist in self._changing:
            artist.set_animated(True)
        fig.canvas.draw()
        self._background = fig.canvas.copy_from_bbox(fig.bbox)

    def grab(self) -> np.ndarray:
        """The current frame as ``(H, W, 3) uint8``."""
        canvas = self._fig.canvas
        canvas.restore_region(self._background)
        for artist in self._changing:
            self._fig.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def box_axes(ax: Axes, lower: np.ndarray, upper: np.ndarray) -> None:
    """Limit ``ax`` to the box, equal aspect, labelled x and y."""
    ax.set_xlim(lower[0], upper[0])
    ax.set_ylim(lower[1], upper[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")


def resolve_vmax(vmax: float | None, grids: Sequence[np.ndarray]) -> float:
    """Upper colour limit: ``vmax`` if given, else the largest value (1 if all are 0)."""
    if vmax is not None:
        return vmax
    top = max((float(g.max()) for g in grids), default=0.0)
    return top if top > 0 else 1.0


def scaled_to_percentile(values: np.ndarray, q: float) -> np.ndarray:
    """``values`` divided by the ``q``-th percentile of its positive entries.

    Entries above that percentile become > 1.  Zeros if no entry is positive.
    """
    positive = values[values > 0]
    if positive.size == 0:
        return np.zeros_like(values)
    return values / float(np.percentile(positive, q))


def _image(ax: Axes, values: np.ndarray, lower: np.ndarray, upper: np.ndarray,
           cmap: str | Colormap, norm: Normalize) -> AxesImage:
    return ax.imshow(values, origin="lower", extent=(lower[0], upper[0], lower[1], upper[1]),
                     cmap=cmap, norm=norm, interpolation="nearest", aspect="equal")


def draw_field(ax: Axes, values: np.ndarray, lower: np.ndarray, upper: np.ndarray,
               cmap: str | Colormap, vmax: float) -> AxesImage:
    """Image of a ``(ny, nx)`` field over the box with linear colour range ``[0, vmax]``."""
    return _image(ax, values, lower, upper, cmap, Normalize(vmin=0.0, vmax=vmax))


def draw_eid(ax: Axes, eid: np.ndarray | None, lower: np.ndarray, upper: np.ndarray
             ) -> AxesImage:
    """Image of an EID ``(ny, nx)`` over the box, see :func:`set_eid`.

    The image exists even when ``eid`` is None (then hidden) so that an
    animation can show it in later frames.
    """
    image = _image(ax, np.zeros((1, 1)), lower, upper, EID_CMAP,
                   PowerNorm(EID_GAMMA, vmin=0.0, vmax=1.0))
    set_eid(image, eid)
    return image


def set_eid(image: AxesImage, eid: np.ndarray | None) -> None:
    """Show ``eid (ny, nx)`` divided by the 99th percentile of its nonzero cells.

    The colour is ``min(scaled, 1) ** EID_GAMMA`` (cells above the percentile
    saturate; colour bars show that with ``extend="max"``).  Hides the image
    when ``eid`` is None.
    """
    if eid is not None:
        image.set_data(scaled_to_percentile(eid, EID_PERCENTILE))
    image.set_visible(eid is not None)


def draw_outlines(ax: Axes, outlines: Sequence[np.ndarray], color: str,
                  linewidth: float = 1.6) -> PolyCollection:
    """Closed, unfilled outlines."""
    coll = PolyCollection(list(outlines), closed=True, facecolors="none", edgecolors=color,
                          linewidths=linewidth, zorder=3)
    ax.add_collection(coll, autolim=False)
    return coll


def belief_style(belief: Sequence[Sequence[np.ndarray]], alpha: np.ndarray, color: str
                 ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Polygons, face and edge RGBA colours for belief samples.

    Particle ``p`` contributes its outlines with face opacity ``alpha[p]``;
    the edges are drawn at twice that opacity (capped at 1).
    """
    polys = [poly for particle in belief for poly in particle]
    per_poly = np.repeat(alpha, [len(particle) for particle in belief])
    face = np.tile(np.asarray(to_rgba(color)), (per_poly.size, 1))
    edge = face.copy()
    face[:, 3] = per_poly
    edge[:, 3] = np.minimum(1.0, 2.0 * per_poly)
    return polys, face, edge


def draw_belief(ax: Axes, belief: Sequence[Sequence[np.ndarray]], alpha: np.ndarray,
                color: str) -> PolyCollection:
    """Transparent filled shapes, one set of outlines per sampled particle."""
    polys, face, edge = belief_style(belief, alpha, color)
    coll = PolyCollection(polys, closed=True, facecolors=face, edgecolors=edge,
                          linewidths=0.6, zorder=2)
    ax.add_collection(coll, autolim=False)
    return coll


def draw_path(ax: Axes, path: np.ndarray, color: str, linewidth: float = 1.2) -> Line2D:
    """A trajectory ``(T, 2)`` as a line."""
    (line,) = ax.plot(path[:, 0], path[:, 1], color=color, linewidth=linewidth, zorder=4)
    return line


def draw_head(ax: Axes, path: np.ndarray, color: str) -> Line2D:
    """A dot at the last point of ``path`` (the robot now); empty if ``path`` is empty."""
    (dot,) = ax.plot(path[-1:, 0], path[-1:, 1], "o", color=color, markersize=5,
                     markeredgecolor="white", markeredgewidth=0.8, zorder=6)
    return dot


def set_path(line: Line2D, head: Line2D, path: np.ndarray) -> None:
    """Show ``path (T, 2)`` on a line from :func:`draw_path` and a dot from :func:`draw_head`."""
    line.set_data(path[:, 0], path[:, 1])
    head.set_data(path[-1:, 0], path[-1:, 1])


def draw_contacts(ax: Axes, contacts: np.ndarray) -> Line2D:
    """Contact points as crosses."""
    (marks,) = ax.plot(contacts[:, 0], contacts[:, 1], "x", color=CONTACT_COLOR, markersize=4,
                       markeredgewidth=1.2, zorder=5)
    return marks


def finish_error_axes(ax: Axes, ylabel: str, threshold: float | None) -> None:
    """Dashed success ``threshold`` (if given), y label, light grid and legend of an error plot."""
    if threshold is not None:
        ax.axhline(threshold, color="0.3", linestyle="--", linewidth=1.0,
                   label=f"threshold {threshold:g}")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)


def add_progress_bar(fig: Figure) -> Rectangle:
    """A thin bar along the bottom edge of ``fig``; set its width to the progress in [0, 1]."""
    bar = Rectangle((0.0, 0.0), 0.0, 0.012, transform=fig.transFigure, color=PROGRESS_COLOR,
                    zorder=10)
    fig.add_artist(bar)
    return bar


def likelihood_colorbar(fig: Figure, image: AxesImage, ax: Axes | np.ndarray,
                        shrink: float = 0.85) -> None:
    """Colour bar of a likelihood image from :func:`draw_field` beside ``ax``."""
    fig.colorbar(image, ax=ax, label=LIKELIHOOD_LABEL, shrink=shrink)


def eid_colorbar(fig: Figure, image: AxesImage, ax: Axes | np.ndarray, shrink: float = 0.85
                 ) -> None:
    """Colour bar of an EID image from :func:`draw_eid` beside ``ax``, saturating above 1."""
    fig.colorbar(image, ax=ax, label=EID_LABEL, shrink=shrink, extend="max")


def legend_below(fig: Figure, handles: Sequence, ncols: int, **kwargs) -> None:
    """A frameless figure legend under the panels, ``ncols`` entries per row."""
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols, frameon=False, **kwargs)


def line_handle(color: str, label: str, **kwargs) -> Line2D:
    """A legend entry for a line or marker."""
    return Line2D([], [], color=color, label=label, **kwargs)


def outline_handle(color: str, label: str) -> Patch:
    """A legend entry for an unfilled outline."""
    return Patch(facecolor="none", edgecolor=color, linewidth=1.6, label=label)


def belief_handle(color: str, label: str = "belief samples") -> Patch:
    """A legend entry for transparent belief shapes."""
    return Patch(facecolor=to_rgba(color, 0.35), edgecolor=color, label=label)


def occupancy_contour(ax: Axes, occ: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                      z: float, color: str = OBJECT_COLOR) -> None:
    """Outline the 0.5 level of the occupancy layer nearest to height ``z``."""
    mz = occ.shape[0]
    idx = min(mz - 1, int(np.floor((z - lower[2]) / (upper[2] - lower[2]) * mz)))
    layer = occ[idx]
    if min(layer.shape) >= 2 and layer.min() < 0.5 < layer.max():
        xs = cell_centres(lower[0], upper[0], layer.shape[1])
        ys = cell_centres(lower[1], upper[1], layer.shape[0])
        ax.contour(xs, ys, layer, levels=[0.5], colors=color, linewidths=1.4)


def eid_slice(eid: np.ndarray | None, lower: np.ndarray, upper: np.ndarray, z: float
              ) -> np.ndarray | None:
    """The layer ``(ny, nx)`` of a 3-D EID ``(nz, ny, nx)`` containing height ``z``, divided
    by the 99th percentile of its positive cells (None for None)."""
    if eid is None:
        return None
    layer = min(eid.shape[0] - 1, max(0, int((z - lower[2]) / (upper[2] - lower[2])
                                             * eid.shape[0])))
    return scaled_to_percentile(eid[layer], 99.0)


def draw_points(ax: Axes, points: np.ndarray, color: str) -> Line2D:
    """Translations ``(P, >= 2)`` as dots in (x, y)."""
    (dots,) = ax.plot(points[:, 0], points[:, 1], "o", color=color, markersize=3, alpha=0.6,
                      zorder=5)
    return dots
