"""Uniform prior p_0(theta) over a box of SE(2) parameters (paper Sec. VI-B).

The box is ``[lo_x, hi_x] x [lo_y, hi_y] x [lo_phi, hi_phi]``.  The angle
range is an arc of the circle of length ``hi_phi - lo_phi <= 2 pi``; a
length of ``2 pi`` is the whole circle.  Angles are stored wrapped to
``[-pi, pi)``, so membership of the arc is tested as
``(phi - lo_phi) mod 2 pi <= hi_phi - lo_phi``.

Recommended import::

    from ergoloc.localization.prior import BoxPrior
"""

from __future__ import annotations

import numpy as np

from ergoloc.world.transform import wrap_angle

_TWO_PI = 2.0 * np.pi


class BoxPrior:
    """Uniform density over a box of poses ``(t_x, t_y, phi)``.

    Parameters
    ----------
    lower, upper : array_like, shape (3,)
        Box bounds, ``lower < upper``, with ``upper[2] - lower[2] <= 2 pi``.
    """

    def __init__(self, lower, upper):
        lo = np.asarray(lower, dtype=float)
        hi = np.asarray(upper, dtype=float)
        if lo.shape != (3,) or hi.shape != (3,):
            raise ValueError(f"prior_lower: prior bounds must have shape (3,), got {lo.shape} "
                             f"and {hi.shape}")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError("prior_lower: prior bounds must be finite")
        if np.any(lo >= hi):
            raise ValueError(f"prior_upper: must be > prior_lower on every axis, got "
                             f"{lo.tolist()} and {hi.tolist()}")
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
