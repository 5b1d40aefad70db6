"""Gaussian-process classifier as measurement model (paper Sec. V-A, "or Gaussian process").

The latent function ``f ~ GP(0, c^2 exp(-||s - s'||^2 / (2 l^2)))`` is
squashed by the logistic link, ``p(y = 1 | s) = E[sigmoid(f(s))]`` under the
Laplace approximation of the posterior (scikit-learn's
``GaussianProcessClassifier``, Rasmussen & Williams, GPML Algorithms 3.1-3.2).
The signal variance ``c^2`` (``amplitude``) and length scale ``l`` are fixed by
default; with ``optimize=True`` they are fitted by maximising the Laplace
marginal likelihood inside the given bounds.

Cost.  Training is cubic in the number of samples, so the raw stream is
de-duplicated and capped to ``max_samples`` (:mod:`ergoloc.models.sampling`).
The classifier takes no sample weights: each cell/label pair counts once,
and when the cap applies contacts are kept preferentially, so the absolute
level of p is not calibrated to the raw contact rate (the shape of the
contact region is what the GP estimates here).

Gradient.  ``dp/ds`` is computed by central finite differences of ``p`` with
step ``h = 1e-3 l`` per coordinate (truncation error ``O(h^2)``, about
``1e-6`` relative), costing ``2 v`` extra predictions.

Degenerate data (one label or none): the constant background
``(k + 1) / (n + 2)`` and zero gradient (:mod:`ergoloc.models.base`).

Recommended import::

    from ergoloc.models.gp import GPContactModel
"""

from __future__ import annotations

import numpy as np
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from ergoloc.models.base import ContactModel, as_generator
from ergoloc.models.sampling import compress_samples
from ergoloc.validation import (
    InvalidValue,
    check_array,
    check_flag,
    check_integer,
    check_positive,
)

#: Finite-difference step of the gradient, as a fraction of the length scale.
FD_RELATIVE_STEP = 1e-3
#: Query points per prediction block (bounds the (n_train, block) kernel matrix).
_BLOCK_POINTS = 4096


class GPContactModel(ContactModel):
    """Gaussian-process classifier of contact (Laplace approximation, RBF kernel).

    Parameters
    ----------
    length_scale : float, default 0.1
        RBF length scale ``l`` in domain units (the SVM's ``sqrt(sigma2)``).
    amplitude : float, default 4.0
        Latent signal variance ``c^2``.
    optimize : bool, default False
        Fit ``l`` and ``c^2`` by marginal likelihood within the bounds below.
    length_scale_bounds : tuple of float, default (0.02, 0.5)
    amplitude_bounds : tuple of float, default (0.1, 100.0)
    max_samples : int, default 500
        Cap on the de-duplicated training set (>= 2).
    resolution : float or None, default None
        De-duplication cell side; ``None`` uses ``length_scale / 5``.
    random_state : int >= 0 or numpy.random.Generator, default 0
        Seeds the subsampling and the optimizer.

    Attributes
    ----------
    classes_, n_features_in_, n_samples_seen_, n_contacts_seen_, background_
        As in :class:`ergoloc.models.base.ContactModel`.
    gpc_ : sklearn.gaussian_process.GaussianProcessClassifier
        The fitted classifier (``None`` for degenerate data).
    n_train_ : int
        Size of the de-duplicated, capped training set.
    """

    learner_name = "gp"

    def __init__(self, length_scale: float = 0.1, amplitude: float = 4.0,
                 optimize: bool = False, length_scale_bounds=(0.02, 0.5),
                 amplitude_bounds=(0.1, 100.0), max_samples: int = 500,
                 resolution: float | None = None, random_state=0):
        self.length_scale = length_scale
        self.amplitude = amplitude
        self.optimize = optimize
        self.length_scale_bounds = length_scale_bounds
        self.amplitude_bounds = amplitude_bounds
        self.max_samples = max_samples
        self.resolution = resolution
        self.random_state = random_state

    def check_params(self):
        """Check the constructor parameters (see :meth:`ContactModel.check_params`)."""
        check_positive("length_scale", self.length_scale)
        check_positive("amplitude", self.amplitude)
        check_integer("max_samples", self.max_samples, 2)
        if self.resolution is not None:
            check_positive("resolution", self.resolution)
        check_flag("optimize", self.optimize)
        for name in ("length_scale_bounds", "amplitude_bounds"):
            bounds = getattr(self, name)
            low, high = check_array(name, bounds, (2,))
            if not 0.0 < low < high:
                raise InvalidValue(name, f"must be a pair 0 < low < high, got {bounds!r}")
        as_generator(self.random_state)
        return self

    def fit(self, X, y):
        """Fit the classifier to samples ``X (N, v)``, ``y (N,)`` in {0, 1}; returns ``self``."""
        self.check_params()
        rng = as_generator(self.random_state)
        X, y = self._start_fit(X, y)
        self.gpc_, self.n_train_ = None, 0
        if self._update_background():
            return self
        resolution = self.length_scale / 5.0 if self.resolution is None else self.resolution
        X_c, y_c, _ = compress_samples(X, y, resolution, self.max_samples, rng)
        self.n_train_ = int(y_c.size)
        fixed = not self.optimize
        kernel = (ConstantKernel(self.amplitude,
                                 "fixed" if fixed else tuple(self.amplitude_bounds))
                  * RBF(self.length_scale, "fixed" if fixed else tuple(self.length_scale_bounds)))
        self.gpc_ = GaussianProcessClassifier(
            kernel=kernel, optimizer="fmin_l_bfgs_b" if self.optimize else None,
            random_state=int(rng.integers(2**31 - 1)), copy_X_train=False,
        ).fit(X_c, y_c)
        return self

    def _likelihood_gradient(self, X: np.ndarray) -> np.ndarray:
        """dp/ds at ``X (N, v)`` by central differences, shape ``(N, v)``, per domain unit."""
        h = FD_RELATIVE_STEP * self.length_scale
        grad = np.empty_like(X)
        for d in range(X.shape[1]):
            step = np.zeros(X.shape[1])
            step[d] = h
            grad[:, d] = (self._likelihood(X + step) - self._likelihood(X - step)) / (2.0 * h)
        return grad

    def _likelihood(self, X: np.ndarray) -> np.ndarray:
        """The GP's ``E[sigmoid(f(s))]`` at ``X (N, v)``, shape ``(N,)``, in query blocks."""
        p = np.empty(X.shape[0])
        for start in range(0, X.shape[0], _BLOCK_POINTS):
            p[start:start + _BLOCK_POINTS] = self.gpc_.predict_proba(
                X[start:start + _BLOCK_POINTS])[:, 1]
        return p
