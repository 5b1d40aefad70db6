"""Injected faults of the simulated robots (scenario section ``[faults]``).

- ``dropout``: :class:`DropoutRobot` loses each sensor sample with a fixed
  probability, independently, as a lossy radio link or a busy sensor
  thread would: the sample is gone, reading and position alike.
- ``tracker_outages``: intervals without a pose on the physics backend;
  applied by :class:`~ergoloc.world.physics.mujoco_robot.MujocoRobot`
  itself (its tracker captures no frame then), with the stale-pose handling
  of the hardware (:class:`~ergoloc.world.pose_hold.PoseHold`).

Tracker noise and latency are the robot's own options, false contacts and
misses the sensor's (``[sensor]``).

Recommended import::

    from ergoloc.world.faults import DropoutRobot, check_outages
"""

from __future__ import annotations

import math

import numpy as np

from ergoloc.validation import check_generator, check_rate
from ergoloc.world.robot import Observation
from ergoloc.world.sample_filter import SampleFilterRobot

DROPOUT_BRANCH = 1
"""Branch of a reset's seed that the losses draw from (the wrapped robot draws from the seed)."""


class DropoutRobot(SampleFilterRobot):
    """A robot that loses each sensor sample with probability ``dropout``.

    Parameters
    ----------
    robot : Robot
        Any backend or another wrapper.
    dropout : float
        Probability that a sample is lost, in [0, 1).
    rng : numpy.random.Generator
        One uniform draw per sample; ``reset(seed)`` replaces it with
        ``default_rng(SeedSequence([seed, DROPOUT_BRANCH]))``, a stream
        apart from the wrapped robot's, so that a seeded run repeats.
    """

    def __init__(self, robot, dropout: float, rng: np.random.Generator):
        value = check_rate("dropout", dropout)
        check_generator("rng", rng)
        super().__init__(robot)
        self.dropout = value
        self.rng = rng

    def reset(self, seed: int | None = None) -> Observation:
        """Reset the wrapped robot; with a seed, the losses restart from that seed too."""
        obs = super().reset(seed)
        if seed is not None:
            self.rng = np.random.default_rng(np.random.SeedSequence([int(seed), DROPOUT_BRANCH]))
        return obs

    def _keep(self, positions: np.ndarray, readings: np.ndarray) -> np.ndarray:
        return self.rng.random(readings.shape[0]) >= self.dropout


def check_outages(outages) -> list[tuple[float, float]]:
    """Validated outage intervals ``[(start, end), ...]`` (s since reset), sorted.

    Raises
    ------
    ValueError
        ``tracker_outages[i]: ...`` for an interval that is not two finite
        times with ``0 <= start < end``.
    """
    checked = []
    for i, interval in enumerate(outages or ()):
        values = list(interval)
        if len(values) != 2 or not all(math.isfinite(float(v)) for v in values):
            raise ValueError(f"tracker_outages[{i}]: must be two finite times [start, end], "
                             f"got {values}")
        start, end = (float(v) for v in values)
        if not 0.0 <= start < end:
            raise ValueError(f"tracker_outages[{i}]: must satisfy 0 <= start < end, got "
                             f"[{start:g}, {end:g}]")
        checked.append((start, end))
    return sorted(checked)


def in_outage(outages: list[tuple[float, float]], t: float) -> bool:
    """Whether time ``t`` (s) falls in one of the intervals ``[start, end)``."""
    return any(start <= t < end for start, end in outages)
