"""Quadratic barrier that keeps explored coordinates inside a box.

The cosine basis has zero normal derivative on the walls, so the ergodic
cost alone does not push a robot back into the domain.  The controller adds

    b(x) = sum_i max(0, x_i - (u_i - m_i))^2 + max(0, (l_i + m_i) - x_i)^2

for a margin ``m`` inside the box ``[l, u]``.

Recommended import::

    from ergoloc.ergodic.barrier import box_barrier
"""

from __future__ import annotations

import numpy as np


def box_barrier(points: np.ndarray, inner_lower: np.ndarray,
                inner_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Barrier values and gradients.

    Parameters
    ----------
    points : ndarray, shape (N, v)
    inner_lower, inner_upper : ndarray, shape (v,)
        The box shrunk by the margin, ``l + m`` and ``u - m``.

    Returns
    -------
    cost : ndarray, shape (N,)
    gradient : ndarray, shape (N, v)
    """
    excess = np.maximum(points - inner_upper, 0.0) + np.minimum(points - inner_lower, 0.0)
    return np.sum(excess * excess, axis=1), 2.0 * excess
