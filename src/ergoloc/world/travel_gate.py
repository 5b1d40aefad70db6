"""Free readings reported by displacement, not per unit of time.

The Bayes updates of the paper (the measurement model of Sec. V-A and the
pose update of Eq. 9) treat every reading as an independent draw of
``p(y | s)``.  A sensor sampled on a clock breaks that assumption whenever
the robot stands still: pressed against an object, stalled, or waiting for
its drive, it reads "no collision" again and again at the same point.  A
collision sensor (an IMU impact detector) only fires at the impact, so the
long pushes that follow it fill the collision boundary with free readings:
stage 1 learns that a boundary is mostly free (on the Sphero scenario
without the gate, p on the boundary was only 5-8 times its free-space
value), and stage 2 weighs a pose by how long the robot happened to push
somewhere.

:class:`TravelGatedRobot` wraps any :class:`ergoloc.world.robot.Robot` and
keeps a free reading (``y = 0``) only when the sensing point has moved at
least ``min_travel`` (domain units) from the last kept reading.  Every
contact reading (``y = 1``) is kept and becomes the new reference point.
The distance is the straight-line displacement from that reference point,
not the path length, so a robot circling within ``min_travel`` reports no
free readings.  The readings then sample space rather than time, which is
what the model ``p(y = 1 | s)`` is a function of.  Positions and states are
untouched; the sensor samples, and so what a controller observes of them,
are thinned.

A robot that stays in contact or rolls slowly otherwise reports the same
spot many times, and the learner weighs those repeated readings as
independent evidence; the measurement behind the bundled ``sphero-experiment``
setting is in the design notes of the documentation.

Recommended import::

    from ergoloc.world.travel_gate import TravelGatedRobot
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_positive
from ergoloc.world.robot import Observation
from ergoloc.world.sample_filter import SampleFilterRobot


class TravelGatedRobot(SampleFilterRobot):
    """A robot whose free readings are kept only ``min_travel`` away from the last kept one.

    Parameters
    ----------
    robot : Robot
        Any backend (kinematic, MuJoCo, hardware) or another wrapper.
    min_travel : float
        Distance (domain units, > 0) the sensing point must move from the
        last kept reading before a free reading is kept again.

    Notes
    -----
    ``run_record().log["reported"]`` marks the samples passed on (see
    :class:`~ergoloc.world.sample_filter.SampleFilterRobot`).
    """

    def __init__(self, robot, min_travel: float):
        super().__init__(robot)
        self.min_travel = check_positive("min_travel", min_travel)
        self._anchor: np.ndarray | None = None

    def _started(self, obs: Observation) -> None:
        """The start position is the first reference point."""
        self._anchor = np.asarray(obs.position, dtype=float).copy()

    def _keep(self, positions: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """Mask of kept samples, shape (k,); moves the reference point along."""
        keep = np.zeros(readings.shape[0], dtype=bool)
        for i in range(readings.shape[0]):
            if readings[i] or np.linalg.norm(positions[i] - self._anchor) >= self.min_travel:
                keep[i] = True
                self._anchor = positions[i].copy()
        return keep
