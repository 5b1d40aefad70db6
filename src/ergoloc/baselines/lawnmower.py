"""Lawnmower (boustrophedon) coverage baseline controller.

The box is cut into lanes along the first coordinate x.  Across the lanes
(coordinates ``1 .. v-1``) the box is divided into ``n_d = ceil(side_d /
spacing)`` equal cells and one lane runs through every cell centre, so
neighbouring lanes are ``side_d / n_d <= spacing`` apart and a sensor whose
footprint is ``spacing`` wide covers the whole box.  Along x each lane stops
half a cell (``side_0 / n_0 / 2``, ``n_0 = ceil(side_0 / spacing)``) short of
the walls.  The lanes are visited in snake order (rows up, in 3-D the next
layer's rows back down) and traversed in alternating direction, giving the
waypoint list of :func:`boustrophedon_waypoints`.

The default ``spacing`` is 5 % of the smallest box side (the footprint of a
point contact sensor swept by a robot of that size).

The robot tracks the waypoints one after another, switching when within
``arrival_tolerance``, with the LQR (double integrator, same weights and input
limits as the EER baseline) or the speed-limited P controller (single
integrator).  At the end of the list it turns round and sweeps back through
the waypoints in reverse order, forever.

Recommended import::

    from ergoloc.baselines.lawnmower import LawnmowerController, boustrophedon_waypoints
"""

from __future__ import annotations

import numpy as np

from ergoloc.baselines.plant import integrator_plant
from ergoloc.baselines.tracking import make_tracker
from ergoloc.grids import as_box, cell_centres
from ergoloc.validation import check_box, check_positive

DEFAULT_SPACING_FRACTION = 0.05


def _snake(counts: list[int]) -> list[tuple[int, ...]]:
    """Index tuples of a grid with ``counts`` cells per axis in boustrophedon order.

    The first axis varies fastest; consecutive tuples differ by one step on
    one axis.
    """
    if not counts:
        return [()]
    inner = _snake(counts[:-1])
    order = []
    for i in range(counts[-1]):
        for idx in inner if i % 2 == 0 else inner[::-1]:
            order.append((*idx, i))
    return order


def _cell_counts(lo: np.ndarray, hi: np.ndarray, spacing: float) -> np.ndarray:
    """Cells per axis, ``ceil(side / spacing)`` (ignoring rounding just above an integer)."""
    return np.maximum(np.ceil((hi - lo) / spacing - 1e-9), 1).astype(int)


def boustrophedon_waypoints(lower, upper, spacing: float) -> np.ndarray:
    """Lane end points of a boustrophedon sweep of a box.

    Parameters
    ----------
    lower, upper : array_like, shape (v,)
        Box bounds.
    spacing : float
        Maximum distance between neighbouring lanes (sensor footprint width).

    Returns
    -------
    waypoints : ndarray, shape (2 L, v)
        Start and end of each of the ``L = prod_{d >= 1} ceil(side_d / spacing)``
        lanes, in visiting order; lane ``l`` runs along x in the ``+x``
        direction for even ``l`` and ``-x`` for odd ``l``.
    """
    lo, hi = as_box(lower, upper)
    spacing = check_positive("spacing", spacing)
    counts = [int(c) for c in _cell_counts(lo, hi, spacing)]
    x_ends = cell_centres(lo[0], hi[0], counts[0])[[0, -1]]
    centres = [cell_centres(lo[d], hi[d], counts[d]) for d in range(1, lo.size)]
    points = []
    for lane, idx in enumerate(_snake(counts[1:])):
        cross = [centres[d][i] for d, i in enumerate(idx)]
        ends = x_ends if lane % 2 == 0 else x_ends[::-1]
        points.extend([[ends[0], *cross], [ends[1], *cross]])
    return np.asarray(points, dtype=float)


