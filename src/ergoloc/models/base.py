"""Shared base of the contact-likelihood estimators p(y = 1 | s) (paper Sec. V-A).

Every learner of Algorithm 2, line 5 ("determine p(y | x, sigma) from data")
is a scikit-learn binary classifier over sensing points ``s`` of shape
``(N, v)`` with labels ``y`` in {0, 1} (1 = contact).  Subclasses implement
``fit`` and the likelihood ``p(y = 1 | s)`` with its spatial gradient for
non-degenerate data; this module derives ``contact_likelihood(X) -> (N,)``,
``contact_likelihood_gradient(X) -> (N, v)``, ``predict_proba`` (columns
``[p(y=0), p(y=1)]``) and ``predict`` from them and holds the input checks and
the degenerate-data rule shared by all learners.

Degenerate data.  Before the first contact (only ``y = 0``), with only
contacts, or with no data at all a learner has nothing to discriminate and
predicts the constant *background*: the posterior mean of the overall contact
rate under a Beta(a, b) prior,

    p_background = (a + k) / (a + b + n),

with ``n`` samples of which ``k`` are contacts (``a = b = 1``, Laplace's rule of
succession, unless the learner has its own prior), and a zero gradient.

Recommended import::

    from ergoloc.models.base import ContactModel
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted

from ergoloc.validation import check_array

#: The label set of every contact model: 0 = no contact, 1 = contact.
CLASSES = np.array([0, 1])


def check_samples(X, y, dim: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Validate training samples.

    Parameters
    ----------
    X : array_like, shape (N, v)
        Sensing points; ``N = 0`` is allowed.
    y : array_like, shape (N,)
        Binary readings, 0 or 1 (bool, int or float equal to 0/1).
    dim : int, optional
        Required number of columns ``v``.

    Returns
    -------
    X : ndarray of float, shape (N, v)
    y : ndarray of int, shape (N,)

    Raises
    ------
    ValueError
        Naming ``X`` or ``y`` when shapes, finiteness or labels are wrong.
    """
    X = check_points(X, dim)
    y_arr = np.asarray(y)
    if y_arr.ndim != 1 or y_arr.shape[0] != X.shape[0]:
        raise ValueError(f"y: must have shape ({X.shape[0]},) to match X, got {y_arr.shape}")
    if y_arr.size and not np.issubdtype(y_arr.dtype, np.number) and y_arr.dtype != bool:
        raise ValueError(f"y: labels must be 0 or 1, got dtype {y_arr.dtype}")
    labels = y_arr.astype(float) if y_arr.size else np.zeros(0)
    bad = (labels != 0.0) & (labels != 1.0)
    if np.any(bad):
        raise ValueError(f"y: labels must be 0 or 1, got {np.unique(y_arr[bad])[:5].tolist()}")
    return X, labels.astype(int)


