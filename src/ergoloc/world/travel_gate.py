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

import dataclasses

import numpy as np

from ergoloc.validation import check_positive
from ergoloc.world.robot import Observation


class TravelGatedRobot:
    """A robot whose free readings are kept only ``min_travel`` away from the last kept one.

    Parameters
    ----------
    robot : Robot
        Any backend (kinematic, MuJoCo, hardware); other attributes are
        reached through the wrapper.
    min_travel : float
        Distance (domain units, > 0) the sensing point must move from the
        last kept reading before a free reading is kept again.

    Notes
    -----
    If the wrapped robot keeps a per-sample log (``recorded()``), the
    wrapper's ``recorded()`` adds ``reported`` (bool, one per logged
    sample): whether the sample was passed on.  Rows logged during a step
    that raised (a hardware stop) were never passed on and are marked
    False.
    """

    def __init__(self, robot, min_travel: float):
        self.robot = robot
        self.min_travel = check_positive("min_travel", min_travel)
        self._anchor: np.ndarray | None = None
        self._reported: list[np.ndarray] = []

    def reset(self, seed: int | None = None) -> Observation:
        """Reset the wrapped robot; the start position is the first reference point."""
        obs = self.robot.reset(seed)
        self._anchor = np.asarray(obs.position, dtype=float).copy()
        self._reported = []
        return obs

    def step(self, u, duration: float) -> Observation:
        """Step the wrapped robot and pass on the samples the gate keeps."""
        if self._anchor is None:
            raise ValueError("reset: call reset() before step()")
        obs = self.robot.step(u, duration)
        keep = self._gate(np.asarray(obs.sample_positions, dtype=float),
                          np.asarray(obs.sample_readings))
        self._reported.append(keep)
        return dataclasses.replace(obs, sample_t=obs.sample_t[keep],
                                   sample_positions=obs.sample_positions[keep],
                                   sample_readings=obs.sample_readings[keep])

    def _gate(self, positions: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """Mask of kept samples, shape (k,); moves the reference point along."""
        keep = np.zeros(readings.shape[0], dtype=bool)
        for i in range(readings.shape[0]):
            if readings[i] or np.linalg.norm(positions[i] - self._anchor) >= self.min_travel:
                keep[i] = True
                self._anchor = positions[i].copy()
        return keep

    def close(self) -> None:
        """Close the wrapped robot."""
        self.robot.close()

    def __getattr__(self, name: str):
        if name == "robot" or name.startswith("__"):
            raise AttributeError(name)
        inner = getattr(self.robot, name)
        if name != "recorded" or not callable(inner):
            return inner

        def recorded() -> dict[str, np.ndarray]:
            log = dict(inner())
            reported = (np.concatenate(self._reported) if self._reported
                        else np.zeros(0, dtype=bool))
            n = len(log["t"])
            if reported.size > n:
                raise ValueError(f"recorded: {n} logged samples but {reported.size} gated; "
                                 "the wrapped robot must log one row per sensor sample")
            log["reported"] = np.r_[reported, np.zeros(n - reported.size, dtype=bool)]
            return log

        return recorded
