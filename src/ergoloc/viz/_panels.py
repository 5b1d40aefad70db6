"""The two kinds of panel every figure is made of, and their input records.

*Model panel* (stage 1, paper Fig. 3 and Fig. 6 a-b): the contact likelihood
``p(y = 1 | s)`` as a dark field, the objects outlined in purple, the
exploration trajectory in red and the contact points.

*Localization panel* (stage 2, paper Fig. 5 and Fig. 6 c-d): the expected
information density (EID, paper Eq. 5) in the background, divided by the 99th
percentile of its nonzero cells on a square-root colour scale that saturates
above 1 (so a sharp peak leaves the rest visible), the belief ``p(theta)`` as
transparent transformed objects (one set of outlines per sampled particle),
the true objects in black and the trajectory in blue.

Recommended import::

    from ergoloc.viz import _panels as panels
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D

from ergoloc.viz import _checks as check
from ergoloc.viz import _layers as layers

SNAPSHOT_REQUIRED = {"t", "belief_outlines"}
SNAPSHOT_OPTIONAL = {"eid", "belief_alpha", "true_outlines"}


@dataclass(frozen=True)
class Snapshot:
    """A validated localization state at time ``t``.

    Attributes
    ----------
    t : float
        Time in seconds.
    eid : ndarray, shape (ny, nx), or None
        Expected information density on the search box (image convention).
    belief : list of list of ndarray, each (n, 2)
        Outlines of the objects transformed by each sampled particle.
    alpha : ndarray, shape (P,)
        Opacity of each particle's shapes.
    truth : list of ndarray, each (n, 2), or None
        The true outlines at ``t`` when they differ from the figure's (a world
        that moved).
    """

    t: float
    eid: np.ndarray | None
    belief: list[list[np.ndarray]]
    alpha: np.ndarray
    truth: list[np.ndarray] | None = None


@dataclass(frozen=True)
class LocalizationArtists:
    """Artists of a localization panel that an animation updates."""

    image: AxesImage
    belief: PolyCollection
    path: Line2D
    head: Line2D
    truth: PolyCollection


def check_snapshot(name: str, value: Any) -> Snapshot:
    """Validate a snapshot dict with keys ``t``, ``belief_outlines`` and optional
    ``eid`` (``(ny, nx)`` or None), ``belief_alpha`` (number or ``(P,)``) and
    ``true_outlines`` (the truth at ``t``, each ``(n, 2)``)."""
    rec = check.record(name, value, SNAPSHOT_REQUIRED, SNAPSHOT_OPTIONAL)
    t = check.scalar(f"{name}['t']", rec["t"])
    eid = rec.get("eid")
    if eid is not None:
        eid = check.grid(f"{name}['eid']", eid, 2, "ny, nx")
    belief = check.belief(f"{name}['belief_outlines']", rec["belief_outlines"])
    alpha = check.alphas(f"{name}['belief_alpha']", rec.get("belief_alpha"), len(belief))
    truth = rec.get("true_outlines")
    if truth is not None:
        truth = check.outline_list(f"{name}['true_outlines']", truth)
    return Snapshot(t=t, eid=eid, belief=belief, alpha=alpha, truth=truth)


def check_snapshots(name: str, value: Any, max_count: int | None = None) -> list[Snapshot]:
    """A non-empty list of snapshots with non-decreasing times and one EID grid shape."""
    value = check.frame_list(name, value, "dicts", max_count)
    snaps = [check_snapshot(f"{name}[{i}]", v) for i, v in enumerate(value)]
    if any(b.t < a.t for a, b in zip(snaps, snaps[1:], strict=False)):
        raise ValueError(f"{name}: times 't' must be non-decreasing")
    shapes = {s.eid.shape for s in snaps if s.eid is not None}
    if len(shapes) > 1:
        raise ValueError(f"{name}: every 'eid' must have the same shape, got {sorted(shapes)}")
    return snaps


def check_scene(search_lower: Any, search_upper: Any, true_outlines: Any, trajectory: Any,
                traj_t: Any) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], np.ndarray,
                                      np.ndarray]:
    """Validate the fixed content of localization panels over time.

    Returns the search box ``(2,)``, ``(2,)``, the true outlines (each
    ``(n, 2)``), the trajectory ``(T, 2)`` and its times ``(T,)``.
    """
    lo, hi = check.box(search_lower, search_upper, 2, ("search_lower", "search_upper"))
    truth = check.outline_list("true_outlines", true_outlines)
    traj, times = check.timed_path(trajectory, traj_t, 2)
    return lo, hi, truth, traj, times


def check_slice_scene(search_lower: Any, search_upper: Any, true_translation: Any,
                      true_occupancy: Any, trajectory: Any, traj_t: Any
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                 np.ndarray]:
    """Validate the fixed content of 3-D EID slice panels over time.

    Returns the search box ``(3,)``, ``(3,)``, the true translation ``(3,)``,
    the true occupancy ``(mz, my, mx)``, the trajectory ``(T, 3)`` and its
    times ``(T,)``.
    """
    lo, hi = check.box(search_lower, search_upper, 3)
    truth = check.points("true_translation", np.reshape(true_translation, (1, -1)), 3, "1")[0]
    occ = check.grid("true_occupancy", true_occupancy, 3, "mz, my, mx")
    traj, times = check.timed_path(trajectory, traj_t, 3)
    return lo, hi, truth, occ, traj, times


def check_slice_eid(name: str, value: Any) -> np.ndarray | None:
    """A 3-D EID ``(nz, ny, nx)`` of a slice panel, or None."""
    return None if value is None else check.grid(name, value, 3, "nz, ny, nx")


def colour_limit(vmax: Any, grids: Sequence[np.ndarray]) -> float:
    """Upper colour limit of likelihood panels: ``vmax`` (checked > 0) or the largest value."""
    return layers.resolve_vmax(None if vmax is None else check.scalar("vmax", vmax, positive=True),
                               grids)


def until(path: np.ndarray, path_t: np.ndarray, t: float) -> np.ndarray:
    """The points of ``path`` recorded at times ``<= t``."""
    return path[path_t <= t]


def until_xy(path: np.ndarray, path_t: np.ndarray, t: float) -> np.ndarray:
    """The (x, y) of the points of ``path`` recorded at times ``<= t`` (1 ns tolerance)."""
    return path[path_t <= t + 1e-9, :2]


def draw_model(ax: Axes, lower: np.ndarray, upper: np.ndarray, likelihood: np.ndarray,
               vmax: float, outlines: Sequence[np.ndarray], path: np.ndarray,
               contacts: np.ndarray | None) -> tuple[AxesImage, Line2D, Line2D]:
    """Draw a model panel; returns the likelihood image, the path line and its head dot."""
    layers.box_axes(ax, lower, upper)
    image = layers.draw_field(ax, likelihood, lower, upper, layers.LIKELIHOOD_CMAP, vmax)
    layers.draw_outlines(ax, outlines, layers.OBJECT_COLOR)
    line = layers.draw_path(ax, path, layers.EXPLORE_COLOR)
    head = layers.draw_head(ax, path, layers.EXPLORE_COLOR)
    if contacts is not None:
        layers.draw_contacts(ax, contacts)
    return image, line, head


def model_handles(with_contacts: bool, trajectory_label: str = "trajectory") -> list:
    """Legend entries of a model panel."""
    handles = [layers.outline_handle(layers.OBJECT_COLOR, "objects"),
               layers.line_handle(layers.EXPLORE_COLOR, trajectory_label)]
    if with_contacts:
        handles.append(layers.line_handle(layers.CONTACT_COLOR, "contacts", marker="x",
                                          linestyle="none"))
    return handles


def draw_localization(ax: Axes, lower: np.ndarray, upper: np.ndarray, eid: np.ndarray | None,
                      belief: Sequence[Sequence[np.ndarray]], alpha: np.ndarray,
                      truth: Sequence[np.ndarray], path: np.ndarray, belief_color: str
                      ) -> LocalizationArtists:
    """Draw a localization panel (the EID image exists, hidden, when ``eid`` is None)."""
    layers.box_axes(ax, lower, upper)
    image = layers.draw_eid(ax, eid, lower, upper)
    coll = layers.draw_belief(ax, belief, alpha, belief_color)
    outlines = layers.draw_outlines(ax, truth, layers.TRUTH_COLOR)
    line = layers.draw_path(ax, path, layers.LOCALIZE_COLOR)
    head = layers.draw_head(ax, path, layers.LOCALIZE_COLOR)
    return LocalizationArtists(image=image, belief=coll, path=line, head=head, truth=outlines)


def localization_handles(belief_color: str, trajectory_label: str = "trajectory") -> list:
    """Legend entries of a localization panel."""
    return [layers.belief_handle(belief_color),
            layers.outline_handle(layers.TRUTH_COLOR, "ground truth"),
            layers.line_handle(layers.LOCALIZE_COLOR, trajectory_label)]


def draw_slice(ax: Axes, lower: np.ndarray, upper: np.ndarray, eid: np.ndarray | None,
               occupancy: np.ndarray, truth: np.ndarray, particles: Any, path: np.ndarray,
               animated: bool = False) -> tuple[AxesImage | None, Line2D, Line2D]:
    """Draw a 3-D EID slice panel through the height of the true translation.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel.
    lower, upper : ndarray, shape (3,)
        The search box.
    eid : ndarray, shape (nz, ny, nx), or None
        The 3-D EID; its layer containing ``truth[2]`` is shown.
    occupancy : ndarray, shape (mz, my, mx)
        The true occupancy, outlined on the slice.
    truth : ndarray, shape (3,)
        The true translation, a black star.
    particles : array_like, shape (P, >= 2)
        Sampled translations, green dots.
    path : ndarray, shape (T, 2)
        The trajectory so far in (x, y).
    animated : bool
        For an animation: the EID image exists (hidden) even when ``eid`` is
        None, and the star is drawn above the particles.

    Returns
    -------
    image : AxesImage or None
        The EID image (None for a static panel without EID).
    points : Line2D
        The particle dots.
    line : Line2D
        The trajectory line.
    """
    layers.box_axes(ax, lower, upper)
    image = None
    if eid is not None or animated:
        image = layers.draw_eid(ax, layers.eid_slice(eid, lower, upper, truth[2]), lower, upper)
    layers.occupancy_contour(ax, occupancy, lower, upper, truth[2], color=layers.TRUTH_COLOR)
    ax.plot(truth[0], truth[1], "*", color=layers.TRUTH_COLOR, markersize=9,
            zorder=6 if animated else 2)
    points = layers.draw_points(ax, np.asarray(particles, dtype=float), layers.BELIEF_COLOR)
    line = layers.draw_path(ax, path, layers.LOCALIZE_COLOR, linewidth=0.8)
    return image, points, line