class LawnmowerController:
    """Sweeps the box lane by lane and back again.

    Parameters
    ----------
    dynamics : ergoloc.dynamics.ControlAffine
        Double integrator (LQR tracking) or single integrator (P tracking).
    lower, upper : array_like, shape (v,)
        The box to sweep.
    dt : float
        Control period in seconds.
    spacing : float, optional
        Lane spacing (domain units); default 5 % of the smallest box side.
    arrival_tolerance : float
        Switch to the next waypoint within this distance (domain units); must
        be below half the cell size (lane spacing).  Default 1 % of the smallest side.
    Q, R : array_like, optional
        LQR weights (double integrator), see :class:`LQRTracker`.
    gain : float, optional
        P gain in 1/s (single integrator), default 5.

    Attributes
    ----------
    waypoints : ndarray, shape (W, v)
        The sweep of :func:`boustrophedon_waypoints`.
    index : int
        Waypoint currently tracked.
    sweeps_completed : int
        Number of times the end of the list (in either direction) was reached.
    """

    def __init__(self, dynamics, lower, upper, dt: float, spacing: float | None = None,
                 arrival_tolerance: float | None = None, Q=None, R=None,
                 gain: float | None = None):
        self.plant = integrator_plant(dynamics)
        self.lower, self.upper = check_box(lower, upper, names="bounds", dim=self.plant.dim)
        self.dt = check_positive("dt", dt)
        side = float(np.min(self.upper - self.lower))
        self.spacing = check_positive("spacing", DEFAULT_SPACING_FRACTION * side
                                      if spacing is None else spacing)
        self.arrival_tolerance = check_positive("arrival_tolerance", 0.01 * side
                                                if arrival_tolerance is None
                                                else arrival_tolerance)
        self.waypoints = boustrophedon_waypoints(self.lower, self.upper, self.spacing)
        sides = self.upper - self.lower
        cell = float(np.min(sides / _cell_counts(self.lower, self.upper, self.spacing)))
        if self.arrival_tolerance >= cell / 2:
            raise ValueError(f"arrival_tolerance: must be < half the cell size {cell / 2}, "
                             f"got {self.arrival_tolerance}")
        self.tracker = make_tracker(self.plant, self.dt, Q=Q, R=R, gain=gain)
        self.t: float | None = None
        self.index = 0
        self.sweeps_completed = 0
        self._direction = 1

    def reset(self, x0, t0: float = 0.0) -> None:
        """Start at state ``x0`` (shape ``(n,)``) and time ``t0``.

        The sweep starts from whichever end of the waypoint list is nearer.
        """
        x0 = self.plant.check_state(x0, "x0")
        p = self.plant.position(x0)
        first, last = self.waypoints[0], self.waypoints[-1]
        if np.linalg.norm(p - last) < np.linalg.norm(p - first):
            self.index, self._direction = len(self.waypoints) - 1, -1
        else:
            self.index, self._direction = 0, 1
        self.t = float(t0)
        self.sweeps_completed = 0

    @property
    def target(self) -> np.ndarray:
        """Waypoint currently tracked, shape ``(v,)``."""
        return self.waypoints[self.index]

    def control(self, x) -> np.ndarray:
        """Control for the next ``dt``, advancing to the next waypoint on arrival.

        Parameters
        ----------
        x : array_like, shape (n,)

        Returns
        -------
        u : ndarray, shape (m,)
            ``|u_i| <= u_max[i]``.
        """
        if self.t is None:
            raise RuntimeError("LawnmowerController: call reset(x0) before control(x)")
        x = self.plant.check_state(x)
        if np.linalg.norm(self.plant.position(x) - self.target) <= self.arrival_tolerance:
            nxt = self.index + self._direction
            if not 0 <= nxt < len(self.waypoints):
                self.sweeps_completed += 1
                self._direction = -self._direction
                nxt = self.index + self._direction
            self.index = nxt
        self.t += self.dt
        return self.tracker.control(x, self.target)
