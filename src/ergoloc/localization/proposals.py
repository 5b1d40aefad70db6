"""Contact-set proposals: poses that put a contact on a likely-contact part of the model.

After a reading ``y = 1`` at the search-space point ``s_W`` the posterior
lives near the set of poses with ``p(g(theta)^{-1} s_W)`` large (the
contact manifold of Koval et al.'s manifold particle filter, cited in paper
Sec. VI-B).  Blind random-walk moves rarely land there, so poses are drawn
on it directly:

1. a model-frame point ``s_bar`` from the piecewise-constant density
   ``q_s(s_bar) = p_cell / (sum_cells p_cell * A_cell)`` of the model's p
   grid (cell chosen with probability proportional to p, then uniform in
   the cell; ``p`` clipped below at 0);
2. an angle ``phi`` (uniform on the prior arc, or supplied by the caller);
3. the translation that maps ``s_bar`` onto the contact,
   ``t = s_W - R(phi) (s_bar - c_P)``.

For fixed ``phi`` the map ``s_bar -> t`` is a rigid motion (unit Jacobian),
so the density of the drawn pose is exactly

    q(theta) = q_phi(phi) * q_s(g(theta)^{-1} s_W),

which is what makes these proposals usable inside Metropolis-Hastings
moves and importance weights (see :mod:`ergoloc.localization.particle_filter`).

In 3-D the angle is a rotation ``R`` (uniform over the prior's rotations
with respect to the Haar measure, or supplied by the caller as
quaternions), ``t = s_W - R (s_bar - c_P)``, and the density is
``q(theta) = q_R(R) q_s(g(theta)^{-1} s_W)`` in the measure of
:mod:`ergoloc.localization.prior3` (Lebesgue in ``t`` times the Haar
probability in ``R``).

Recommended import::

    from ergoloc.localization.proposals import ContactProposal
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.measurement import check_model, model_dim
from ergoloc.localization.prior import BoxPrior
from ergoloc.world import transform, transform3


class ContactProposal:
    """Sampler and density of poses on the contact set of one contact point.

    Parameters
    ----------
    model : object
        Measurement model with a ``values`` p grid (image convention) over
        ``[lower, upper]`` and a ``centre``.
    prior : BoxPrior or SE3Prior
        Supplies the angle arc (the rotations in 3-D) for globally drawn angles.
    """

    def __init__(self, model, prior: BoxPrior):
        check_model(model, need_grid=True)
        self.dim = model_dim(model)
        self._inverse = transform.inverse if self.dim == 2 else transform3.inverse
        values = np.clip(np.nan_to_num(np.asarray(model.values, dtype=float), nan=0.0), 0.0, None)
        self.lower = np.asarray(model.lower, dtype=float)
        self.upper = np.asarray(model.upper, dtype=float)
        self.centre = np.asarray(model.centre, dtype=float)
        self.prior = prior
        self._shape = values.shape
        self._cell = (self.upper - self.lower) / np.array(values.shape[::-1], dtype=float)
        total = float(np.sum(values))
        self.available = total > 0.0
        flat = values.reshape(-1)
        self._cdf = np.cumsum(flat) / total if self.available else np.zeros_like(flat)
        if self.available:
            self._cdf[np.flatnonzero(flat)[-1]:] = 1.0
        area = float(np.prod(self._cell))
        with np.errstate(divide="ignore"):
            self._log_q = np.log(flat / (total * area)) if self.available else np.full_like(
                flat, -np.inf)

    def sample_model_points(self, n: int,
                            rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` model-frame points from ``q_s``.

        Returns
        -------
        points : ndarray, shape (n, v)
        log_q_s : ndarray, shape (n,)
            ``log q_s`` at the points (the log density of their cells).
        """
        if not self.available:
            raise ValueError("model: values has no positive entry; no contact proposals")
        cells = np.minimum(np.searchsorted(self._cdf, rng.random(n), side="right"),
                           self._cdf.size - 1)
        index = np.stack(np.unravel_index(cells, self._shape)[::-1], axis=1)
        frac = rng.random((n, self.dim))
        return self.lower + (index + frac) * self._cell, self._log_q[cells]

    def sample(self, contact, n: int, rng: np.random.Generator,
               phi=None) -> tuple[np.ndarray, np.ndarray]:
        """Poses putting ``contact`` on model points drawn from ``q_s``.

        Parameters
        ----------
        contact : array_like, shape (v,)
            Search-space position of the contact reading.
        n : int
        rng : numpy.random.Generator
        phi : array_like, shape (n,) or (n, 4), optional
            Angles to use (in 3-D rotations as unit quaternions); default
            uniform on the prior arc (the prior's rotations), drawn first.

        Returns
        -------
        theta : ndarray, shape (n, 3) or (n, 6)
            May lie outside the prior box (callers reject those).
        log_q_s : ndarray, shape (n,)
            ``log q_s`` of the drawn model points (finite).
        """
        if self.dim == 3:
            return self._sample_se3(contact, n, rng, phi)
        angles = self.prior.sample_angle(n, rng) if phi is None else np.asarray(phi, dtype=float)
        s_bar, log_q_s = self.sample_model_points(n, rng)
        d = s_bar - self.centre
        c, s = np.cos(angles), np.sin(angles)
        out = np.empty((n, 3))
        out[:, 0] = contact[0] - (c * d[:, 0] - s * d[:, 1])
        out[:, 1] = contact[1] - (s * d[:, 0] + c * d[:, 1])
        out[:, 2] = angles
        return out, log_q_s

    def _sample_se3(self, contact, n: int, rng: np.random.Generator,
                    rotations=None) -> tuple[np.ndarray, np.ndarray]:
        q = self.prior.sample_rotation(n, rng) if rotations is None else rotations
        s_bar, log_q_s = self.sample_model_points(n, rng)
        rot = transform3.rotation_matrix(q)
        t = np.asarray(contact, dtype=float) - np.einsum("nij,nj->ni", rot, s_bar - self.centre)
        return np.column_stack([t, transform3.rotvec_from_quaternion(q)]), log_q_s

    def log_point_density(self, theta, contact) -> np.ndarray:
        """``log q_s(g(theta)^{-1} contact)``, ``-inf`` off the p > 0 cells; shape (P,)."""
        s_bar = self._inverse(np.asarray(theta, dtype=float),
                              np.asarray(contact, dtype=float)[None], self.centre)[:, 0]
        inside = np.all((s_bar >= self.lower) & (s_bar <= self.upper), axis=1)
        idx = np.floor((s_bar - self.lower) / self._cell).astype(np.int64)
        cell = np.ravel_multi_index(tuple(np.clip(idx[:, d], 0, self._shape[-1 - d] - 1)
                                          for d in range(self.dim))[::-1], self._shape)
        return np.where(inside, self._log_q[cell], -np.inf)

    def log_density(self, theta, contact) -> np.ndarray:
        """Log density of :meth:`sample` with prior-arc angles (prior rotations), shape (P,)."""
        th = np.asarray(theta, dtype=float)
        if self.dim == 3:
            return self.prior.log_rotation_pdf(th) + self.log_point_density(th, contact)
        on_arc = self.prior.contains_angle(th[:, 2])
        log_qphi = np.where(on_arc, -np.log(self.prior.angle_width), -np.inf)
        return log_qphi + self.log_point_density(th, contact)
