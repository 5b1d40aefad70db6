"""Expected entropy reduction scores for the EER baseline (paper Sec. VII-C).

The paper scores a candidate sensing point ``s`` by the expected reduction in
the entropy of a random variable after the reading ``y`` at ``s``,

    H(theta) - E_y[ H(theta | y) ],   H(theta) = -int p(theta) log p(theta) dtheta.

With a binary reading this is the mutual information ``I(theta; y)``, which
only needs the reading's distribution:

- **Stage 2 (localization)**: the random variable is the transform theta,
  represented by weighted particles ``theta_i`` with weights ``w_i``.  With
  ``p_i = p(y = 1 | theta_i, s)``,

      I(theta; y) = H_b(sum_i w_i p_i) - sum_i w_i H_b(p_i),

  where ``H_b(p) = -p log p - (1 - p) log(1 - p)`` is the binary entropy in
  nats (:func:`mutual_information`).  The result does not depend on how the
  particles discretise theta.
- **Stage 1 (model construction)**: the paper replaces theta by the contact
  event ``y = 1``; the expected reduction is then the entropy of the model's
  prediction at the point, ``H_b(p(y = 1 | s))`` (:func:`prediction_entropy`),
  largest where the model is least certain (``p = 1/2``).

``p`` should be the probability of *reading* 1 (include the sensor's false
positive/negative rates if the caller models them).  ``0 log 0 = 0`` exactly
(``scipy.special.xlogy``), so probabilities 0 and 1 are safe.

Recommended import::

    from ergoloc.baselines.entropy import (
        binary_entropy, mutual_information, prediction_entropy)
"""

from __future__ import annotations

import numpy as np
from scipy.special import xlogy

from ergoloc.validation import check_weights


def _check_probabilities(p, name: str, ndim: int) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.ndim != ndim:
        raise ValueError(f"{name}: must be a {ndim}-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > 1):
        raise ValueError(f"{name}: probabilities must lie in [0, 1]")
    return arr


def binary_entropy(p) -> np.ndarray:
    """Entropy in nats of a Bernoulli(p) variable, elementwise.

    Parameters
    ----------
    p : array_like, any shape
        Probabilities in ``[0, 1]``.

    Returns
    -------
    ndarray, same shape as ``p``
        ``-p log p - (1 - p) log(1 - p)``, exactly 0 at ``p = 0`` and ``p = 1``
        and ``log 2`` at ``p = 1/2``.
    """
    arr = np.asarray(p, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > 1):
        raise ValueError("p: probabilities must lie in [0, 1]")
    return -xlogy(arr, arr) - xlogy(1.0 - arr, 1.0 - arr)


def prediction_entropy(p) -> np.ndarray:
    """Stage-1 EER score: entropy of the predicted reading at each point.

    Parameters
    ----------
    p : array_like, shape (N,)
        Model prediction ``p(y = 1 | s_j)`` at the ``N`` candidate points.

    Returns
    -------
    scores : ndarray, shape (N,)
        ``H_b(p_j)`` in nats, in ``[0, log 2]``.
    """
    return binary_entropy(_check_probabilities(p, "p", 1))


def mutual_information(p, weights) -> np.ndarray:
    """Stage-2 EER score: ``I(theta; y)`` at each candidate point for a particle belief.

    Parameters
    ----------
    p : array_like, shape (P, N)
        ``p[i, j] = p(y = 1 | theta_i, s_j)`` for particle ``i`` at point ``j``.
    weights : array_like, shape (P,)
        Particle weights, ``>= 0`` with a positive sum; normalised here.

    Returns
    -------
    scores : ndarray, shape (N,)
        ``H_b(sum_i w_i p_ij) - sum_i w_i H_b(p_ij)`` in nats, in ``[0, log 2]``
        (non-negative by concavity of ``H_b``; rounding below 0 is set to 0).
    """
    prob = _check_probabilities(p, "p", 2)
    w = check_weights("weights", weights, prob.shape[0])
    w = w / w.sum()
    marginal = np.clip(w @ prob, 0.0, 1.0)
    conditional = w @ binary_entropy(prob)
    return np.maximum(binary_entropy(marginal) - conditional, 0.0)
