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


class ModeMixture:
    """Gaussian mixture over ``(t_x, t_y, phi)`` with a wrapped angle.

    Parameters
    ----------
    means : array_like, shape (K, 3)
    log_weights : array_like, shape (K,)
        Unnormalized log-weights (``-inf`` drops a component).
    std : array_like, shape (2,)
        Translation and angle standard deviations (> 0; angle <= 0.5 rad).
    prior : BoxPrior
        The defensive component (sampled and evaluated through its methods).
    prior_share : float
        Its weight ``a`` in [0, 1).
    """

    def __init__(self, means, log_weights, std, prior: BoxPrior, prior_share: float):
        mu = np.asarray(means, dtype=float).reshape(-1, 3)
        lw = np.asarray(log_weights, dtype=float).reshape(-1)
        sd = np.asarray(std, dtype=float)
        if mu.shape[0] < 1 or lw.shape != (mu.shape[0],) or not np.any(np.isfinite(lw)):
            raise ValueError(f"log_weights: must be {mu.shape[0]} numbers, some finite")
        if sd.shape != (2,) or not np.all(sd > 0) or sd[1] > 0.5:
            raise ValueError(f"std: must be (translation, angle) > 0 with angle <= 0.5, got "
                             f"{sd.tolist()}")
        check_rate("prior_share", prior_share)
        lw = lw - np.max(lw)
        self.prior = prior
        self.prior_share = float(prior_share)
        self.means = mu
        self.weights = np.exp(lw) / np.sum(np.exp(lw))
        self.std = sd

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` poses and their log densities ``log q``."""
        from_prior = rng.random(n) < self.prior_share
        k = rng.choice(len(self.weights), size=n, p=self.weights)
        theta = self.means[k] + rng.normal(size=(n, 3)) * np.r_[self.std[0], self.std[0],
                                                                 self.std[1]]
        theta[:, 2] = wrap_angle(theta[:, 2])
        if np.any(from_prior):
            theta[from_prior] = self.prior.sample(int(from_prior.sum()), rng)
        return theta, self.log_density(theta)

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
        with np.errstate(divide="ignore"):
            log_w = np.log(self.weights)
            modes = np.log1p(-self.prior_share) + np.logaddexp.reduce(
                log_w[None] + log_t + log_a, axis=1)
            if self.prior_share == 0.0:
                return modes
            return np.logaddexp(modes, np.log(self.prior_share) + self.prior.log_pdf(th))
