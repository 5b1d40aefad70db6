"""Global pose proposals from the contact readings scored on a grid of poses.

Random-walk and single-contact moves (:mod:`ergoloc.localization.proposals`)
explore around the particles and around the contact set of the latest
contact.  When the particles have settled on a wrong mode of the posterior
of paper Eq. 9 -- a pose that explains most readings nearly as well, for
instance a layout turned onto itself -- neither finds a far-away better mode
whose basin is narrow.  This proposal looks at the whole pose box at once:

1. The box of the prior is cut into ``n_x x n_y x n_phi`` cells and the
   contact part of the history log-likelihood,

       L_c(theta) = sum_j c_j log P(y = 1 | theta, x_j),

   is evaluated at every cell centre over the contact entries ``x_j`` of
   the history (with their multiplicities ``c_j``; a random subset of at
   most ``max_contacts`` entries when there are more, which flattens the
   proposal).  Cells whose centre lies outside the prior's support get no
   mass; poses in such a cell near the edge of the support are still
   reached by the filter's other moves.
2. A pose is drawn by choosing a cell with probability
   ``w_k ∝ exp(L_c(centre_k))`` and then uniformly inside it, so its density
   is piecewise constant,

       q(theta) = w_k / V_cell   for theta in cell k,

   and is known everywhere, which is what an independence
   Metropolis-Hastings move needs: accepting ``theta'`` in place of
   ``theta`` with probability ``min(1, pi(theta') q(theta) / (pi(theta) q(theta')))``
   leaves the posterior ``pi`` invariant whatever ``q`` is.

Because ``q`` follows the contact likelihood, the first (contact-only)
stage of a delayed-acceptance move passes often (about half to three
quarters of moves between two draws of ``q`` with 8 to 64 contacts), and
the free readings decide.

Recommended import::

    from ergoloc.localization.pose_grid import PoseGridProposal
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.prior import BoxPrior
from ergoloc.world.transform import wrap_angle

_TWO_PI = 2.0 * np.pi


class PoseGridProposal:
    """Independence proposal over ``theta = (t_x, t_y, phi)`` on a grid of prior cells.

    Parameters
    ----------
    prior : BoxPrior
        Its box is gridded; its ``contains`` masks cells (centre test).
    shape : tuple of int
        Cells ``(n_x, n_y, n_phi)``, each >= 1.
    max_contacts : int
        Most contact entries of the history scored (>= 1).

    Attributes
    ----------
    available : bool
        Whether :meth:`fit` left some cell with mass.
    """

    def __init__(self, prior: BoxPrior, shape, max_contacts: int = 64):
        cells = tuple(int(n) for n in shape)
        if len(cells) != 3 or min(cells) < 1:
            raise ValueError(f"shape: must be 3 cell counts >= 1, got {shape!r}")
        if int(max_contacts) < 1:
            raise ValueError(f"max_contacts: must be >= 1, got {max_contacts}")
        self.prior = prior
        self.shape = cells
        self.max_contacts = int(max_contacts)
        width = np.r_[prior.upper[:2] - prior.lower[:2], prior.angle_width]
        self._lower = prior.lower.copy()
        self._cell = width / np.asarray(cells, dtype=float)
        self._log_volume = float(np.sum(np.log(self._cell)))
        axes = [self._lower[d] + (np.arange(cells[d]) + 0.5) * self._cell[d] for d in range(3)]
        self._centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        self._centres[:, 2] = wrap_angle(self._centres[:, 2])
        self._inside = prior.contains(self._centres)
        self._log_w = np.full(int(np.prod(cells)), -np.inf)
        self.available = False

    def centres(self) -> np.ndarray:
        """Cell centres, shape (n_x * n_y * n_phi, 3), C order over (x, y, phi) (a copy)."""
        return self._centres.copy()

    def fit(self, likelihood: ContactLikelihood, points, counts,
            rng: np.random.Generator) -> PoseGridProposal:
        """Score the cells with the contact readings at ``points (N, 2)``.

        Parameters
        ----------
        likelihood : ContactLikelihood
        points : array_like, shape (N, 2)
            Search-space positions of contact entries (N may be 0: no mass).
        counts : array_like, shape (N,)
            Multiplicity of each entry.
        rng : numpy.random.Generator
            Chooses the subset when ``N > max_contacts``.

        Returns
        -------
        self
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        c = np.asarray(counts, dtype=float).reshape(-1)
        if c.shape[0] != pts.shape[0]:
            raise ValueError(f"counts: must have {pts.shape[0]} entries, got {c.shape[0]}")
        self._log_w = np.full(self._log_w.shape, -np.inf)
        self.available = False
        if pts.shape[0] == 0:
            return self
        if pts.shape[0] > self.max_contacts:
            pick = rng.choice(pts.shape[0], size=self.max_contacts, replace=False)
            pts, c = pts[pick], c[pick]
        centres, inside = self._centres, self._inside
        if not np.any(inside):
            return self
        ll = likelihood.log_likelihood(centres[inside], pts, np.ones(pts.shape[0]), c)
        ll = np.where(np.isfinite(ll), ll, -np.inf)
        if not np.any(np.isfinite(ll)):
            return self
        log_w = np.full(centres.shape[0], -np.inf)
        log_w[inside] = ll - np.max(ll)
        self._log_w = log_w - np.log(np.sum(np.exp(log_w)))
        self.available = True
        return self

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` poses and their log densities, shapes (n, 3) and (n,).

        Raises
        ------
        ValueError
            If :meth:`fit` left no cell with mass.
        """
        if not self.available:
            raise ValueError("fit: no cell has mass (no contact readings scored yet)")
        k = rng.choice(self._log_w.size, size=n, p=np.exp(self._log_w))
        index = np.stack(np.unravel_index(k, self.shape), axis=1)
        theta = self._lower + (index + rng.random((n, 3))) * self._cell
        theta[:, 2] = wrap_angle(theta[:, 2])
        return theta, self._log_w[k] - self._log_volume

    def log_density(self, theta) -> np.ndarray:
        """``log q(theta)`` for poses (P, 3); ``-inf`` outside the box or in a massless cell."""
        th = np.asarray(theta, dtype=float).reshape(-1, 3)
        rel = th - self._lower
        rel[:, 2] = np.mod(rel[:, 2], _TWO_PI)
        index = np.floor(rel / self._cell).astype(np.intp)
        span = np.r_[self.prior.upper[:2] - self.prior.lower[:2], self.prior.angle_width]
        ok = np.all((rel >= 0) & (rel <= span), axis=1)
        index = np.minimum(np.maximum(index, 0), np.asarray(self.shape) - 1)
        flat = np.ravel_multi_index(tuple(index.T), self.shape)
        return np.where(ok, self._log_w[flat] - self._log_volume, -np.inf)
