"""Certified global maximization of the history log-likelihood by branch and bound.

The particle filter targets ``pi_n(theta) ∝ p_0(theta) exp(L_n(theta))`` with

    L_n(theta) = sum_i c_i log P(y_i | theta, x_i)        (paper Eq. 9, n readings),

whose modes can be far apart (a layout turned onto itself).  Local moves
never cross between distant modes, so :class:`GlobalSearch` finds the best
pose of the whole prior box outright, as real-time correlative scan matching
does for laser scans (Olson, ICRA 2009; Hess et al., ICRA 2016):

- **Parametrization.**  With ``xbar`` the centroid of the readings and
  ``v_i = x_i - xbar``, a pose maps reading ``i`` into the model frame P at
  ``s_i = R(-phi) v_i + u`` with ``u = R(-phi)(xbar - t) + c_P``.  Rotating
  about the readings' centroid keeps the displacement an angle change causes
  small: ``|R(-phi') v - R(-phi) v| <= |v| |phi' - phi|``.
- **Bound.**  Over a node (an angle interval of width ``dphi`` around
  ``phi_m`` times a square ``u`` cell of width ``w`` around ``u_c``) the point
  ``s_i`` stays within ``rho_i = w / 2 + |v_i| dphi / 2`` of
  ``R(-phi_m) v_i + u_c`` along each axis.  The model's ``p`` is bilinear
  between its cell centres (constant in the outer half cell, 0 outside the
  domain), so on each interpolation piece it lies between the piece's corner
  values, and ``log P(y | p)`` is monotone in ``p``.  Max- and min-pooled
  maps of the corner values over windows of ``m`` cells give, with
  ``m_i = ceil(rho_i / h + 1/2)`` (``h`` the model's cell width), an upper
  bound of every reading's term and so of ``L_n`` over the whole node.
  Pooling windows come in a geometric ladder (:data:`WINDOWS`); beyond it the
  bound is the global extreme.  Every term is at most its global extreme, so
  a node whose partial sum plus the global extremes of the remaining
  readings falls below the pruning level is given up before the sum ends
  (contacts are summed first; see
  :mod:`~ergoloc.localization.bound_kernel`).
- **Search.**  Best-first over nodes, splitting the angle interval or the
  ``u`` cell (whichever contributes more to ``rho``), down to leaves of
  ``resolution = (translation, angle)``; a leaf is scored exactly at its
  centre with :meth:`~ergoloc.localization.likelihood.ContactLikelihood.log_likelihood`
  (the filter's own likelihood).  Nodes whose translations all fall outside
  the prior box, and leaves outside the prior's support, are dropped.  The
  search stops when no open node's bound exceeds the best leaf by more than
  ``epsilon``: the best leaf is then the optimum over the leaf-centre grid,
  certified (``bound_gap <= epsilon``).
- **Polish.**  The optimum is refined by Nelder-Mead on the exact ``L_n``
  inside the prior's support (the grid optimum lies a few nats below it).
- **Incumbents.**  Poses already known to be good (the filter's best
  particle, the last optimum) can be scored before the search starts; every
  node the best of them beats by more than ``epsilon`` is pruned unexplored.

The result also lists the distinct modes met on the way (leaves within
``mode_margin`` nats of the optimum, thinned by ``mode_separation``), which
the filter's global kernel proposes from.

Recommended import::

    from ergoloc.localization.global_search import GlobalSearch
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.optimize import minimize

from ergoloc.localization.backends import check_backend
from ergoloc.localization.bound_kernel import CHECK_EVERY, node_bounds
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.measurement import model_probability
from ergoloc.localization.prior import BoxPrior
from ergoloc.models import GridModel
from ergoloc.validation import check_integer, check_non_negative
from ergoloc.world.transform import wrap_angle

#: Leaf size: 1 cm (domain units) and 1 degree.
DEFAULT_RESOLUTION = (0.01, math.radians(1.0))
#: Pooling windows (half-widths in model cells) of the bound maps.
WINDOWS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128)


@dataclass(frozen=True)
class SearchResult:
    """Outcome of :meth:`GlobalSearch.search`.

    Attributes
    ----------
    theta : ndarray, shape (3,)
        Best leaf centre (the grid optimum), or the incumbent that beat every leaf.
    log_likelihood : float
        ``L_n`` there.
    polished : ndarray, shape (3,)
        The optimum refined by Nelder-Mead (``theta`` if refining did not help).
    polished_log_likelihood : float
    modes : ndarray, shape (K, 3)
        Distinct good poses, best first (``modes[0]`` is ``polished``).
    mode_log_likelihood : ndarray, shape (K,)
    bound_gap : float
        Largest bound of an unexplored node minus ``log_likelihood``
        (``-inf`` when every node was explored).
    certified : bool
        ``bound_gap <= epsilon``.
    nodes, leaves : int
        Nodes bounded and leaves scored exactly.
    resolution : tuple of float
        Leaf size (translation, angle in rad).
    """

    theta: np.ndarray
    log_likelihood: float
    polished: np.ndarray
    polished_log_likelihood: float
    modes: np.ndarray
    mode_log_likelihood: np.ndarray
    bound_gap: float
    certified: bool
    nodes: int
    leaves: int
    resolution: tuple[float, float]


def _upper_float32(values: np.ndarray) -> np.ndarray:
    """``values`` in single precision, rounded up (the maps stay upper bounds, at half the
    memory traffic of the bound loop)."""
    low = values.astype(np.float32)
    return np.where(low < values, np.nextafter(low, np.float32(np.inf)), low)


class _BoundMaps:
    """Pooled log-probability maps of one model: upper bounds of each reading's term.

    The model's ``p`` is sampled on a lattice ``refine`` times finer than its
    own grid and aligned with its cell centres, so that every lattice cell
    lies inside one interpolation piece (or the outer half cell, or outside
    the domain) and ``p`` on it lies between the cell's corner values.
    """

    def __init__(self, likelihood: ContactLikelihood, lattice: float):
        model = likelihood.model
        lower, upper = np.asarray(model.lower, dtype=float), np.asarray(model.upper, dtype=float)
        shape = np.asarray(np.shape(model.values)[::-1])
        cell = (upper - lower) / shape
        refine = np.maximum(1, np.round(cell / lattice)).astype(int)
        self.step = cell / refine
        # Zeros beyond the domain on every side, wider than the widest window.
        pad = WINDOWS[-1] + 1 + int(refine.max())
        n = shape * refine + 2 * pad
        # Node k along an axis sits at origin + k step; the model's first centre is node pad.
        self.origin = lower + 0.5 * cell - pad * self.step
        xs = self.origin[0] + self.step[0] * np.arange(n[0])
        ys = self.origin[1] + self.step[1] * np.arange(n[1])
        gx, gy = np.meshgrid(xs, ys)
        p = model_probability(model, np.stack([gx, gy], axis=-1))
        hi_p = [ndimage.maximum_filter(p, size=2 * m + 1, mode="nearest") for m in WINDOWS]
        lo_p = [ndimage.minimum_filter(p, size=2 * m + 1, mode="nearest") for m in WINDOWS]
        hi_p.append(np.full_like(p, max(float(p.max()), 0.0)))
        lo_p.append(np.full_like(p, min(float(p.min()), 0.0)))
        self.contact = _upper_float32(likelihood.reading_log_prob(np.stack(hi_p), True))
        self.free = _upper_float32(likelihood.reading_log_prob(np.stack(lo_p), False))
        # Map index of the narrowest window of at least m nodes; past the last, the global map.
        self.window_index = np.searchsorted(np.asarray(WINDOWS), np.arange(WINDOWS[-1] + 2))


@dataclass(frozen=True)
class _BoundReadings:
    """A history as the bound loop takes it: contacts first, then the free readings, with
    the checks and global-map suffix sums of
    :func:`~ergoloc.localization.bound_kernel.node_bounds_numpy`."""

    v: np.ndarray
    radius: np.ndarray
    contact: np.ndarray
    counts: np.ndarray
    checks: np.ndarray
    suffix: np.ndarray

    @classmethod
    def of(cls, points, contact, counts, xbar, maps: _BoundMaps) -> _BoundReadings:
        order = np.argsort(~contact, kind="stable")
        v, y, c = points[order] - xbar, contact[order], counts[order]
        top = c * np.where(y, float(maps.contact[-1, 0, 0]), float(maps.free[-1, 0, 0]))
        suffix = np.r_[np.cumsum(top[::-1])[::-1], 0.0]
        checks = np.arange(int(y.sum()), y.size, CHECK_EVERY)
        return cls(np.ascontiguousarray(v), np.linalg.norm(v, axis=1), y, c,
                   checks[checks > 0].astype(np.intp), suffix)


class GlobalSearch:
    """Branch and bound over the whole prior box for the best pose of a reading history.

    Parameters
    ----------
    likelihood : ContactLikelihood
        The filter's likelihood, of a frozen
        :class:`~ergoloc.models.grid.GridModel`.
    prior : BoxPrior
        The search covers its box; leaves outside its support are dropped.
    resolution : tuple of float
        Leaf size: translation (length units, > 0) and angle (rad, > 0).
    epsilon : float
        Certificate slack in nats (>= 0): the search stops once no open node
        may beat the best leaf by more than this.
    batch : int
        Nodes split per step (>= 1); larger batches vectorize better.
    max_nodes : int
        Safety cap on bounded nodes (>= 1); hitting it leaves the result
        uncertified unless the best pose already meets every open bound (before
        any leaf, the best pose is that of the open node centres of highest
        bound).
    mode_margin : float
        Leaves within this many nats of the optimum count as modes (>= 0).
    mode_separation : tuple of float
        Modes closer than this in translation and angle are merged.
    max_modes : int
        Most modes reported (>= 1).
    lattice : float
        Target spacing of the bound maps (> 0): the model's grid refined by
        an integer factor to about this spacing.  Finer maps bound tighter
        and cost memory (15 maps of each kind).
    backend : {"auto", "numpy", "numba"}
        Implementation of the bound loop
        (:func:`~ergoloc.localization.bound_kernel.node_bounds`).
    """

    def __init__(self, likelihood: ContactLikelihood, prior: BoxPrior, *,
                 resolution=DEFAULT_RESOLUTION, epsilon: float = 0.01, batch: int = 128,
                 max_nodes: int = 400_000, mode_margin: float = 30.0,
                 mode_separation=(0.05, 0.1), max_modes: int = 8, lattice: float = 0.004,
                 backend: str = "auto"):
        if not isinstance(likelihood.model, GridModel):
            raise ValueError("likelihood: the global search needs a frozen GridModel (its "
                             "bounds assume p interpolated bilinearly on the grid)")
        res = np.asarray(resolution, dtype=float)
        if res.shape != (2,) or not np.all(res > 0) or not np.all(np.isfinite(res)):
            raise ValueError(f"resolution: must be 2 positive numbers (translation, angle), "
                             f"got {resolution!r}")
        check_non_negative("epsilon", epsilon)
        for name, value in (("batch", batch), ("max_nodes", max_nodes), ("max_modes", max_modes)):
            check_integer(name, value, 1)
        check_non_negative("mode_margin", mode_margin)
        self.likelihood = likelihood
        self.prior = prior
        self.resolution = (float(res[0]), float(res[1]))
        self.epsilon = float(epsilon)
        self.batch = int(batch)
        self.max_nodes = int(max_nodes)
        self.mode_margin = float(mode_margin)
        self.mode_separation = tuple(float(v) for v in mode_separation)
        self.max_modes = int(max_modes)
        self.backend = check_backend(backend)
        self._maps = _BoundMaps(likelihood, lattice)
        self._centre = np.asarray(likelihood.centre, dtype=float)

    # ------------------------------------------------------------------ grid
    def _grid(self, xbar: np.ndarray) -> dict:
        """Leaf grid and root levels for readings centred at ``xbar``."""
        lo, hi = self.prior.lower, self.prior.upper
        corners = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]])
        reach = float(np.max(np.linalg.norm(corners - xbar, axis=1)))
        kt = max(0, math.ceil(math.log2(max(2.0 * reach / self.resolution[0], 1.0))) - 2)
        n_u = math.ceil(2.0 * reach / self.resolution[0] / 2 ** kt) * 2 ** kt
        width = self.prior.angle_width
        ka = max(0, math.ceil(math.log2(max(width / self.resolution[1], 1.0))) - 3)
        n_phi = math.ceil(width / self.resolution[1] / 2 ** ka) * 2 ** ka
        return {"u_lower": self._centre - reach, "du": 2.0 * reach / n_u, "kt": kt,
                "n_u": n_u, "phi_lower": float(lo[2]), "dphi": width / n_phi, "ka": ka,
                "n_phi": n_phi}

    def grid_poses(self, points) -> np.ndarray:
        """Every leaf-centre pose of the search grid for these readings, shape (M, 3).

        For checking the search against brute force on small problems.
        """
        pts = np.asarray(points, dtype=float)
        xbar = pts.mean(axis=0)
        g = self._grid(xbar)
        iu = np.arange(g["n_u"])
        ia = np.arange(g["n_phi"])
        a, v, u = np.meshgrid(ia, iu, iu, indexing="ij")
        nodes = np.column_stack([np.zeros(a.size, int), np.zeros(a.size, int), u.ravel(),
                                 v.ravel(), a.ravel()])
        return self._poses(nodes, g, xbar)

    @staticmethod
    def _geometry(nodes: np.ndarray, g: dict):
        """Cell centres ``u_c (B, 2)``, widths ``w (B,)``, angle centres and widths ``(B,)``."""
        kt, ka, iu, iv, ia = nodes.T
        w = g["du"] * 2.0 ** kt
        u_c = g["u_lower"] + np.column_stack([(iu + 0.5) * w, (iv + 0.5) * w])
        dphi = g["dphi"] * 2.0 ** ka
        phi = g["phi_lower"] + (ia + 0.5) * dphi
        return u_c, w, phi, dphi

    def _poses(self, nodes: np.ndarray, g: dict, xbar: np.ndarray) -> np.ndarray:
        """Pose ``(t_x, t_y, phi)`` at each node's centre, shape (B, 3)."""
        u_c, _, phi, _ = self._geometry(nodes, g)
        c, s = np.cos(phi), np.sin(phi)
        d = u_c - self._centre
        t = xbar - np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]])
        return np.column_stack([t, wrap_angle(phi)])

    # ----------------------------------------------------------------- bounds
    def _bounds(self, nodes, g, xbar, readings: _BoundReadings,
                floor: float = -math.inf) -> np.ndarray:
        """Upper bounds of ``L_n`` over each node, ``-inf`` where no translation is in the box
        (bounds below ``floor`` may be looser, still below it)."""
        u_c, w, phi, dphi = self._geometry(nodes, g)
        maps, r = self._maps, readings
        out = node_bounds(phi, 0.5 * dphi, u_c, 0.5 * w, r.v, r.radius, r.contact, r.counts,
                          maps.contact, maps.free, maps.origin, maps.step, maps.window_index,
                          floor, r.checks, r.suffix, backend=self.backend)
        # The node's translations lie within `spread` of the centre pose's translation.
        t = self._poses(nodes, g, xbar)[:, :2]
        lever = np.linalg.norm(u_c - self._centre, axis=1) + w / math.sqrt(2.0)
        spread = w / math.sqrt(2.0) + 0.5 * dphi * lever
        lo, hi = self.prior.lower[:2], self.prior.upper[:2]
        gap = np.linalg.norm(np.maximum(lo - t, 0.0) + np.maximum(t - hi, 0.0), axis=1)
        out[gap > spread] = -np.inf
        return out

    @staticmethod
    def _children(nodes: np.ndarray, split_angle: np.ndarray) -> np.ndarray:
        """The 2 (angle) or 4 (translation) children of each node."""
        a = nodes[split_angle]
        ang = np.concatenate([np.column_stack([a[:, 0], a[:, 1] - 1, a[:, 2], a[:, 3],
                                               2 * a[:, 4] + k]) for k in (0, 1)])
        t = nodes[~split_angle]
        tr = np.concatenate([np.column_stack([t[:, 0] - 1, t[:, 1], 2 * t[:, 2] + i,
                                              2 * t[:, 3] + j, t[:, 4]])
                             for i, j in itertools.product((0, 1), (0, 1))])
        return np.concatenate([ang, tr]).astype(np.intp)

    # ----------------------------------------------------------------- search
    def search(self, points, readings, counts=None, incumbents=None,
               epsilon: float | None = None) -> SearchResult:
        """Best pose of the prior box for a reading history.

        Parameters
        ----------
        points : array_like, shape (N, 2)
            Search-space positions of the readings (N >= 1).
        readings : array_like of {0, 1}, shape (N,)
        counts : array_like, shape (N,), optional
            Multiplicities (default 1), as in the compact history.
        incumbents : array_like, shape (K, 3), optional
            Known good poses (the filter's best particle, the last optimum),
            scored exactly before the search: the best one inside the prior's
            support starts as the best pose, so that every node it beats is
            pruned at once.  The result is then the best of the incumbents and
            the leaves, certified against both.
        epsilon : float, optional
            Certificate slack of this search (>= 0), default the constructor's.
            A large one answers "can any pose beat the incumbents by more than
            ``epsilon``?" at a fraction of the cost: when the result is
            certified, no leaf does.
        """
        eps = self.epsilon if epsilon is None else check_non_negative("epsilon", epsilon)
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
            raise ValueError(f"points: must have shape (N, 2) with N >= 1, got {pts.shape}")
        y = np.asarray(readings).astype(bool)
        c = np.ones(len(pts)) if counts is None else np.asarray(counts, dtype=float)
        xbar = np.average(pts, axis=0, weights=c)
        bound_readings = _BoundReadings.of(pts, y, c, xbar, self._maps)
        g = self._grid(xbar)
        roots = np.array([[g["kt"], g["ka"], i, j, a]
                          for a in range(g["n_phi"] >> g["ka"])
                          for i in range(g["n_u"] >> g["kt"])
                          for j in range(g["n_u"] >> g["kt"])], dtype=np.intp)
        state = _State()
        if incumbents is not None:
            self._score_poses(state, np.asarray(incumbents, dtype=float).reshape(-1, 3),
                              pts, y, c)
        state.push(roots, self._bounds(roots, g, xbar, bound_readings, state.best + eps), eps)
        r_max = float(bound_readings.radius.max())
        while state.open_bound.size and state.open_bound.max() > state.best + eps:
            if state.nodes >= self.max_nodes:
                break
            # Pop more at once from a large open set: each pop costs a pass over it.
            nodes = state.pop(max(self.batch, state.open_bound.size // 8), eps)
            leaf = (nodes[:, 0] == 0) & (nodes[:, 1] == 0)
            self._score_leaves(state, nodes[leaf], g, xbar, pts, y, c)
            nodes = nodes[~leaf]
            if not nodes.size:
                continue
            w = g["du"] * 2.0 ** nodes[:, 0]
            dphi = g["dphi"] * 2.0 ** nodes[:, 1]
            split_angle = (nodes[:, 1] > 0) & ((r_max * dphi >= w) | (nodes[:, 0] == 0))
            kids = self._children(nodes, split_angle)
            state.push(kids, self._bounds(kids, g, xbar, bound_readings, state.best + eps),
                       eps)
        if state.theta is None and state.open_bound.size:
            # The node budget ran out before any leaf: the centres of the most promising
            # open nodes give a pose, certified only if it already meets every open bound.
            poses = self._poses(state.open_nodes, g, xbar)
            inside = np.flatnonzero(self.prior.contains(poses))
            top = inside[np.argsort(state.open_bound[inside])[::-1][: self.batch]]
            self._score_poses(state, poses[top], pts, y, c)
        return self._result(state, pts, y, c, eps)

    def _score_leaves(self, state, leaves, g, xbar, pts, y, c) -> None:
        if leaves.size:
            state.leaves += self._score_poses(state, self._poses(leaves, g, xbar), pts, y, c)

    def _score_poses(self, state, theta, pts, y, c) -> int:
        """Score the poses inside the prior's support exactly, keep the best and those
        within ``mode_margin`` of it; how many were scored."""
        theta = theta[self.prior.contains(theta)]
        if not theta.size:
            return 0
        ll = self.likelihood.log_likelihood(theta, pts, y, c)
        best = int(np.argmax(ll))
        if ll[best] > state.best:
            state.best, state.theta = float(ll[best]), theta[best]
        keep = ll >= state.best - self.mode_margin
        state.good_theta.append(theta[keep])
        state.good_ll.append(ll[keep])
        return len(theta)

    def _result(self, state: _State, pts, y, c, eps: float) -> SearchResult:
        if state.theta is None:
            raise ValueError("prior: no leaf of the search grid lies inside the prior's "
                             "support")
        gap = state.gap
        polished, polished_ll = self._polish(state.theta, state.best, pts, y, c)
        theta = np.concatenate([polished[None], *state.good_theta])
        ll = np.concatenate([[polished_ll], *state.good_ll])
        modes, mode_ll = self._modes(theta, ll)
        return SearchResult(theta=state.theta, log_likelihood=state.best, polished=polished,
                            polished_log_likelihood=polished_ll, modes=modes,
                            mode_log_likelihood=mode_ll, bound_gap=float(gap),
                            certified=bool(gap <= eps), nodes=state.nodes,
                            leaves=state.leaves, resolution=self.resolution)

    def _polish(self, theta, ll, pts, y, c) -> tuple[np.ndarray, float]:
        def cost(x):
            th = np.array([[x[0], x[1], wrap_angle(x[2])]])
            if not self.prior.contains(th)[0]:
                return math.inf
            return -float(self.likelihood.log_likelihood(th, pts, y, c)[0])

        dt, da = self.resolution
        simplex = theta + np.array([[0, 0, 0], [dt, 0, 0], [0, dt, 0], [0, 0, da]]) * 0.5
        res = minimize(cost, theta, method="Nelder-Mead",
                       options={"initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-3,
                                "maxiter": 120})
        if np.isfinite(res.fun) and -res.fun > ll:
            return np.array([res.x[0], res.x[1], wrap_angle(res.x[2])]), float(-res.fun)
        return np.asarray(theta, dtype=float), float(ll)

    def _modes(self, theta: np.ndarray, ll: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Greedy thinning: best first, skipping poses near an already kept one."""
        order = np.argsort(-ll, kind="stable")
        keep: list[int] = []
        sep_t, sep_a = self.mode_separation
        for i in order:
            if ll[i] < ll[order[0]] - self.mode_margin or len(keep) == self.max_modes:
                break
            if all(np.linalg.norm(theta[i, :2] - theta[j, :2]) >= sep_t
                   or abs(wrap_angle(theta[i, 2] - theta[j, 2])) >= sep_a for j in keep):
                keep.append(int(i))
        return theta[keep], ll[keep]


class _State:
    """Mutable state of one search: the open nodes with their bounds, the best leaf."""

    def __init__(self):
        self.open_nodes = np.empty((0, 5), dtype=np.intp)
        self.open_bound = np.empty(0)
        self.best = -math.inf
        self.theta: np.ndarray | None = None
        self.nodes = 0
        self.leaves = 0
        self.good_theta: list[np.ndarray] = []
        self.good_ll: list[np.ndarray] = []
        #: Largest bound of a node closed without being explored.
        self.closed_bound = -math.inf

    def _dropped(self, bounds: np.ndarray) -> None:
        finite = bounds[np.isfinite(bounds)]
        if finite.size:
            self.closed_bound = max(self.closed_bound, float(finite.max()))

    @property
    def gap(self) -> float:
        """Largest bound of any unexplored node (open or closed) minus the best leaf."""
        top = max(self.closed_bound, float(self.open_bound.max()) if self.open_bound.size
                  else -math.inf)
        return top - self.best

    def push(self, nodes: np.ndarray, bounds: np.ndarray, epsilon: float) -> None:
        """Open the nodes that may still beat the best leaf by more than ``epsilon``."""
        self.nodes += len(nodes)
        keep = bounds > self.best + epsilon
        self._dropped(bounds[~keep])
        self.open_nodes = np.concatenate([self.open_nodes, nodes[keep]])
        self.open_bound = np.concatenate([self.open_bound, bounds[keep]])

    def pop(self, n: int, epsilon: float) -> np.ndarray:
        """Up to ``n`` open nodes of largest bound above ``best + epsilon``, shape (k, 5);
        open nodes that can no longer beat the best are dropped."""
        alive = self.open_bound > self.best + epsilon
        self._dropped(self.open_bound[~alive])
        nodes, bound = self.open_nodes[alive], self.open_bound[alive]
        if len(bound) > n:
            top = np.argpartition(-bound, n - 1)[:n]
        else:
            top = np.arange(len(bound))
        rest = np.ones(len(bound), dtype=bool)
        rest[top] = False
        self.open_nodes, self.open_bound = nodes[rest], bound[rest]
        return nodes[top]
