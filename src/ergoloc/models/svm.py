"""The paper's measurement model: an RBF support vector machine with Platt probabilities.

Paper Sec. V-A (Algorithm 2, line 5) fits an SVM with a Gaussian kernel of
variance parameter ``sigma^2 = 0.01`` to the samples ``(x_i, y_i)`` and turns
its decision values into ``p(y = 1 | s)`` with Platt's sigmoid.

Kernel and scikit-learn's ``gamma``::

    K(s, s') = exp(-||s - s'||^2 / (2 sigma^2)) = exp(-gamma ||s - s'||^2),
    gamma = 1 / (2 sigma^2)          (= 50 for sigma^2 = 0.01, domain units^-2).

Model.  With support vectors ``s_i``, signed dual coefficients ``alpha_i``
(scikit-learn's ``dual_coef_``) and intercept ``b``, the decision value and
the calibrated probability are

    f(s) = sum_i alpha_i K(s_i, s) + b,
    p(y = 1 | s) = 1 / (1 + exp(A f(s) + B)),

and the spatial gradient used by the Fisher information (Lemma 1, Eq. 5) is
analytic:

    df/ds = -2 gamma sum_i alpha_i K(s_i, s) (s - s_i),
    dp/ds = -A p (1 - p) df/ds.

Fitting.  The raw stream is first de-duplicated and capped
(:mod:`ergoloc.models.sampling`; counts become SVC sample weights).  The
sigmoid ``(A, B)`` is fitted (:mod:`ergoloc.models.platt`) on out-of-fold
decision values from a stratified, *shuffled* k-fold split (sequential folds
of a trajectory would hold out whole regions of space), with
``k = min(cv, smallest class count)``, and is monotone (a larger decision
value never lowers the probability; a flat map when the held-out values rank
free readings first); then the SVM is refitted on all samples, as libsvm
does.  If the smaller class has a single sample no split exists and the
sigmoid is fitted on the in-sample decision values (more
confident than it should be; documented degenerate case).  With only one
label, or no data, the model predicts the constant background
``(k + 1) / (n + 2)`` with zero gradient (:mod:`ergoloc.models.base`).

Class balance.  Contacts are rare (a few percent of the samples), and with
equal class weights the SVM fits a thin or small object's few contacts as
noise: its decision value there stays on the free side and Platt's sigmoid
cannot bring the object back.  By default (``class_weight="balanced"``, as
scikit-learn defines it) each class's samples are weighted inversely to the
class's share, so the decision boundary follows the contacts; the sigmoid
fitted afterwards restores calibrated probabilities (the measurement is in
the design notes of the documentation).

A sensor that reports false contacts (``false_positive = fp > 0``) makes
this weighting harmful: false contacts fall anywhere, and weighted as the
rare class each of them outweighs the free readings around it and becomes a
blob of the learned map.  One contact carries ``log((1 - fn) / fp)`` nats of
evidence for occupied space and one free reading ``log((1 - fp) / fn)`` for
free space, so the contact-to-free weight ratio is capped at ``noise_cap``
times their ratio (:func:`ergoloc.noise.evidence_ratio`; 5.3 at the fault benchmark's
``fp = 0.05``, ``fn = 0.2``, against a balanced ratio of 10 to 50).  Without
false contacts (``fp = 0``) the balanced weights are left as they are.

Recommended import::

    from ergoloc.models.svm import SVMContactModel
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit
from sklearn.model_selection import StratifiedKFold
from sklearn.svm import SVC

from ergoloc.models.base import ContactModel, as_generator
from ergoloc.models.platt import fit_sigmoid
from ergoloc.models.sampling import compress_samples
from ergoloc.noise import evidence_ratio
from ergoloc.validation import check_choice, check_integer, check_noise_rates, check_positive

#: Upper bound on the entries of one block of the kernel matrix at prediction.
_BLOCK_ENTRIES = 2**21


def sigma2_to_gamma(sigma2: float) -> float:
    """scikit-learn's RBF ``gamma = 1 / (2 sigma^2)`` for kernel variance ``sigma2``."""
    return 1.0 / (2.0 * sigma2)


