"""Cosine basis on a box and the Fourier coefficients of a target (paper Eq. 3-4).

On the box ``[l, u] subset R^v`` with side lengths ``L_i = u_i - l_i`` the
basis functions are

    F_k(x) = (1/h_k) prod_i cos(k_i pi (x_i - l_i) / L_i),   k in {0..K-1}^v,

with ``h_k = sqrt(prod_i L_i eps_i)``, ``eps_i = 1`` for ``k_i = 0`` and ``1/2``
otherwise, which makes the ``F_k`` orthonormal on the box.  Frequencies are
weighted by ``Lambda_k = (1 + ||k||^2)^(-(v+1)/2)``.

The coefficients of a target density ``phi`` are ``phi_k = int phi F_k ds``
(Eq. 4) with ``phi`` normalized to integrate to one.  They are computed from a
density sampled on a cell-centred grid (midpoint quadrature, image convention
of :mod:`ergoloc.grids`), from weighted samples (Monte Carlo) or from a
callable evaluated on a grid.

Because ``F_k`` is a product of 1-D cosines, every evaluation builds one
table of ``K`` cosines per coordinate and forms their outer product; the
coefficient index is C-ordered over ``(k_1, ..., k_v)`` (``k_1`` slowest).

Recommended import::

    from ergoloc.ergodic import CosineBasis
"""

from __future__ import annotations

import string
from collections.abc import Callable

import numpy as np

from ergoloc.grids import as_box, cell_centres, grid_points
from ergoloc.validation import check_array, check_integer, check_weights


def _outer_rows(tables: list[np.ndarray]) -> np.ndarray:
    """Row-wise outer product of ``(N, K)`` tables, flattened to ``(N, K^len)``."""
    out = tables[0]
    for t in tables[1:]:
        out = (out[:, :, None] * t[:, None, :]).reshape(out.shape[0], -1)
    return out


