"""Online kernel-smoothed contact rate on a grid with a Beta prior (paper Sec. V-A).

A fast alternative to the SVM (the paper's "density estimators") for the
loop of Algorithm 2: every sample ``(s_i, y_i)`` increments two per-cell
counters on a cell-centred grid over the box (image convention,
:mod:`ergoloc.grids`), ``n_c`` samples and ``k_c`` contacts, in O(1).  At
prediction the counters are smoothed with a Gaussian of
standard deviation ``h = bandwidth`` (domain units) whose weights have unit
peak, so the smoothed values are Gaussian-weighted sample counts
(resolution-independent):

    N(s) = sum_i exp(-||s - s_i||^2 / (2 h^2)),    K(s) = sum_i y_i exp(...),

(with each sample at its cell centre), and the contact likelihood is the
posterior mean of a Beta(a, b) prior updated by these pseudo-counts,

    p(y = 1 | s) = (a + K(s)) / (a + b + N(s)).

Smoothing pads with zeros outside the box (``mode="constant"``): there are no
samples outside, and replicating edge cells (``mode="nearest"``) would count
samples near a wall several times.  The gradient is analytic,

    dp/ds = (dK/ds (a + b + N) - (a + K) dN/ds) / (a + b + N)^2,

with ``dK/ds``, ``dN/ds`` from derivative-of-Gaussian filters.  Both the p grid
and the gradient grid are interpolated multilinearly to arbitrary points
(:mod:`ergoloc.models.interp`; clamped in the outer half cell).  Query points
outside the box raise ``ValueError``.

Degenerate data: while all samples seen share one label (or none were seen)
the model predicts the constant ``(a + k) / (a + b + n)`` (global Beta
posterior mean) with zero gradient.

Recommended import::

    from ergoloc.models.kernel import KernelContactModel
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np
from scipy.ndimage import gaussian_filter

from ergoloc.grids import as_box
from ergoloc.models.base import CLASSES, ContactModel, check_samples
from ergoloc.models.interp import interpolate
from ergoloc.validation import InvalidValue, check_choice, check_positive

#: Cells per axis when ``shape`` is not given.
DEFAULT_CELLS = 64
#: Gaussian kernels are truncated at this many standard deviations.
_TRUNCATE = 4.0


class KernelContactModel(ContactModel):
    """Kernel-smoothed Beta-posterior contact rate on a grid, updated online.

    Parameters
    ----------
    lower, upper : array_like, shape (v,)
        The box in domain units, coordinate order.
    shape : sequence of int or None, default None
        Counter grid shape in the image convention ``(n_{v-1}, ..., n_0)``;
        ``None`` uses 64 cells per axis.  The cell width should be well below
        ``bandwidth``.
    bandwidth : float, default 0.03
        Standard deviation ``h`` of the smoothing Gaussian, domain units.
    prior_a, prior_b : float, default 0.1 and 0.9
        Beta prior pseudo-counts of contacts and non-contacts (prior mean
        ``a / (a + b)`` where no data is near).
    outside : {"error", "ignore"}, default "error"
        Training samples outside the box raise ``ValueError`` or are dropped
        (and counted in ``n_ignored_``).

    Attributes
    ----------
    classes_, n_features_in_, n_samples_seen_, n_contacts_seen_, background_
        As in :class:`ergoloc.models.base.ContactModel` (counts accumulate over
        ``partial_fit`` calls).
    counts_, contacts_ : ndarray, shape ``shape``
        Per-cell sample and contact counters.
    n_ignored_ : int
        Samples dropped for lying outside the box.
    """

    learner_name = "kernel"

    def __init__(self, lower, upper, shape=None, bandwidth: float = 0.03,
                 prior_a: float = 0.1, prior_b: float = 0.9, outside: str = "error"):
        self.lower = lower
        self.upper = upper
        self.shape = shape
        self.bandwidth = bandwidth
        self.prior_a = prior_a
        self.prior_b = prior_b
        self.outside = outside

    def fit(self, X, y):
        """Forget all samples, then :meth:`partial_fit` ``X (N, v)``, ``y (N,)``; ``self``."""
        self._reset()
        return self.partial_fit(X, y)

    def partial_fit(self, X, y):
        """Add samples ``X (N, v)`` (one or many), ``y (N,)`` in {0, 1}: O(1) per sample.

        Returns
        -------
        self
        """
        if not hasattr(self, "counts_"):
            self._reset()
        X, y = check_samples(X, y, dim=self.n_features_in_)
        outside = self._outside(X)
        if np.any(outside):
            if self.outside == "error":
                raise ValueError(f"X: {int(outside.sum())} sample(s) outside the box "
                                 f"lower={self.lower_.tolist()} upper={self.upper_.tolist()}; "
                                 f"pass outside='ignore' to drop them")
            self.n_ignored_ += int(outside.sum())
            X, y = X[~outside], y[~outside]
        flat = self._cell_index(X)
        np.add.at(self.counts_.reshape(-1), flat, 1.0)
        np.add.at(self.contacts_.reshape(-1), flat, y.astype(float))
        self.n_samples_seen_ += int(y.size)
        self.n_contacts_seen_ += int(y.sum())
        self._update_background(self.prior_a, self.prior_b)
        self._grids = None
        return self

    def _likelihood(self, X: np.ndarray) -> np.ndarray:
        """Interpolated p at ``X (N, v)`` inside the box, shape ``(N,)``, values in (0, 1)."""
        return interpolate(self._smoothed()[0], self.lower_, self.upper_, X)

    def _likelihood_gradient(self, X: np.ndarray) -> np.ndarray:
        """Analytic dp/ds at ``X (N, v)`` inside the box, shape ``(N, v)``, per domain unit."""
        return interpolate(self._smoothed()[1], self.lower_, self.upper_, X)

    def check_params(self):
        """Check the constructor parameters (see :meth:`ContactModel.check_params`)."""
        self._checked_grid()
        return self

    def _checked_grid(self) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
        """The checked box ``lower, upper (v,)`` and cells per axis; checks every parameter."""
        check_positive("bandwidth", self.bandwidth)
        check_positive("prior_a", self.prior_a)
        check_positive("prior_b", self.prior_b)
        check_choice("outside", self.outside, ("error", "ignore"))
        lower, upper = as_box(self.lower, self.upper)
        v = lower.size
        shape = (DEFAULT_CELLS,) * v if self.shape is None else self.shape
        if not (isinstance(shape, Sequence | np.ndarray) and len(shape) == v
                and all(isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= 1
                        for n in shape)):
            raise InvalidValue("shape", f"must be {v} ints >= 1 (image convention), "
                               f"got {self.shape!r}")
        return lower, upper, tuple(int(n) for n in shape)

    def _reset(self) -> None:
        self.lower_, self.upper_, self.shape_ = self._checked_grid()
        self.classes_ = CLASSES
        self.n_features_in_ = self.lower_.size
        self.counts_ = np.zeros(self.shape_)
        self.contacts_ = np.zeros(self.shape_)
        self.n_samples_seen_ = 0
        self.n_contacts_seen_ = 0
        self.n_ignored_ = 0
        self._update_background(self.prior_a, self.prior_b)
        self._grids = None

    def _outside(self, X: np.ndarray) -> np.ndarray:
        return np.any((X < self.lower_) | (X > self.upper_), axis=1)

    def _query(self, X) -> np.ndarray:
        """The checks of :class:`ContactModel`, and every query point inside the box."""
        X = super()._query(X)
        if np.any(self._outside(X)):
            raise ValueError(f"X: query points must lie in the box lower={self.lower_.tolist()} "
                             f"upper={self.upper_.tolist()}")
        return X

    def _cell_index(self, X: np.ndarray) -> np.ndarray:
        """Flat C-order index of the cell holding each point, shape ``(N,)``."""
        v = self.n_features_in_
        n = np.array(self.shape_[::-1])
        cells = np.floor((X - self.lower_) / (self.upper_ - self.lower_) * n).astype(np.intp)
        cells = np.minimum(cells, n - 1)
        return np.ravel_multi_index(tuple(cells[:, d] for d in range(v - 1, -1, -1)), self.shape_)

    def _smoothed(self) -> tuple[np.ndarray, np.ndarray]:
        """p grid ``shape`` and gradient grid ``shape + (v,)``, recomputed after new samples."""
        if self._grids is None:
            self._grids = self._compute_grids()
        return self._grids

    def _compute_grids(self) -> tuple[np.ndarray, np.ndarray]:
        v = self.n_features_in_
        width = (self.upper_ - self.lower_) / np.array(self.shape_[::-1])
        sigma = [self.bandwidth / width[v - 1 - ax] for ax in range(v)]
        scale = np.prod([_unit_peak_mass(s) for s in sigma])

        def smooth(field: np.ndarray, axis: int | None = None) -> np.ndarray:
            order = [0] * v
            if axis is not None:
                order[axis] = 1
            return scale * gaussian_filter(field, sigma, order=order, mode="constant",
                                           truncate=_TRUNCATE)

        n_s, k_s = smooth(self.counts_), smooth(self.contacts_)
        numerator = self.prior_a + k_s
        denominator = self.prior_a + self.prior_b + n_s
        p = numerator / denominator
        grad = np.empty(self.shape_ + (v,))
        for d in range(v):
            axis = v - 1 - d
            dn = smooth(self.counts_, axis) / width[d]
            dk = smooth(self.contacts_, axis) / width[d]
            grad[..., d] = (dk * denominator - numerator * dn) / denominator**2
        return p, grad


def _unit_peak_mass(sigma: float) -> float:
    """Sum of the truncated unit-peak Gaussian ``exp(-k^2 / (2 sigma^2))`` over integer ``k``.

    ``gaussian_filter`` normalises its weights to sum 1; multiplying by this
    sum turns the smoothed counts into Gaussian-weighted counts with weight 1
    at zero distance.
    """
    radius = int(_TRUNCATE * sigma + 0.5)
    k = np.arange(-radius, radius + 1)
    return float(np.sum(np.exp(-0.5 * (k / sigma) ** 2)))
