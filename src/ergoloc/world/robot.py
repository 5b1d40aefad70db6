"""The robot interface shared by every backend (paper Sec. VIII).

A robot is anything that accepts a control for a duration and reports its
pose and the sensor samples it took meanwhile: the kinematic simulator, the
MuJoCo rolling robot, a real Sphero, or a ROS robot.  The experiment loop is
written against :class:`Robot` only, gymnasium style::

    obs = robot.reset(seed=0)
    while obs.t < t_final:
        u = controller.control(obs.state)
        obs = robot.step(u, dt)

Recommended import::

    from ergoloc.world.robot import Observation, Robot, RobotError
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


class RobotError(RuntimeError):
    """A robot could not go on (lost connection, stale pose, timeout).

    Raised after the backend has commanded a stop; the data recorded so far
    stays valid.
    """


@dataclass(frozen=True)
class Observation:
    """What a robot reports after :meth:`Robot.reset` or :meth:`Robot.step`.

    Attributes
    ----------
    t : float
        Time of the observation in seconds since reset.
    state : ndarray, shape (n,)
        State estimate in the controller's model (e.g. position and velocity
        for a double integrator).
    position : ndarray, shape (v,)
        The explored coordinates (the sensing point).
    sample_t : ndarray, shape (k,)
        Times of the sensor samples taken since the previous observation.
    sample_positions : ndarray, shape (k, v)
        Sensing-point positions at those samples.
    sample_readings : ndarray of int, shape (k,)
        Binary readings (1 = contact or collision).
    info : dict
        Side channel of the backend and its wrappers, gymnasium style (for
        instance ``escapes`` of :class:`~ergoloc.world.escape.EscapingRobot`);
        empty unless a layer reports something.
    """

    t: float
    state: np.ndarray
    position: np.ndarray
    sample_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sample_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    sample_readings: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    info: dict = field(default_factory=dict)


@runtime_checkable
class Robot(Protocol):
    """Protocol implemented by simulated and real robots."""

    def reset(self, seed: int | None = None) -> Observation:
        """Put the robot at its start state and return the first observation."""
        ...

    def step(self, u: np.ndarray, duration: float) -> Observation:
        """Apply control ``u`` (shape ``(m,)``) for ``duration`` seconds."""
        ...

    def close(self) -> None:
        """Stop the robot and release its resources."""
        ...