class CosineBasis:
    """Orthonormal cosine basis with ``n_coeffs`` frequencies per coordinate.

    Parameters
    ----------
    lower, upper : array_like, shape (v,)
        Box bounds, ``lower < upper`` on every axis.
    n_coeffs : int
        Number of frequencies ``K`` per coordinate (``k_i = 0..K-1``); the
        basis has ``K^v`` functions.

    Attributes
    ----------
    lower, upper : ndarray, shape (v,)
    dim : int
        ``v``.
    n_coeffs : int
        ``K``.
    size : int
        Number of basis functions ``n = K^v``.
    k : ndarray of int, shape (n, v)
        Frequency vectors.
    hk : ndarray, shape (n,)
        Normalization factors.
    lambda_k : ndarray, shape (n,)
        Sobolev weights ``(1 + ||k||^2)^(-(v+1)/2)``.
    """

    def __init__(self, lower, upper, n_coeffs: int = 10):
        self.lower, self.upper = as_box(lower, upper)
        check_integer("n_coeffs", n_coeffs, 1)
        self.dim = self.lower.size
        self.n_coeffs = int(n_coeffs)
        self.size = self.n_coeffs ** self.dim
        side = self.upper - self.lower
        self.k = np.indices((self.n_coeffs,) * self.dim).reshape(self.dim, -1).T
        eps = np.where(self.k == 0, 1.0, 0.5)
        self.hk = np.sqrt(np.prod(side * eps, axis=1))
        self.lambda_k = (1.0 + np.sum(self.k**2, axis=1)) ** (-(self.dim + 1) / 2.0)
        # omega[d, i] = i pi / L_d: angular frequencies of coordinate d.
        self._omega = np.pi * np.arange(self.n_coeffs)[None, :] / side[:, None]
        self._neg_omega = -self._omega
        self._inv_hk = 1.0 / self.hk

    # --- evaluation -------------------------------------------------------------------------
    def _points(self, x) -> np.ndarray:
        pts = np.asarray(x, dtype=float)
        if pts.ndim == 1:
            pts = pts[None, :]
        if pts.ndim != 2 or pts.shape[1] != self.dim:
            raise ValueError(f"x: must have shape (N, {self.dim}), got {np.shape(x)}")
        return pts

    def _angles(self, pts: np.ndarray) -> np.ndarray:
        """``omega_d,i (x_d - l_d)``, shape ``(N, v, K)``."""
        return (pts - self.lower)[:, :, None] * self._omega[None]

    def evaluate(self, x) -> np.ndarray:
        """Basis functions at points.

        Parameters
        ----------
        x : array_like, shape (N, v) or (v,)

        Returns
        -------
        ndarray, shape (N, n)
        """
        cos = np.cos(self._angles(self._points(x)))
        return _outer_rows([cos[:, d] for d in range(self.dim)]) * self._inv_hk

    def evaluate_with_gradient(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Basis functions and their spatial gradients at points.

        Parameters
        ----------
        x : array_like, shape (N, v) or (v,)

        Returns
        -------
        values : ndarray, shape (N, n)
        gradient : ndarray, shape (N, n, v)
            ``gradient[p, k, d] = dF_k/dx_d`` at point ``p``.
        """
        ang = self._angles(self._points(x))
        cos = np.cos(ang)
        dcos = -np.sin(ang) * self._omega[None]
        tables = [cos[:, d] for d in range(self.dim)]
        values = _outer_rows(tables) * self._inv_hk
        grad = np.stack([_outer_rows(tables[:d] + [dcos[:, d]] + tables[d + 1:])
                         for d in range(self.dim)], axis=2)
        return values, grad * self._inv_hk[None, :, None]

    def weighted_sum(self, x, weights) -> np.ndarray:
        """``sum_p w_p F_k(x_p)`` without forming the matrix of values.

        The sum over the ``N`` points is the product of the per-coordinate
        cosine tables, so it costs one matrix product per batch entry.

        Parameters
        ----------
        x : array_like, shape (..., N, v)
            Points; leading axes are batch axes.
        weights : ndarray, shape (N,)

        Returns
        -------
        ndarray, shape (..., n)
        """
        pts = np.asarray(x, dtype=float)
        if pts.ndim < 2 or pts.shape[-1] != self.dim:
            raise ValueError(f"x: must have shape (..., N, {self.dim}), got {pts.shape}")
        cos = np.cos((pts - self.lower)[..., None] * self._omega)
        head = cos[..., 0, :] * weights[:, None]
        for d in range(1, self.dim - 1):
            head = (head[..., :, None] * cos[..., d, None, :]).reshape(
                *head.shape[:-1], head.shape[-1] * self.n_coeffs)
        if self.dim == 1:
            return head.sum(axis=-2) * self._inv_hk
        total = np.swapaxes(head, -1, -2) @ cos[..., -1, :]
        return total.reshape(*total.shape[:-2], self.size) * self._inv_hk

    def series_gradient(self, coeffs, x) -> np.ndarray:
        """Gradient of the series ``sum_k coeffs_k F_k`` at points.

        Contracts the coefficient tensor with the per-coordinate cosine tables
        (one of them differentiated) instead of forming ``(N, n, v)`` gradients.

        Parameters
        ----------
        coeffs : ndarray, shape (n,)
        x : array_like, shape (N, v) or (v,)

        Returns
        -------
        ndarray, shape (N, v)
        """
        ang = self._angles(self._points(x))
        cos = np.cos(ang)
        dcos = np.sin(ang) * self._neg_omega
        weights = (np.asarray(coeffs, dtype=float) * self._inv_hk).reshape(self.n_coeffs, -1)
        n_pts, k = ang.shape[0], self.n_coeffs
        out = np.empty((n_pts, self.dim))
        for d in range(self.dim):
            tables = [dcos[:, a] if a == d else cos[:, a] for a in range(self.dim)]
            acc = tables[0] @ weights
            for table in tables[1:]:
                acc = (acc.reshape(n_pts, k, -1) * table[:, :, None]).sum(axis=1)
            out[:, d] = acc.reshape(n_pts)
        return out

    def gradient(self, x) -> np.ndarray:
        """Spatial gradients ``dF_k/dx``, shape ``(N, n, v)``."""
        return self.evaluate_with_gradient(x)[1]

    def reconstruct(self, coeffs, x) -> np.ndarray:
        """Truncated series ``sum_k coeffs_k F_k(x)`` at points, shape ``(N,)``."""
        c = self._coeffs(coeffs, "coeffs")
        return self.evaluate(x) @ c

    def _coeffs(self, coeffs, name: str) -> np.ndarray:
        c = np.asarray(coeffs, dtype=float)
        if c.shape != (self.size,):
            raise ValueError(f"{name}: must have shape ({self.size},), got {c.shape}")
        return c

    # --- coefficients of a target -----------------------------------------------------------
    def coefficients_from_grid(self, values) -> np.ndarray:
        """``phi_k`` of a density sampled at cell centres (Eq. 4, midpoint rule).

        Parameters
        ----------
        values : array_like, shape (n_{v-1}, ..., n_0)
            Non-negative density samples in the image convention of
            :mod:`ergoloc.grids` (axis 0 along the last coordinate).  The
            density is normalized to integrate to one over the box.

        Returns
        -------
        ndarray, shape (n,)

        Raises
        ------
        ValueError
            If the array has the wrong rank, is not finite, has a negative
            entry or sums to zero.
        """
        vals = np.asarray(values, dtype=float)
        if vals.ndim != self.dim:
            raise ValueError(f"values: must be a {self.dim}-D array, got {vals.ndim}-D")
        if vals.size == 0 or not np.all(np.isfinite(vals)):
            raise ValueError("values: must be a non-empty array of finite numbers")
        if np.any(vals < 0):
            raise ValueError(f"values: must be non-negative, minimum is {vals.min()}")
        total = vals.sum()
        if total <= 0:
            raise ValueError("values: must not be all zero")
        # tables[d]: (n_d, K) cosines along coordinate d at its cell centres.
        tables = []
        for d in range(self.dim):
            n_d = vals.shape[self.dim - 1 - d]
            centres = cell_centres(self.lower[d], self.upper[d], n_d)
            tables.append(np.cos((centres - self.lower[d])[:, None] * self._omega[d][None]))
        letters = string.ascii_letters
        grid_sub = "".join(letters[self.dim - 1 - a] for a in range(self.dim))
        table_subs = [letters[d] + letters[26 + d] for d in range(self.dim)]
        out_sub = "".join(letters[26 + d] for d in range(self.dim))
        spec = f"{grid_sub},{','.join(table_subs)}->{out_sub}"
        proj = np.einsum(spec, vals, *tables, optimize=True).reshape(-1)
        return proj * self._inv_hk / total

    def coefficients_from_samples(self, points, weights=None) -> np.ndarray:
        """``phi_k`` of a weighted sample set (Monte Carlo estimate of Eq. 4).

        Parameters
        ----------
        points : array_like, shape (N, v)
            Samples inside the box.
        weights : array_like, shape (N,), optional
            Non-negative weights, not all zero (equal weights if omitted).

        Returns
        -------
        ndarray, shape (n,)
            ``sum_i w_i F_k(x_i) / sum_i w_i``.
        """
        pts = self._points(points)
        if pts.shape[0] == 0:
            raise ValueError("points: must contain at least one sample")
        check_array("points", pts)
        if np.any(pts < self.lower) or np.any(pts > self.upper):
            raise ValueError("points: must lie inside the box [lower, upper]")
        if weights is None:
            w = np.full(pts.shape[0], 1.0 / pts.shape[0])
        else:
            w = check_weights("weights", weights, pts.shape[0])
            w = w / w.sum()
        return self.weighted_sum(pts, w)

    def default_grid_shape(self) -> tuple[int, ...]:
        """Quadrature grid used by :meth:`coefficients_from_callable`: ``10 K`` cells per axis."""
        return (10 * self.n_coeffs,) * self.dim

    def coefficients_from_callable(self, fn: Callable[[np.ndarray], np.ndarray],
                                   shape=None) -> np.ndarray:
        """``phi_k`` of a density given as a function of points.

        Parameters
        ----------
        fn : callable
            Maps points of shape ``(M, v)`` to non-negative values ``(M,)``.
        shape : sequence of int, optional
            Quadrature grid in the image convention; default
            :meth:`default_grid_shape`.

        Returns
        -------
        ndarray, shape (n,)
        """
        shape = self.default_grid_shape() if shape is None else tuple(int(s) for s in shape)
        pts = grid_points(self.lower, self.upper, shape)
        vals = np.asarray(fn(pts), dtype=float)
        if vals.shape != (pts.shape[0],):
            raise ValueError(f"fn: must return shape ({pts.shape[0]},), got {vals.shape}")
        return self.coefficients_from_grid(vals.reshape(shape))

    def uniform_coefficients(self) -> np.ndarray:
        """``phi_k`` of the uniform density on the box, shape ``(n,)``."""
        phik = np.zeros(self.size)
        phik[0] = 1.0 / self.hk[0]
        return phik