def check_points(X, dim: int | None = None) -> np.ndarray:
    """Validate query or training points: a finite float array of shape ``(N, v)``.

    Raises
    ------
    ValueError
        ``X: ...`` when the array is not 2-D, has the wrong number of columns
        ``dim`` or holds non-finite values.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] < 1:
        raise ValueError(f"X: must have shape (N, v) with v >= 1, got {X.shape}")
    if dim is not None and X.shape[1] != dim:
        raise ValueError(f"X: expected {dim} columns (one per coordinate), got {X.shape[1]}")
    return check_array("X", X)


def as_generator(random_state) -> np.random.Generator:
    """Return the random generator behind a ``random_state`` parameter.

    Parameters
    ----------
    random_state : int >= 0 or numpy.random.Generator
        A seed (a fresh ``default_rng(seed)`` per call, so repeated fits are
        identical) or a generator (used and advanced in place).

    Raises
    ------
    ValueError
        ``random_state: ...`` for anything else, including ``None``.
    """
    if isinstance(random_state, np.random.Generator):
        return random_state
    if isinstance(random_state, numbers.Integral) and not isinstance(random_state, bool):
        if random_state >= 0:
            return np.random.default_rng(int(random_state))
    raise ValueError(f"random_state: must be an int >= 0 or a numpy.random.Generator, "
                     f"got {random_state!r}")


def background_rate(n_contacts: int, n_samples: int, prior_a: float = 1.0,
                    prior_b: float = 1.0) -> float:
    """Beta posterior mean ``(a + k) / (a + b + n)`` of the overall contact rate."""
    return float((prior_a + n_contacts) / (prior_a + prior_b + n_samples))


class ContactModel(ClassifierMixin, BaseEstimator):
    """Base class of the contact-likelihood estimators.

    Subclasses set the fitted attributes ``classes_`` (always ``[0, 1]``),
    ``n_features_in_``, ``n_samples_seen_``, ``n_contacts_seen_`` and
    ``background_`` (the constant prediction for degenerate data, or ``None``
    once a discriminative model is fitted), and implement ``_likelihood`` and
    ``_likelihood_gradient`` for the non-degenerate case; this class checks
    the query points and answers degenerate data with the background.
    """

    #: Name of the learner in :func:`ergoloc.models.make_model` and in model metadata.
    learner_name = "contact"

    def contact_likelihood(self, X) -> np.ndarray:
        """p(y = 1 | s) at points ``X (N, v)``, shape ``(N,)``, values in [0, 1].

        The constant ``background_`` for degenerate data.
        """
        X = self._query(X)
        if self.background_ is not None:
            return np.full(X.shape[0], self.background_)
        return self._likelihood(X)

    def contact_likelihood_gradient(self, X) -> np.ndarray:
        """Spatial gradient dp(y = 1 | s)/ds at points ``X (N, v)``, shape ``(N, v)``.

        In probability per domain unit; zero for degenerate data.
        """
        X = self._query(X)
        if self.background_ is not None:
            return np.zeros((X.shape[0], self.n_features_in_))
        return self._likelihood_gradient(X)

    def predict_proba(self, X) -> np.ndarray:
        """Class probabilities, shape ``(N, 2)``: columns ``[p(y=0), p(y=1)]``."""
        p = self.contact_likelihood(X)
        return np.column_stack([1.0 - p, p])

    def predict(self, X) -> np.ndarray:
        """Most likely reading, int array of shape ``(N,)`` (1 where p(y=1|s) >= 0.5)."""
        return (self.contact_likelihood(X) >= 0.5).astype(int)

    def check_params(self):
        """Check the constructor parameters, as :meth:`fit` does first; returns ``self``.

        Lets a caller report a bad value before any reading exists (a scenario
        file is checked when it is loaded).

        Raises
        ------
        ValueError
            ``name: rule, got value`` for the first parameter that breaks its rule.
        """
        raise NotImplementedError  # pragma: no cover - abstract

    def _likelihood(self, X: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """p(y = 1 | s) of the fitted discriminative model at checked ``X (N, v)``, ``(N,)``."""
        raise NotImplementedError

    def _likelihood_gradient(self, X: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """dp/ds of the fitted discriminative model at checked ``X (N, v)``, ``(N, v)``."""
        raise NotImplementedError

    def _query(self, X) -> np.ndarray:
        """Check fitted state and the query points; return ``X`` as ``(N, v)`` floats."""
        check_is_fitted(self, "classes_")
        return check_points(X, self.n_features_in_)

    def _start_fit(self, X, y) -> tuple[np.ndarray, np.ndarray]:
        """Check the samples of a fit from scratch and record the fitted attributes.

        Sets ``classes_``, ``n_features_in_``, ``n_samples_seen_`` and
        ``n_contacts_seen_``; returns ``X (N, v)`` float and ``y (N,)`` int.
        """
        X, y = check_samples(X, y)
        self.classes_ = CLASSES
        self.n_features_in_ = X.shape[1]
        self.n_samples_seen_ = int(y.size)
        self.n_contacts_seen_ = int(y.sum())
        return X, y

    def _update_background(self, prior_a: float = 1.0, prior_b: float = 1.0) -> bool:
        """Apply the degenerate-data rule to the samples seen so far.

        If they hold a single label (or none), set ``background_`` to the
        Beta(a, b) posterior mean of the contact rate and return True;
        otherwise set it to ``None`` and return False.
        """
        degenerate = self.n_contacts_seen_ in (0, self.n_samples_seen_)
        self.background_ = (background_rate(self.n_contacts_seen_, self.n_samples_seen_,
                                            prior_a, prior_b) if degenerate else None)
        return degenerate