class SVMContactModel(ContactModel):
    """RBF-kernel SVM with Platt-calibrated contact probability (paper Sec. V-A).

    Parameters
    ----------
    sigma2 : float, default 0.01
        Kernel variance parameter sigma^2 in squared domain units (the
        paper's value); ``gamma = 1 / (2 sigma2)``.
    C : float, default 1.0
        SVM box constraint per unit sample weight.
    cv : int, default 5
        Largest number of cross-validation folds for the sigmoid fit (>= 2);
        fewer are used when a class has fewer samples.
    max_samples : int, default 2000
        Cap on the de-duplicated training set (>= 2), see
        :mod:`ergoloc.models.sampling`.
    resolution : float or None, default None
        De-duplication cell side in domain units; ``None`` uses
        ``sqrt(sigma2) / 5``.
    class_weight : {"balanced", None}, default "balanced"
        Class weights of the SVM (see the module docstring); ``None`` weighs
        every sample by its count alone, as the paper does.
    false_positive, false_negative : float, default 0.0
        The sensor's noise rates; stage 1 supplies them from ``[sensor]``.
        With ``false_positive > 0`` the balanced weight of a contact is capped
        (module docstring, class balance).
    noise_cap : float, default 3.0
        The cap, in units of the evidence ratio of the module docstring (> 0).
    random_state : int >= 0 or numpy.random.Generator, default 0
        Seeds the fold shuffle and the subsampling.

    Attributes
    ----------
    classes_ : ndarray, ``[0, 1]``
    n_features_in_ : int
        Dimension ``v`` of the sensing points.
    n_samples_seen_, n_contacts_seen_ : int
        Raw sample and contact counts of the last ``fit``.
    background_ : float or None
        Constant prediction for degenerate data; ``None`` when an SVM is fitted.
    gamma_ : float
        ``1 / (2 sigma2)``.
    class_weights_ : {"balanced", None} or dict
        The class weights the SVMs were fitted with: ``class_weight``, or
        ``{0: w, 1: w * cap}`` when the cap of a noisy sensor binds (not set
        for degenerate data).
    svc_ : sklearn.svm.SVC or None
        The SVM fitted on the whole training set (``None`` for degenerate data).
    support_vectors_ : ndarray, shape (n_sv, v)
        Empty for degenerate data.
    dual_coef_ : ndarray, shape (n_sv,)
        Signed dual coefficients ``alpha_i`` (positive for contacts).
    intercept_ : float
    sigmoid_ : tuple of float or None
        Platt's ``(A, B)``.
    n_folds_ : int
        Folds used for the sigmoid (0 = in-sample decision values).
    n_train_ : int
        Size of the de-duplicated, capped training set.
    """

    learner_name = "svm"

    def __init__(self, sigma2: float = 0.01, C: float = 1.0, cv: int = 5,
                 max_samples: int = 2000, resolution: float | None = None,
                 class_weight: str | None = "balanced", false_positive: float = 0.0,
                 false_negative: float = 0.0, noise_cap: float = 3.0, random_state=0):
        self.sigma2 = sigma2
        self.C = C
        self.cv = cv
        self.max_samples = max_samples
        self.resolution = resolution
        self.class_weight = class_weight
        self.false_positive = false_positive
        self.false_negative = false_negative
        self.noise_cap = noise_cap
        self.random_state = random_state

    def fit(self, X, y):
        """Fit the SVM and its sigmoid to samples ``X (N, v)``, ``y (N,)`` in {0, 1}.

        Returns
        -------
        self
        """
        self.check_params()
        rng = as_generator(self.random_state)
        X, y = self._start_fit(X, y)
        self.gamma_ = sigma2_to_gamma(self.sigma2)
        if self._update_background():
            self.svc_ = self.sigmoid_ = None
            self.n_folds_ = self.n_train_ = 0
            self.support_vectors_, self.dual_coef_ = np.zeros((0, X.shape[1])), np.zeros(0)
            self.intercept_ = 0.0
            return self
        resolution = (np.sqrt(self.sigma2) / 5.0 if self.resolution is None
                      else self.resolution)
        X_c, y_c, w_c = compress_samples(X, y, resolution, self.max_samples, rng)
        self.n_train_ = int(y_c.size)
        n_folds = min(self.cv, int(np.sum(y_c == 1)), int(np.sum(y_c == 0)))
        seed = int(rng.integers(2**31 - 1))
        self.class_weights_ = self._class_weights(y_c)
        self.svc_ = self._svc().fit(X_c, y_c, sample_weight=w_c)
        if n_folds >= 2:
            decision = self._out_of_fold_decision(X_c, y_c, w_c, n_folds, seed)
        else:
            n_folds = 0
            decision = self.svc_.decision_function(X_c)
        self.n_folds_ = n_folds
        self.sigmoid_ = fit_sigmoid(decision, y_c, w_c)
        self.support_vectors_ = self.svc_.support_vectors_
        self.dual_coef_ = self.svc_.dual_coef_[0]
        self.intercept_ = float(self.svc_.intercept_[0])
        return self

    def check_params(self):
        """Check the constructor parameters (see :meth:`ContactModel.check_params`)."""
        check_positive("sigma2", self.sigma2)
        check_positive("C", self.C)
        check_integer("cv", self.cv, 2)
        check_integer("max_samples", self.max_samples, 2)
        if self.resolution is not None:
            check_positive("resolution", self.resolution)
        check_choice("class_weight", self.class_weight, ("balanced", None))
        check_noise_rates(self.false_positive, self.false_negative)
        check_positive("noise_cap", self.noise_cap)
        as_generator(self.random_state)
        return self

    def _class_weights(self, y: np.ndarray) -> str | dict | None:
        """The SVC's class weights for the training labels ``y``: ``class_weight``, or the
        capped balanced weights of the module docstring when the cap binds."""
        if self.class_weight != "balanced" or self.false_positive == 0.0:
            return self.class_weight
        n_free, n_contact = int(np.sum(y == 0)), int(np.sum(y == 1))
        cap = self.noise_cap * evidence_ratio(self.false_positive, self.false_negative)
        if n_free <= cap * n_contact:
            return "balanced"
        free = y.size / (2.0 * n_free)
        return {0: free, 1: free * cap}

    def _svc(self) -> SVC:
        return SVC(kernel="rbf", gamma=self.gamma_, C=self.C, class_weight=self.class_weights_)

    def _out_of_fold_decision(self, X: np.ndarray, y: np.ndarray, w: np.ndarray, n_folds: int,
                              seed: int) -> np.ndarray:
        """Decision value of every sample from an SVM fitted without its fold, shape ``(N,)``."""
        decision = np.empty(y.size)
        folds = StratifiedKFold(n_splits=n_folds, shuffle=True, random_state=seed)
        for train, test in folds.split(X, y):
            svc = self._svc().fit(X[train], y[train], sample_weight=w[train])
            decision[test] = svc.decision_function(X[test])
        return decision

    def decision_function(self, X) -> np.ndarray:
        """SVM decision value ``f(s)`` at ``X (N, v)``, shape ``(N,)`` (positive = contact side).

        For degenerate data (``background_`` set) this is the constant
        ``logit(background_)``.
        """
        X = self._query(X)
        if self.background_ is not None:
            return np.full(X.shape[0], np.log(self.background_ / (1.0 - self.background_)))
        return self._decision(X, gradient=False)[0]

    def _likelihood(self, X: np.ndarray) -> np.ndarray:
        """Platt probability ``1 / (1 + exp(A f(s) + B))`` at ``X (N, v)``, shape ``(N,)``."""
        a, b = self.sigmoid_
        return expit(-(a * self._decision(X, gradient=False)[0] + b))

    def _likelihood_gradient(self, X: np.ndarray) -> np.ndarray:
        """Analytic spatial gradient dp/ds at ``X (N, v)``, shape ``(N, v)``, per domain unit."""
        a, b = self.sigmoid_
        f, df = self._decision(X, gradient=True)
        p = expit(-(a * f + b))
        return (-a * p * (1.0 - p))[:, None] * df

    def _decision(self, X: np.ndarray, gradient: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Decision values ``(N,)`` and, if asked, their gradient ``(N, v)``, in kernel blocks."""
        sv, alpha, gamma = self.support_vectors_, self.dual_coef_, self.gamma_
        sv_sq = np.sum(sv * sv, axis=1)
        alpha_sv = alpha[:, None] * sv
        f = np.empty(X.shape[0])
        df = np.empty_like(X) if gradient else None
        block = max(1, _BLOCK_ENTRIES // max(1, sv.shape[0]))
        for start in range(0, X.shape[0], block):
            x = X[start:start + block]
            sq = np.sum(x * x, axis=1)[:, None] + sv_sq[None, :] - 2.0 * (x @ sv.T)
            kernel = np.exp(-gamma * np.maximum(sq, 0.0))
            f[start:start + block] = kernel @ alpha + self.intercept_
            if gradient:
                df[start:start + block] = -2.0 * gamma * (
                    (kernel @ alpha)[:, None] * x - kernel @ alpha_sv)
        return f, df
