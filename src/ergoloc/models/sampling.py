"""Bounded training sets for the batch learners (SVM, GP).

A robot sampling at 20 Hz returns many nearly identical samples (it moves a
small fraction of the kernel width between readings, and it lingers at
contacts), so the raw stream grows without bound while its information does
not.  Two steps keep the training cost bounded:

1. **De-duplication.**  Points are binned into cubic cells of side
   ``resolution`` (anchored at the origin); all samples sharing a cell *and a
   label* become one sample at their mean position with weight = their count.
   For an SVM a sample of weight ``w`` is exactly ``w`` coincident copies
   (its box constraint becomes ``w C``), so with ``resolution`` well below the
   kernel width this changes the fit very little.
2. **Capping.**  If more than ``max_samples`` weighted samples remain, all
   contacts are kept when possible (at most ``max_samples`` minus
   ``min(n_negative, max_samples // 2)`` of them) and the rest of the budget is
   filled with negatives.  Each class is drawn uniformly without replacement
   with the seeded generator, and the kept weights of a class are multiplied by
   (cells of the class) / (cells kept), the Horvitz-Thompson factor, so the
   expected total weight of any region and of each class is unchanged and a
   weighted learner (and Platt's calibration priors) still sees the raw
   contact rate.

Recommended import::

    from ergoloc.models.sampling import compress_samples
"""

from __future__ import annotations

import numpy as np


def compress_samples(X: np.ndarray, y: np.ndarray, resolution: float, max_samples: int,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """De-duplicate and cap a labelled sample set.

    Parameters
    ----------
    X : ndarray, shape (N, v)
        Sensing points (validated, finite).
    y : ndarray of int, shape (N,)
        Labels in {0, 1}.
    resolution : float
        Side of the de-duplication cells, domain units, > 0.
    max_samples : int
        Cap on the returned number of samples, >= 2.
    rng : numpy.random.Generator
        Source of the subsampling draws (not used when no cap applies).

    Returns
    -------
    X_c : ndarray, shape (M, v)
        Representative points (cell means), ``M <= max_samples``, sorted by
        label then cell.
    y_c : ndarray of int, shape (M,)
        Their labels; every label present in ``y`` is still present.
    w_c : ndarray, shape (M,)
        Sample weights (counts, times the subsampling factor when capped).
    """
    if X.shape[0] == 0:
        return X.copy(), y.copy(), np.zeros(0)
    keys = np.column_stack([y, np.floor(X / resolution).astype(np.int64)])
    unique, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.reshape(-1)
    X_c = np.column_stack([np.bincount(inverse, weights=X[:, d]) / counts
                           for d in range(X.shape[1])])
    y_c = unique[:, 0].astype(int)
    w_c = counts.astype(float)
    if y_c.size <= max_samples:
        return X_c, y_c, w_c
    pos = np.flatnonzero(y_c == 1)
    neg = np.flatnonzero(y_c == 0)
    n_pos = min(pos.size, max_samples - min(neg.size, max_samples // 2))
    n_neg = max_samples - n_pos
    keep = []
    for idx, n_keep in ((neg, n_neg), (pos, n_pos)):
        if n_keep == 0:
            continue
        chosen = np.sort(rng.choice(idx, size=n_keep, replace=False))
        w_c[chosen] *= idx.size / n_keep
        keep.append(chosen)
    kept = np.concatenate(keep)
    return X_c[kept], y_c[kept], w_c[kept]
