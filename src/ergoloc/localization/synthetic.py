"""An analytic measurement model for checking and benchmarking the localization layer.

A union of smooth discs with centres ``c_k``, radii ``r_k`` and edge width
``w``:

    z_k(s) = (r_k - |s - c_k|) / w,   sigma_k = 1 / (1 + exp(-z_k)),
    p(s)   = 1 - prod_k (1 - sigma_k(s)),

with the analytic gradient

    dp/ds = sum_k sigma_k (1 - sigma_k) dz_k/ds prod_{j != k} (1 - sigma_j),
    dz_k/ds = -(s - c_k) / (w |s - c_k|)   (0 at the centre).

Like :class:`ergoloc.models.grid.GridModel` it returns ``p = 0`` and a zero
gradient outside its domain and carries the p grid ``values`` (image
convention, cell centres) used by contact-set proposals.  Discs of unequal
radii make the pose, including the angle, identifiable.

:func:`sweep_path` and :func:`true_readings` script a run against such a
model: a sensing path that covers the search space and the noise-free
readings along it of the model moved by a pose.

Recommended import::

    from ergoloc.localization.synthetic import SmoothDiscsModel, sweep_path, true_readings
"""

from __future__ import annotations

import numpy as np

from ergoloc.grids import as_box, grid_points
from ergoloc.validation import check_positive
from ergoloc.world.transform import inverse


class SmoothDiscsModel:
    """Smooth union of discs in the model frame P.

    Parameters
    ----------
    centres : array_like, shape (K, 2)
    radii : array_like, shape (K,)
        Positive radii.
    width : float
        Edge width ``w > 0`` of the sigmoid.
    lower, upper : array_like, shape (2,)
        Model domain.
    shape : tuple of int
        Shape ``(n_y, n_x)`` of the ``values`` grid.
    """

    def __init__(self, centres, radii, width, lower=(0.0, 0.0), upper=(1.0, 1.0),
                 shape=(48, 48)):
        c = np.asarray(centres, dtype=float).reshape(-1, 2)
        r = np.asarray(radii, dtype=float).reshape(-1)
        if r.shape != (c.shape[0],) or np.any(r <= 0):
            raise ValueError(f"radii: must be {c.shape[0]} positive numbers")
        self.centres, self.radii, self.width = c, r, check_positive("width", width)
        self.lower, self.upper = as_box(lower, upper)
        self.centre = 0.5 * (self.lower + self.upper)
        self.shape = tuple(int(n) for n in shape)
        self.values = self.contact_likelihood(
            grid_points(self.lower, self.upper, self.shape)).reshape(self.shape)

    def _parts(self, points):
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        diff = pts[:, None, :] - self.centres[None]
        dist = np.linalg.norm(diff, axis=2)
        sig = 1.0 / (1.0 + np.exp(-(self.radii - dist) / self.width))
        inside = np.all((pts >= self.lower) & (pts <= self.upper), axis=1)
        return diff, dist, sig, inside

    def contact_likelihood(self, points) -> np.ndarray:
        """p(y = 1 | s), shape (N,) for points of shape (N, 2)."""
        _, _, sig, inside = self._parts(points)
        return np.where(inside, 1.0 - np.prod(1.0 - sig, axis=1), 0.0)

    def contact_likelihood_gradient(self, points) -> np.ndarray:
        """dp/ds, shape (N, 2) for points of shape (N, 2)."""
        diff, dist, sig, inside = self._parts(points)
        safe = np.where(dist > 0, dist, 1.0)
        dz = np.where((dist > 0)[..., None], -diff / (self.width * safe[..., None]), 0.0)
        grad = np.zeros((diff.shape[0], 2))
        for k in range(self.radii.size):
            others = np.prod(np.delete(1.0 - sig, k, axis=1), axis=1)
            grad += (sig[:, k] * (1.0 - sig[:, k]) * others)[:, None] * dz[:, k]
        return np.where(inside[:, None], grad, 0.0)


def sweep_path(n: int, centre=(0.6, 0.5), amplitude=(0.57, 0.47), phase=(0.3, 1.1),
               dt: float = 0.05) -> np.ndarray:
    """The Lissajous path ``centre + amplitude * sin((0.9, 1.23) t + phase)`` at
    ``t = 0, dt, ..., (n - 1) dt``, shape (n, 2)."""
    t = np.arange(n) * dt
    return np.column_stack([centre[0] + amplitude[0] * np.sin(0.9 * t + phase[0]),
                            centre[1] + amplitude[1] * np.sin(1.23 * t + phase[1])])


def true_readings(model, theta, points) -> np.ndarray:
    """Noise-free readings at search-space ``points`` (N, 2) of ``model`` moved by the SE(2)
    pose ``theta``: 1 where its contact probability exceeds 0.5, shape (N,)."""
    return (model.contact_likelihood(inverse(theta, points, model.centre)) > 0.5).astype(int)
