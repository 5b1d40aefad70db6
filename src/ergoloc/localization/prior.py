"""Uniform prior p_0(theta) over a box of SE(2) parameters (paper Sec. VI-B).

The box is ``[lo_x, hi_x] x [lo_y, hi_y] x [lo_phi, hi_phi]``.  The angle
range is an arc of the circle of length ``hi_phi - lo_phi <= 2 pi``; a
length of ``2 pi`` is the whole circle.  Angles are stored wrapped to
``[-pi, pi)``, so membership of the arc is tested as
``(phi - lo_phi) mod 2 pi <= hi_phi - lo_phi``.

:class:`ContainedPrior` restricts the box to the poses that keep the learned
environment (:func:`environment_support`) inside the search space W.

Recommended import::

    from ergoloc.localization.prior import BoxPrior, ContainedPrior, environment_support
"""

from __future__ import annotations

import numpy as np

from ergoloc.grids import grid_points
from ergoloc.localization.backends import compiled, use_compiled
from ergoloc.localization.measurement import model_cell
from ergoloc.validation import (
    check_array,
    check_box,
    check_interval,
    check_non_negative,
    check_weights,
)
from ergoloc.world.transform import apply, wrap_angle

_TWO_PI = 2.0 * np.pi


class BoxPrior:
    """Uniform density over a box of poses ``(t_x, t_y, phi)``.

    Parameters
    ----------
    lower, upper : array_like, shape (3,)
        Box bounds, ``lower < upper``, with ``upper[2] - lower[2] <= 2 pi``.
    """

    def __init__(self, lower, upper):
        lo, hi = check_box(lower, upper, names=("prior_lower", "prior_upper"), dim=3)
        width = hi[2] - lo[2]
        if width > _TWO_PI + 1e-9:
            raise ValueError(f"prior_upper: angle range must be at most 2*pi, got {width}")
        self.lower = lo
        self.upper = hi
        self.angle_width = min(float(width), _TWO_PI)
        self.full_circle = self.angle_width >= _TWO_PI - 1e-9
        self.log_density = -float(np.log((hi[0] - lo[0]) * (hi[1] - lo[1]) * self.angle_width))

    def contains(self, theta) -> np.ndarray:
        """Whether poses lie in the box, bool of shape (P,) for theta of shape (P, 3)."""
        th = np.asarray(theta, dtype=float)
        inside = np.all((th[:, :2] >= self.lower[:2]) & (th[:, :2] <= self.upper[:2]), axis=1)
        return inside & self.contains_angle(th[:, 2])

    def contains_angle(self, phi) -> np.ndarray:
        """Whether angles lie on the prior arc, bool of the shape of ``phi``."""
        phi = np.asarray(phi, dtype=float)
        if self.full_circle:
            return np.isfinite(phi)
        return np.mod(phi - self.lower[2], _TWO_PI) <= self.angle_width

    def log_pdf(self, theta) -> np.ndarray:
        """Log density, ``-log(volume)`` inside the box and ``-inf`` outside; shape (P,)."""
        return np.where(self.contains(theta), self.log_density, -np.inf)

    def sample_angle(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` angles uniform on the arc, wrapped to ``[-pi, pi)``."""
        return wrap_angle(self.lower[2] + self.angle_width * rng.random(n))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` poses uniform in the box, shape (n, 3)."""
        out = np.empty((n, 3))
        out[:, :2] = self.lower[:2] + (self.upper[:2] - self.lower[:2]) * rng.random((n, 2))
        out[:, 2] = self.sample_angle(n, rng)
        return out


class ContainedPrior(BoxPrior):
    """Uniform prior over the poses of a box that keep the environment inside W.

    The problem of paper Sec. III gives a search space W "that has the
    environment within it".  Poses that move the learned environment out of W
    are therefore impossible a priori; without this constraint a pose that
    explains the readings with one object while parking the others outside W
    (where the robot can never disprove them) competes with the truth.

    The environment is given as weighted model-frame points (its
    likely-contact cells, weighted by their excess likelihood).  A pose is
    admissible when at least ``min_mass`` of the weight lands inside W grown
    by ``margin``: a learned model may hold small spurious blobs (false
    alarms, a smeared kernel estimate) whose position says nothing about the
    environment, and they must not veto the true pose.

    Parameters
    ----------
    lower, upper : array_like, shape (3,)
        The pose box, as in :class:`BoxPrior`.
    support : array_like, shape (K, 2)
        Model-frame points of the environment, K >= 1.
    weights : array_like, shape (K,)
        Their non-negative weights, not all zero.
    centre : array_like, shape (2,)
        Centre of the model domain (transform convention).
    search_lower, search_upper : array_like, shape (2,)
        The search space W.
    margin : float
        Slack in W's length units, >= 0.
    min_mass : float
        Share of the weight that must land inside, in (0, 1].  The default
        0.8 rejects poses that park a whole object of a few outside W (a third
        of the mass for three similar objects) while tolerating spurious
        blobs (the true poses measured are in the design notes of the
        documentation).
    backend : {"auto", "numpy", "numba"}
        Implementation of :meth:`inside_mass` (:mod:`ergoloc.localization.backends`).
    """

    #: Stratified grid (t_x, t_y, phi cells) used to compute the admissible fraction.
    VOLUME_GRID = (32, 32, 64)

    def __init__(self, lower, upper, support, weights, centre, search_lower, search_upper,
                 margin: float = 0.0, min_mass: float = 0.8, backend: str = "auto"):
        super().__init__(lower, upper)
        self._compiled = use_compiled(backend)
        pts = check_array("support", support, (None, 2))
        if pts.shape[0] == 0:
            raise ValueError("support: must hold at least one point, got none")
        w = check_weights("weights", weights, pts.shape[0])
        check_non_negative("margin", margin)
        check_interval("min_mass", min_mass, 0.0, 1.0, closed="right")
        self.support = pts
        self.weights = w / w.sum()
        self.min_mass = float(min_mass)
        self.centre = np.asarray(centre, dtype=float)
        self.search_lower = np.asarray(search_lower, dtype=float) - margin
        self.search_upper = np.asarray(search_upper, dtype=float) + margin
        self.fraction = float(np.mean(self.contains(self._volume_grid())))
        if self.fraction == 0.0:
            raise ValueError("prior_lower: no pose of the prior box keeps the learned "
                             "environment inside the search space")
        self.log_density -= float(np.log(self.fraction))

    def _volume_grid(self) -> np.ndarray:
        axes = []
        for d, n in enumerate(self.VOLUME_GRID):
            width = self.angle_width if d == 2 else self.upper[d] - self.lower[d]
            axes.append(self.lower[d] + (np.arange(n) + 0.5) * width / n)
        mesh = np.meshgrid(*axes, indexing="ij")
        grid = np.stack([m.reshape(-1) for m in mesh], axis=1)
        grid[:, 2] = wrap_angle(grid[:, 2])
        return grid

    def inside_mass(self, theta) -> np.ndarray:
        """Share of the support weight that each pose keeps inside W, shape (P,)."""
        th = np.asarray(theta, dtype=float).reshape(-1, 3)
        if self._compiled:
            return compiled("inside_mass")(th, np.cos(th[:, 2]), np.sin(th[:, 2]),
                                           self.support, self.weights, self.centre,
                                           self.search_lower, self.search_upper)
        return inside_share(apply(th, self.support, self.centre), self.weights,
                            self.search_lower, self.search_upper)

    def contains(self, theta) -> np.ndarray:
        """Whether poses are in the box and keep the environment inside W, bool (P,)."""
        th = np.asarray(theta, dtype=float)
        ok = super().contains(th)
        if np.any(ok):
            idx = np.flatnonzero(ok)
            ok[idx] = self.inside_mass(th[idx]) >= self.min_mass - 1e-12
        return ok

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` admissible poses by rejection from the box, shape (n, 3)."""
        out = np.empty((0, 3))
        while out.shape[0] < n:
            draw = super().sample(int(np.ceil(1.2 * (n - out.shape[0]) / self.fraction)) + 8, rng)
            out = np.concatenate([out, draw[self.contains(draw)]])
        return out[:n]


def inside_share(moved, weights, lower, upper) -> np.ndarray:
    """Weight share of moved support points inside a box.

    Parameters
    ----------
    moved : ndarray, shape (P, K, v)
        The support points under each of ``P`` poses.
    weights : ndarray, shape (K,)
        Normalized weights of the points.
    lower, upper : ndarray, shape (v,)
        The box (W grown by the margin).

    Returns
    -------
    ndarray, shape (P,)
    """
    inside = np.all((moved >= lower) & (moved <= upper), axis=2)
    return inside @ weights


def environment_support(values, lower, upper, level: float = 0.5, cells: int = 16
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Weighted points of the likely-contact region of a gridded model.

    Cells with ``p >= b + level (max p - b)`` (``b`` the median p, the
    background) carry weight ``p - b``; they are pooled into at most
    ``cells`` blocks per axis of the domain (weighted centroid, summed
    weight) so that pose checks stay cheap.

    Parameters
    ----------
    values : ndarray, shape (ny, nx) or (nz, ny, nx)
        The model's p grid (image convention), in ``v = values.ndim`` dimensions.
    lower, upper : array_like, shape (v,)
    level : float in (0, 1]
    cells : int >= 1

    Returns
    -------
    points : ndarray, shape (K, v)
    weights : ndarray, shape (K,)
        Empty when the grid has no contrast (max p equal to the background).
    """
    p = np.asarray(values, dtype=float)
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    background = float(np.median(p))
    top = float(np.max(p))
    if not top > background:
        return np.zeros((0, p.ndim)), np.zeros(0)
    keep = (p >= background + level * (top - background)).reshape(-1)
    pts = grid_points(lo, hi, p.shape)[keep]
    w = p.reshape(-1)[keep] - background
    block = np.floor((pts - lo) / (hi - lo) * cells).clip(0, cells - 1).astype(int)
    key = np.ravel_multi_index(tuple(block.T[::-1]), (cells,) * p.ndim)
    uniq, inv = np.unique(key, return_inverse=True)
    mass = np.bincount(inv, weights=w, minlength=uniq.size)
    centroid = np.stack([np.bincount(inv, weights=w * pts[:, d], minlength=uniq.size)
                         for d in range(p.ndim)], axis=1) / mass[:, None]
    return centroid, mass


def filter_prior(model, prior_lower, prior_upper, search_box=None,
                 support_level: float = 0.5) -> BoxPrior:
    """The filter's prior: the box, restricted to poses keeping the environment in W if asked.

    Parameters
    ----------
    model : object
        The frozen model; with ``search_box`` it needs a ``values`` grid.
    prior_lower, prior_upper : array_like, shape (3,)
    search_box : tuple of array_like, optional
        ``(lower, upper)`` of W.
    support_level : float
        As in :func:`environment_support`.
    """
    if search_box is None:
        return BoxPrior(prior_lower, prior_upper)
    values = getattr(model, "values", None)
    if values is None:
        raise ValueError("search_box: needs a model with a p grid ('values')")
    points, weights = environment_support(values, model.lower, model.upper, support_level)
    if points.shape[0] == 0:
        return BoxPrior(prior_lower, prior_upper)
    lo, hi = search_box
    return ContainedPrior(prior_lower, prior_upper, points, weights, model.centre, lo, hi,
                          margin=model_cell(model))
