"""Uniform prior p_0(theta) over SE(3) poses: a translation box times a rotation ball.

theta = (t, r) as in :mod:`ergoloc.world.transform3`.  The translation is
uniform in the box ``[lower, upper]``; the rotation is uniform (with
respect to the Haar measure) over SO(3), or over the rotations within the
geodesic angle ``max_angle`` of the identity.

Under the Haar measure the rotation angle ``w`` has the density
``(1 - cos w) / pi`` on ``[0, pi]`` (CDF ``(w - sin w) / pi``) and the axis
is uniform on the sphere, independent of it.  A full-SO(3) draw uses
Shoemake's method (uniform quaternions from three uniforms); a limited one
draws the angle by rejection from ``U[0, max_angle]`` with acceptance
``(1 - cos w) / (1 - cos max_angle)`` and a uniform axis.

With a support (the learned environment, weighted model-frame points, see
:func:`~ergoloc.localization.prior.environment_support`) the prior is
restricted, as in 2-D (:class:`~ergoloc.localization.prior.ContainedPrior`),
to poses that keep at least ``min_mass`` of it inside the search space W
grown by ``margin``; draws are then by rejection.

Densities are with respect to Lebesgue measure in ``t`` times the Haar
probability measure in ``R`` (total mass 1 over SO(3)): the rotation ball of
angle ``a`` has mass ``(a - sin a) / pi``, so the prior's log density is
``-log(box volume) - log((a - sin a) / pi) - log(f)``, ``f`` the share of
the box and ball kept by the containment (estimated from draws).

:func:`pose_prior` gives the particle filter the prior of its model's group,
SE(2) (:func:`~ergoloc.localization.prior.filter_prior`) or SE(3).

Recommended import::

    from ergoloc.localization.prior3 import SE3Prior, pose_prior, se3_filter_prior
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.backends import compiled, use_compiled
from ergoloc.localization.measurement import model_cell
from ergoloc.localization.prior import (
    BoxPrior,
    environment_support,
    filter_prior,
    inside_share,
)
from ergoloc.validation import (
    check_array,
    check_box,
    check_interval,
    check_non_negative,
    check_weights,
)
from ergoloc.world import transform3

#: Most rejection rounds of :meth:`SE3Prior.sample` before giving up.
MAX_ROUNDS = 1000
#: Draws that estimate the share of poses a contained prior keeps.
FRACTION_DRAWS = 4096
#: Blocks per axis into which the environment support is pooled (at most 512 points).
SUPPORT_CELLS = 8


def sample_rotations(n: int, rng: np.random.Generator,
                     max_angle: float | None = None) -> np.ndarray:
    """``n`` unit quaternions uniform over SO(3) or over the ball of angle ``max_angle``.

    Parameters
    ----------
    n : int
    rng : numpy.random.Generator
    max_angle : float, optional
        Largest geodesic angle from the identity, rad in (0, pi]; default: all of SO(3).

    Returns
    -------
    ndarray, shape (n, 4)
        ``(w, x, y, z)`` with ``w >= 0``.
    """
    if max_angle is None or max_angle >= np.pi:
        u1, u2, u3 = rng.random((3, n))
        a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
        q = np.stack([b * np.cos(2 * np.pi * u3), a * np.sin(2 * np.pi * u2),
                      a * np.cos(2 * np.pi * u2), b * np.sin(2 * np.pi * u3)], axis=1)
        return np.where(q[:, :1] < 0, -q, q)
    top = 1.0 - np.cos(max_angle)
    angles = np.empty(0)
    while angles.size < n:
        w = max_angle * rng.random(2 * (n - angles.size) + 8)
        keep = top * rng.random(w.size) <= 1.0 - np.cos(w)
        angles = np.concatenate([angles, w[keep]])
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return transform3.quaternion_from_rotvec(axis * angles[:n, None])


class SE3Prior:
    """Uniform prior over a translation box and a rotation ball, optionally contained.

    Parameters
    ----------
    lower, upper : array_like, shape (3,)
        The translation box, W length units.
    max_angle : float, optional
        Rotations within this geodesic angle of the identity, rad in (0, pi];
        default: uniform over SO(3).
    support : array_like, shape (K, 3), optional
        Model-frame points of the environment; with it the prior keeps them in W.
    weights : array_like, shape (K,), optional
        Their non-negative weights (with ``support``).
    centre : array_like, shape (3,), optional
        Centre of the model domain (with ``support``).
    search_lower, search_upper : array_like, shape (3,), optional
        The search space W (with ``support``).
    margin : float
        Slack of W in length units, >= 0.
    min_mass : float
        Share of the support weight that must stay inside, in (0, 1].
    rng : numpy.random.Generator, optional
        Draws that estimate the kept share (with ``support``; without it the
        share is taken as 1).
    backend : {"auto", "numpy", "numba"}
        Implementation of :meth:`inside_mass` (:mod:`ergoloc.localization.backends`).
    """

    def __init__(self, lower, upper, max_angle: float | None = None, *, support=None,
                 weights=None, centre=None, search_lower=None, search_upper=None,
                 margin: float = 0.0, min_mass: float = 0.8,
                 rng: np.random.Generator | None = None, backend: str = "auto"):
        self.lower, self.upper = check_box(lower, upper, names=("prior_lower", "prior_upper"),
                                           dim=3)
        if max_angle is not None:
            check_interval("prior_max_angle", max_angle, 0.0, np.pi, closed="right")
        self.max_angle = None if max_angle is None else float(max_angle)
        self._compiled = use_compiled(backend)
        self.support = None
        if support is not None:
            pts = check_array("support", support, (None, 3))
            w = check_weights("weights", weights, pts.shape[0])
            check_non_negative("margin", margin)
            self.min_mass = check_interval("min_mass", min_mass, 0.0, 1.0, closed="right")
            self.support, self.weights = pts, w / w.sum()
            self.centre = check_array("centre", centre, (3,))
            self.search_lower = check_array("search_lower", search_lower, (3,)) - margin
            self.search_upper = check_array("search_upper", search_upper, (3,)) + margin
        self._log_ball = (0.0 if self.max_angle is None else
                          -float(np.log((self.max_angle - np.sin(self.max_angle)) / np.pi)))
        self.log_density = -float(np.log(np.prod(self.upper - self.lower))) + self._log_ball
        self.fraction = 1.0
        if self.support is not None and rng is not None:
            draw = self._draw(FRACTION_DRAWS, rng)
            self.fraction = max(float(np.mean(self.contains(draw))), 1.0 / FRACTION_DRAWS)
        self.log_density -= float(np.log(self.fraction))

    def sample_rotation(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` rotations of the prior (before containment), quaternions (n, 4)."""
        return sample_rotations(n, rng, self.max_angle)

    def log_rotation_pdf(self, theta) -> np.ndarray:
        """Log Haar density of the prior's rotations at poses ``(P, 6)``, shape (P,)."""
        th = np.asarray(theta, dtype=float)
        if self.max_angle is None:
            return np.zeros(th.shape[0])
        inside = np.linalg.norm(th[:, 3:], axis=1) <= self.max_angle + 1e-12
        return np.where(inside, self._log_ball, -np.inf)

    def log_pdf(self, theta) -> np.ndarray:
        """Log density of the prior at poses ``(P, 6)``, ``-inf`` outside it; shape (P,)."""
        return np.where(self.contains(theta), self.log_density, -np.inf)

    def _draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` poses from the box and the ball, before containment, shape (n, 6)."""
        t = self.lower + (self.upper - self.lower) * rng.random((n, 3))
        q = self.sample_rotation(n, rng)
        return np.column_stack([t, transform3.rotvec_from_quaternion(q)])

    def contains(self, theta) -> np.ndarray:
        """Whether poses ``(P, 6)`` are in the prior's support, bool (P,)."""
        th = np.asarray(theta, dtype=float)
        ok = np.all((th[:, :3] >= self.lower) & (th[:, :3] <= self.upper), axis=1)
        if self.max_angle is not None:
            ok &= np.linalg.norm(th[:, 3:], axis=1) <= self.max_angle + 1e-12
        if self.support is not None and np.any(ok):
            idx = np.flatnonzero(ok)
            ok[idx] = self.inside_mass(th[idx]) >= self.min_mass - 1e-12
        return ok

    def inside_mass(self, theta) -> np.ndarray:
        """Share of the support weight each pose ``(P, 6)`` keeps inside W, shape (P,)."""
        th = np.asarray(theta, dtype=float).reshape(-1, 6)
        if self._compiled:
            return compiled("inside_mass3")(np.ascontiguousarray(th), self.support,
                                            self.weights, self.centre, self.search_lower,
                                            self.search_upper)
        return inside_share(transform3.apply(th, self.support, self.centre), self.weights,
                            self.search_lower, self.search_upper)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` poses ``(t, r)`` from the prior, shape (n, 6) (rejection when contained)."""
        out = np.empty((0, 6))
        for _ in range(MAX_ROUNDS):
            m = n - out.shape[0]
            if m <= 0:
                return out[:n]
            draw = self._draw(int(np.ceil(1.2 * m / self.fraction)) + 8, rng)
            out = np.concatenate([out, draw[self.contains(draw)]])
        raise ValueError("prior_lower: almost no pose of the prior keeps the learned "
                         "environment inside the search space")


def se3_filter_prior(model, prior_lower, prior_upper, max_angle: float | None = None,
                     search_box=None, support_level: float = 0.5,
                     rng: np.random.Generator | None = None) -> SE3Prior:
    """The SE(3) filter's prior, contained in W when ``search_box`` is given.

    Parameters
    ----------
    model : object
        The frozen 3-D model; with ``search_box`` it needs a ``values`` grid.
    prior_lower, prior_upper : array_like, shape (3,)
        The translation box.
    max_angle : float, optional
        As in :class:`SE3Prior`.
    search_box : tuple of array_like, optional
        ``(lower, upper)`` of W.
    support_level : float
        As in :func:`~ergoloc.localization.prior.environment_support`.
    rng : numpy.random.Generator, optional
        Estimates the share of poses the contained prior keeps.
    """
    if search_box is None:
        return SE3Prior(prior_lower, prior_upper, max_angle)
    if getattr(model, "values", None) is None:
        raise ValueError("search_box: needs a model with a p grid ('values')")
    points, weights = environment_support(model.values, model.lower, model.upper,
                                          support_level, cells=SUPPORT_CELLS)
    if points.shape[0] == 0:
        return SE3Prior(prior_lower, prior_upper, max_angle)
    lo, hi = search_box
    return SE3Prior(prior_lower, prior_upper, max_angle, support=points, weights=weights,
                    centre=model.centre, search_lower=lo, search_upper=hi,
                    margin=model_cell(model), rng=rng)


def pose_prior(model, pose_dim: int, prior_lower, prior_upper, search_box=None,
               max_angle: float | None = None, support_level: float = 0.5,
               rng: np.random.Generator | None = None) -> tuple[BoxPrior | SE3Prior, np.ndarray]:
    """The particle filter's prior in its group, and the widths of its pose axes.

    Parameters
    ----------
    model : object
        The frozen model.
    pose_dim : int
        3 for SE(2) poses (:func:`~ergoloc.localization.prior.filter_prior`), 6 for
        SE(3) poses (:func:`se3_filter_prior`).
    prior_lower, prior_upper, search_box, support_level :
        As in those functions.
    max_angle : float, optional
        SE(3) only, as in :class:`SE3Prior`.
    rng : numpy.random.Generator, optional
        SE(3) only, as in :func:`se3_filter_prior`.

    Returns
    -------
    prior : BoxPrior or SE3Prior
    widths : ndarray, shape (pose_dim,)
        The prior's extent per pose axis: the box's sides and the angle range
        in SE(2); the translation box's sides and the largest rotation angle
        (for each rotation-vector axis) in SE(3).
    """
    if pose_dim == 3:
        if max_angle is not None:
            raise ValueError("prior_max_angle: only for SE(3) poses (a 3-D model)")
        prior = filter_prior(model, prior_lower, prior_upper, search_box, support_level)
        return prior, np.r_[prior.upper[:2] - prior.lower[:2], prior.angle_width]
    prior = se3_filter_prior(model, prior_lower, prior_upper, max_angle, search_box,
                             support_level, rng=rng)
    angle = np.pi if prior.max_angle is None else prior.max_angle
    return prior, np.r_[prior.upper - prior.lower, np.full(3, angle)]
