"""A robot wrapper that passes on only some of the sensor samples of each step.

:class:`SampleFilterRobot` is the shared part of the wrappers that thin the
samples a robot reports -- the travel gate
(:class:`~ergoloc.world.travel_gate.TravelGatedRobot`) and the injected
sample loss (:class:`~ergoloc.world.faults.DropoutRobot`): it steps the
wrapped robot, asks the subclass which samples to keep, and passes the
rest of the observation on untouched.  Wrappers stack; the run record of
the outermost tells for every logged sample whether it reached the caller
(``log["reported"]``).

Recommended import::

    from ergoloc.world.sample_filter import SampleFilterRobot
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ergoloc.world.robot import Observation, RobotWrapper, RunRecord


class SampleFilterRobot(RobotWrapper):
    """Passes on the samples :meth:`_keep` selects; everything else is the wrapped robot's.

    Parameters
    ----------
    robot : Robot
        Any backend or another wrapper.

    Notes
    -----
    If the wrapped robot keeps a log (``run_record().log``), the wrapper's
    run record adds (or narrows) ``reported`` (bool, one per logged
    sample): whether the sample was passed on.  Rows logged during a step
    that raised (a hardware stop) were never passed on and are marked
    False.
    """

    def __init__(self, robot):
        super().__init__(robot)
        self._reported: list[np.ndarray] = []

    def reset(self, seed: int | None = None) -> Observation:
        """Reset the wrapped robot and the filter."""
        obs = super().reset(seed)
        self._reported = []
        self._started(obs)
        return obs

    def step(self, u, duration: float) -> Observation:
        """Step the wrapped robot and pass on the samples kept."""
        obs = super().step(u, duration)
        keep = self._keep(np.asarray(obs.sample_positions, dtype=float),
                          np.asarray(obs.sample_readings))
        self._reported.append(keep)
        return dataclasses.replace(obs, sample_t=obs.sample_t[keep],
                                   sample_positions=obs.sample_positions[keep],
                                   sample_readings=obs.sample_readings[keep])

    def run_record(self) -> RunRecord:
        """The wrapped robot's record, its log with ``reported`` (see the class notes)."""
        record = self.robot.run_record()
        if not record.log:
            return record
        return dataclasses.replace(record, log=self._reported_log(record.log))

    def _started(self, obs: Observation) -> None:
        """Start the filter from the first observation (subclasses)."""

    def _keep(self, positions: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """Mask of the samples to pass on, shape (k,) (subclasses)."""
        raise NotImplementedError

    def _reported_log(self, log: dict) -> dict[str, np.ndarray]:
        log = dict(log)
        mine = np.concatenate(self._reported) if self._reported else np.zeros(0, dtype=bool)
        passed = np.asarray(log.get("reported", np.ones(len(log["t"]), dtype=bool)), dtype=bool)
        where = np.flatnonzero(passed)
        if mine.size > where.size:
            raise ValueError(f"run_record: {where.size} logged samples but {mine.size} filtered; "
                             "the wrapped robot must log one row per sensor sample")
        reported = np.zeros(passed.size, dtype=bool)
        reported[where[:mine.size]] = mine
        log["reported"] = reported
        return log
