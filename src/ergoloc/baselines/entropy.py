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
  nats (:func:`mutual_information`, which lives with the reading model in
  :mod:`ergoloc.noise`).  The result does not depend on how the
  particles discretise theta.
- **Stage 1 (model construction)**: the paper replaces theta by the contact
  event ``y = 1``; the expected reduction is then the entropy of the model's
  prediction at the point, ``H_b(p(y = 1 | s))`` (:func:`prediction_entropy`),
  largest where the model is least certain (``p = 1/2``).

``p`` should be the probability of *reading* 1 (include the sensor's false
positive/negative rates if the caller models them).  ``0 log 0 = 0`` exactly
(``scipy.special.xlogy``), so probabilities 0 and 1 are safe.

Recommended import::

    from ergoloc.baselines.entropy import prediction_entropy
"""

from __future__ import annotations

import numpy as np

from ergoloc.noise import binary_entropy
from ergoloc.validation import check_probabilities

__all__ = ["prediction_entropy"]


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
    return binary_entropy(check_probabilities("p", p, 1))
