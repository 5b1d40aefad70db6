"""An independence proposal around given poses: small Gaussians on SE(2) plus the prior.

The global search (:mod:`ergoloc.localization.global_search`) returns the
modes ``mu_k`` of the history likelihood with their log-likelihoods ``L_k``.
Particles jump to them by independence Metropolis-Hastings moves with

    q(theta) = (1 - a) sum_k w_k N(t; mu_k^t, s_t^2 I) N_wrapped(phi; mu_k^phi, s_phi^2)
               + a p_0(theta),
    w_k ∝ exp(L_k - max_j L_j).

The prior share ``a`` is defensive: an independence move from ``theta``
is accepted with ``min(1, [pi(theta') / q(theta')] / [pi(theta) / q(theta)])``,
and without it a particle far from every mode would have ``q(theta)`` so
small that it never moves; with it ``q(theta) >= a p_0(theta)``.

whose density is known everywhere (the angle density wraps around the
circle: the sum over ``phi + 2 pi j`` for ``j = -1, 0, 1`` is exact to
double precision for ``s_phi <= 0.5`` rad).  Accepting ``theta'`` for
``theta`` with ``min(1, pi(theta') q(theta) / (pi(theta) q(theta')))``
leaves the posterior ``pi`` invariant whatever the modes are.

Recommended import::

    from ergoloc.localization.mode_mixture import ModeMixture
"""

from __future__ import annotations

import math

import numpy as np

from ergoloc.localization.prior import BoxPrior
from ergoloc.validation import check_rate
from ergoloc.world.transform import wrap_angle

_LOG_2PI = math.log(2.0 * math.pi)


class PoseMixture:
    """Mixture of Gaussians around given poses plus a share of the prior (shared machinery).

    A subclass sets ``dim`` (pose length) and ``second`` (the name of the
    second standard deviation in messages) and provides :meth:`_around` and
    :meth:`log_density`.

    Parameters
    ----------
    means : array_like, shape (K, dim)
    log_weights : array_like, shape (K,)
        Unnormalized log-weights (``-inf`` drops a component).
    std : array_like, shape (2,)
        Translation and angle standard deviations (> 0; angle <= 0.5 rad).
    prior : BoxPrior or SE3Prior
        The defensive component (sampled and evaluated through its methods).
    prior_share : float
        Its weight ``a`` in [0, 1).
    """

    dim = 3
    second = "angle"

    def __init__(self, means, log_weights, std, prior, prior_share: float):
        mu = np.asarray(means, dtype=float).reshape(-1, self.dim)
        lw = np.asarray(log_weights, dtype=float).reshape(-1)
        sd = np.asarray(std, dtype=float)
        if mu.shape[0] < 1 or lw.shape != (mu.shape[0],) or not np.any(np.isfinite(lw)):
            raise ValueError(f"log_weights: must be {mu.shape[0]} numbers, some finite")
        if sd.shape != (2,) or not np.all(sd > 0) or sd[1] > 0.5:
            raise ValueError(f"std: must be (translation, {self.second}) > 0 with "
                             f"{self.second} <= 0.5, got {sd.tolist()}")
        self.prior_share = check_rate("prior_share", prior_share)
        w = np.exp(lw - np.max(lw))
        self.means, self.weights, self.std, self.prior = mu, w / w.sum(), sd, prior

    def _around(self, k: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Poses ``(n, dim)`` drawn from the components ``k`` ``(n,)``."""
        raise NotImplementedError

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` poses and their log densities ``log q``."""
        from_prior = rng.random(n) < self.prior_share
        k = rng.choice(len(self.weights), size=n, p=self.weights)
        theta = self._around(k, rng)
        if np.any(from_prior):
            theta[from_prior] = self.prior.sample(int(from_prior.sum()), rng)
        return theta, self.log_density(theta)

    def log_density(self, theta) -> np.ndarray:
        """``log q(theta)``, shape (P,)."""
        raise NotImplementedError

    def _mix(self, th: np.ndarray, log_t: np.ndarray, log_r: np.ndarray) -> np.ndarray:
        """``log q`` of poses ``th`` (P, dim) from the components' translation and angle
        log densities ``log_t`` and ``log_r`` (P, K)."""
        with np.errstate(divide="ignore"):
            modes = np.log1p(-self.prior_share) + np.logaddexp.reduce(
                np.log(self.weights)[None] + log_t + log_r, axis=1)
            if self.prior_share == 0.0:
                return modes
            return np.logaddexp(modes, np.log(self.prior_share) + self.prior.log_pdf(th))


class ModeMixture(PoseMixture):
    """Gaussian mixture over ``(t_x, t_y, phi)`` with a wrapped angle.

    Parameters
    ----------
    means : array_like, shape (K, 3)
        The modes ``(t_x, t_y, phi)``.
    log_weights, std, prior_share
        As in :class:`PoseMixture`.
    prior : BoxPrior
        The defensive component.
    """

    def __init__(self, means, log_weights, std, prior: BoxPrior, prior_share: float):
        super().__init__(means, log_weights, std, prior, prior_share)

    def _around(self, k: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Poses ``(n, 3)`` drawn from the components ``k``, the angle wrapped."""
        theta = self.means[k] + rng.normal(size=(k.size, 3)) * np.r_[self.std[0], self.std[0],
                                                                      self.std[1]]
        theta[:, 2] = wrap_angle(theta[:, 2])
        return theta

    def log_density(self, theta) -> np.ndarray:
        """``log q(theta)``, shape (P,)."""
        th = np.asarray(theta, dtype=float)
        st, sa = self.std
        d2 = np.sum((th[:, None, :2] - self.means[None, :, :2]) ** 2, axis=2)
        log_t = -0.5 * d2 / st**2 - _LOG_2PI - 2.0 * math.log(st)
        dphi = wrap_angle(th[:, None, 2] - self.means[None, :, 2])
        wraps = np.stack([dphi + 2.0 * math.pi * j for j in (-1, 0, 1)])
        log_a = (np.logaddexp.reduce(-0.5 * (wraps / sa) ** 2, axis=0)
                 - 0.5 * _LOG_2PI - math.log(sa))
        return self._mix(th, log_t, log_a)
