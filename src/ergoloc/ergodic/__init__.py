"""Ergodic exploration: cosine basis, metric, trajectory statistics, ergodic SAC.

Paper Sec. IV: Eq. 3 (metric), Eq. 4 (target coefficients), Algorithm 1.

Recommended import::

    from ergoloc.ergodic import CosineBasis, ErgodicSAC, TrajectoryStatistics, ergodic_metric
"""

from ergoloc.ergodic.basis import CosineBasis
from ergoloc.ergodic.metric import ergodic_metric, metric_gradient
from ergoloc.ergodic.sac import ErgodicSAC
from ergoloc.ergodic.statistics import TrajectoryStatistics

__all__ = [
    "CosineBasis",
    "ErgodicSAC",
    "TrajectoryStatistics",
    "ergodic_metric",
    "metric_gradient",
]
