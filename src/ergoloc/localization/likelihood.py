"""Reading likelihood p(y | theta, x) of a moved environment (paper Sec. VI-B).

The frozen model gives p(s_bar) = p(y = 1 | s_bar) in its own frame P.  A
reading ``y`` taken at the search-space point ``x`` under the transform
``g(theta)`` sees the model at ``s_bar = g(theta)^{-1} x``
(:func:`ergoloc.world.transform.inverse`).  The sensor's noise rates are
folded in,

    P(y = 1 | theta, x) = fp + (1 - fp - fn) p(g(theta)^{-1} x),

with ``fp`` the false-positive and ``fn`` the false-negative rate; outside
the model domain ``p = 0`` (free space), so ``P(y = 1) = fp`` there.  So
that one reading can never rule a pose out completely (a learned model is
never exactly right), the probability of the observed reading is clipped
to ``[eps, 1 - eps]``; a reading at the floor ``log(eps)`` is "impossible"
for that pose.  This is the likelihood of the Bayes update of paper Eq. 9.

A reading history is summed as ``sum_n c_n log p(y_n | theta, x_n)`` with
optional integer multiplicities ``c_n`` (see
:class:`ergoloc.localization.history.MeasurementHistory`).  Evaluation runs
in blocks of at most ``max_block`` (pose, point) pairs to bound memory; on a
:class:`~ergoloc.models.grid.GridModel` it runs in a compiled loop when
the extra ``fast`` is installed (:mod:`ergoloc.localization.backends`).

The moved model's dimension follows the model's: a 2-D model is moved in
SE(2) with poses ``(t_x, t_y, phi)`` (:mod:`ergoloc.world.transform`), a 3-D
model in SE(3) with poses ``(t, r)``, ``r`` a rotation vector
(:mod:`ergoloc.world.transform3`).

Recommended import::

    from ergoloc.localization.likelihood import ContactLikelihood
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.backends import PARALLEL_WORK, compiled, use_compiled
from ergoloc.localization.measurement import check_model, model_dim, model_probability
from ergoloc.models.base import check_points
from ergoloc.models.grid import GridModel
from ergoloc.noise import RATE_FLOOR, contact_gain, reading_probability
from ergoloc.validation import check_integer, check_interval, check_noise_rates
from ergoloc.world import transform, transform3

#: Per model dimension v: the pose dimension k and ``g(theta)^{-1} s``.
POSE_MAPS = {2: (3, transform.inverse), 3: (6, transform3.inverse)}


def _as_array(name: str, value, width: int, rows: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name}: must have shape ({rows}, {width}), got {arr.shape}")
    return arr


def as_readings(readings, n: int) -> np.ndarray:
    """Validate binary readings and return them as a bool array of shape (n,)."""
    r = np.asarray(readings)
    if r.shape != (n,):
        raise ValueError(f"readings: must have shape ({n},), got {r.shape}")
    if r.size and not np.all((r == 0) | (r == 1)):
        raise ValueError("readings: must be 0 or 1")
    return r.astype(bool)


class ContactLikelihood:
    """Likelihood of binary contact readings under a moved frozen model.

    Parameters
    ----------
    model : object
        Measurement model in its frame P (see
        :mod:`ergoloc.localization.measurement`).
    false_positive : float
        P(y = 1 | free space), in ``[0, 1)``.
    false_negative : float
        P(y = 0 | contact), in ``[0, 1)``; ``false_positive + false_negative < 1``.
    eps : float
        Clip level in ``(0, 0.5)``: a reading's probability is kept in
        ``[eps, 1 - eps]``; default :data:`ergoloc.noise.RATE_FLOOR`.
    max_block : int
        Largest number of (pose, point) pairs evaluated at once (>= 1).
    backend : {"auto", "numpy", "numba"}
        Implementation of :meth:`log_prob` and :meth:`log_likelihood` on a
        :class:`~ergoloc.models.grid.GridModel` (other models always use
        numpy); see :mod:`ergoloc.localization.backends`.

    Attributes
    ----------
    dim : int
        Dimension v of the model and of the search-space points (2 or 3).
    pose_dim : int
        Dimension k of a pose theta: 3 in SE(2), 6 in SE(3).
    """

    def __init__(self, model, false_positive: float = 0.0, false_negative: float = 0.0,
                 eps: float = RATE_FLOOR, max_block: int = 1 << 14, backend: str = "auto"):
        check_model(model)
        self.false_positive, self.false_negative = check_noise_rates(false_positive,
                                                                     false_negative)
        self.eps = check_interval("eps", eps, 0.0, 0.5, closed="neither")
        self.max_block = check_integer("max_block", max_block, 1)
        self.model = model
        self.dim = model_dim(model)
        self.pose_dim, self._inverse = POSE_MAPS[self.dim]
        self.centre = np.asarray(model.centre, dtype=float)
        self.backend = backend
        self._compiled = use_compiled(backend) and isinstance(model, GridModel)
        self._suffix = "" if self.dim == 2 else "3"

    @property
    def log_floor(self) -> float:
        """``log(eps)``: the log-probability of a reading the pose rules out."""
        return float(np.log(self.eps))

    def ruled_out(self, log_p: np.ndarray) -> bool:
        """Whether a reading is ruled out by every pose: its column of ``log_p``
        (:meth:`log_prob`, shape (P, N)) at :attr:`log_floor` (or NaN) throughout."""
        valid = np.where(np.isnan(log_p), -np.inf, log_p)
        return bool(log_p.shape[1] and np.any(np.max(valid, axis=0) <= self.log_floor + 1e-9))

    def _blocks(self, n_theta: int, n_points: int):
        """Yield (theta slice, point slice) pairs covering all pairs in bounded blocks."""
        rows = max(1, self.max_block // max(n_points, 1))
        cols = max(1, min(n_points, self.max_block))
        for i in range(0, n_theta, rows):
            for j in range(0, n_points, cols):
                yield slice(i, min(i + rows, n_theta)), slice(j, min(j + cols, n_points))

    @property
    def gain(self) -> float:
        """``1 - fp - fn``, the derivative of :meth:`noisy_contact` in ``p``."""
        return contact_gain(self.false_positive, self.false_negative)

    @property
    def uses_compiled(self) -> bool:
        """Whether the compiled kernels evaluate this likelihood (grid model, numba)."""
        return self._compiled

    def noisy_contact(self, p) -> np.ndarray:
        """P(y = 1) of the noisy sensor where the model says ``p``: ``fp + (1 - fp - fn) p``."""
        return reading_probability(p, self.false_positive, self.false_negative)

    def reading_log_prob(self, p, reading: bool) -> np.ndarray:
        """``log P(y = reading)`` where the model says ``p`` (clipped to ``[eps, 1 - eps]``).

        Monotone in ``p``: increasing for a contact, decreasing for a free reading.
        """
        p1 = self.noisy_contact(np.asarray(p, dtype=float))
        return np.log(np.clip(p1 if reading else 1.0 - p1, self.eps, 1.0 - self.eps))

    def kernel_poses(self, th: np.ndarray) -> tuple:
        """Poses as the compiled kernels take them: with their cos and sin (SE(2)), alone
        (SE(3): the kernels compute the rotation matrices)."""
        if self.dim == 3:
            return (np.ascontiguousarray(th),)
        return (th, np.cos(th[:, 2]), np.sin(th[:, 2]))

    def kernel(self, name: str):
        """The compiled kernel ``name`` of this likelihood's dimension."""
        return compiled(name + self._suffix)

    def _kernel_args(self, th: np.ndarray, pts: np.ndarray) -> tuple:
        """Leading arguments of the compiled kernels: poses (:meth:`kernel_poses`), points."""
        check_points(pts, self.dim)
        return (*self.kernel_poses(th), pts)

    def _kernel_model(self) -> tuple:
        """Trailing arguments of the compiled kernels: the model grid and the noise."""
        m = self.model
        return (m.values, m.lower, m.upper, self.centre, self.false_positive, self.gain, self.eps)

    def to_model(self, theta, points) -> np.ndarray:
        """``s_bar = g(theta)^{-1} s`` for poses ``(P, k)`` and points ``(N, v)``: (P, N, v)."""
        return self._inverse(theta, points, self.centre)

    def pullback(self, theta, points, model_points, vectors) -> np.ndarray:
        """``J^T v`` with ``J = d s_bar / d theta`` (v x k; SE(3): in the local
        parametrization of :mod:`ergoloc.world.transform3`).

        Parameters
        ----------
        theta : ndarray, shape (P, k)
        points : ndarray, shape (N, v)
            Search-space points s.
        model_points : ndarray, shape (P, N, v)
            Their images ``s_bar = g(theta)^{-1} s`` (:meth:`to_model`).
        vectors : ndarray, shape (P, N, v)
            Model-frame vectors ``v`` at ``s_bar``.

        Returns
        -------
        ndarray, shape (P, N, k)
        """
        if self.dim == 3:
            return transform3.inverse_jacobian_transpose(theta, model_points - self.centre,
                                                         vectors)
        jac = transform.inverse_jacobian(theta, points, self.centre)
        return jac[..., 0, :] * vectors[..., 0:1] + jac[..., 1, :] * vectors[..., 1:2]

    def _as_theta(self, theta) -> np.ndarray:
        return _as_array("theta", theta, self.pose_dim, "P")

    def _as_points(self, points) -> np.ndarray:
        return _as_array("points", points, self.dim, "N")

    def _contact_block(self, theta: np.ndarray, points: np.ndarray) -> np.ndarray:
        return self.noisy_contact(model_probability(self.model, self.to_model(theta, points)))

    def prob_contact(self, theta, points) -> np.ndarray:
        """P(y = 1 | theta, x), clipped to ``[eps, 1 - eps]``.

        Parameters
        ----------
        theta : array_like, shape (P, k)
        points : array_like, shape (N, v)
            Search-space points x.

        Returns
        -------
        ndarray, shape (P, N)
        """
        th, pts = self._as_theta(theta), self._as_points(points)
        out = np.empty((th.shape[0], pts.shape[0]))
        for rows, cols in self._blocks(th.shape[0], pts.shape[0]):
            out[rows, cols] = self._contact_block(th[rows], pts[cols])
        return np.clip(out, self.eps, 1.0 - self.eps)

    def log_prob(self, theta, points, readings) -> np.ndarray:
        """Per-reading log p(y_n | theta_i, x_n).

        Parameters
        ----------
        theta : array_like, shape (P, k)
        points : array_like, shape (N, v)
        readings : array_like of {0, 1}, shape (N,)

        Returns
        -------
        ndarray, shape (P, N)
            Values in ``[log(eps), log(1 - eps)]`` (NaN only if the model returns NaN).
        """
        th, pts = self._as_theta(theta), self._as_points(points)
        y = as_readings(readings, pts.shape[0])
        if self._compiled:
            return self.kernel("log_prob")(*self._kernel_args(th, pts), y, *self._kernel_model())
        out = np.empty((th.shape[0], pts.shape[0]))
        for rows, cols in self._blocks(th.shape[0], pts.shape[0]):
            p1 = self._contact_block(th[rows], pts[cols])
            out[rows, cols] = np.where(y[cols], p1, 1.0 - p1)
        return np.log(np.clip(out, self.eps, 1.0 - self.eps))

    def log_likelihood(self, theta, points, readings, counts=None) -> np.ndarray:
        """Log-likelihood of a batch of readings, ``sum_n c_n log p(y_n | theta, x_n)``.

        Parameters
        ----------
        theta : array_like, shape (P, k)
        points : array_like, shape (N, v)
        readings : array_like of {0, 1}, shape (N,)
        counts : array_like of int, shape (N,), optional
            Multiplicity ``c_n >= 0`` of each reading (default 1).

        Returns
        -------
        ndarray, shape (P,)
        """
        th, pts = self._as_theta(theta), self._as_points(points)
        y = as_readings(readings, pts.shape[0])
        if counts is None:
            c = np.ones(pts.shape[0])
        else:
            c = np.asarray(counts, dtype=float)
            if c.shape != (pts.shape[0],) or np.any(c < 0):
                raise ValueError(f"counts: must be {pts.shape[0]} non-negative numbers")
        if self._compiled:
            kernel = ("log_likelihood" if th.shape[0] * pts.shape[0] >= PARALLEL_WORK
                      else "log_likelihood_serial")
            return self.kernel(kernel)(*self._kernel_args(th, pts), y, c, *self._kernel_model())
        out = np.zeros(th.shape[0])
        for rows, cols in self._blocks(th.shape[0], pts.shape[0]):
            p1 = self._contact_block(th[rows], pts[cols])
            q = np.clip(np.where(y[cols], p1, 1.0 - p1), self.eps, 1.0 - self.eps)
            out[rows] += np.log(q) @ c[cols]
        return out
