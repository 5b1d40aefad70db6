"""The robot interface shared by every backend (paper Sec. VIII).

A robot is anything that accepts a control for a duration and reports its
pose and the sensor samples it took meanwhile: the kinematic simulator, the
MuJoCo rolling robot, a real Sphero, or a ROS robot.  The experiment loop is
written against :class:`Robot` only, gymnasium style::

    obs = robot.reset(seed=0)
    while obs.t < t_final:
        u = controller.control(obs.state)
        obs = robot.step(u, dt)
    record = robot.run_record()
    robot.close()

Besides the observations a robot tells two things, both explicitly:

- :attr:`Robot.description`, a :class:`RobotDescription` fixed when the
  robot is built: the length of a control, the distance from the sensing
  point to an object it touches, how far a reading may be placed from the
  touch, and whether it is real hardware;
- :meth:`Robot.run_record`, a :class:`RunRecord` of the run so far (also
  after a :class:`RobotError`): its per-sample log, the physics scene, how
  often a stale pose or a late step stopped it.

A wrapper (:class:`RobotWrapper`) forwards both to the robot it wraps and
changes only what it documents.  Every backend and wrapper keeps the order
of calls with a :class:`Lifecycle`, so that misuse fails alike everywhere:
:class:`RobotUsageError` ``"reset: call reset() before step()"`` for a step
before the first reset, ``"close: ..."`` for a call after :meth:`Robot.close`
(which may itself be called again).  A bad control or duration raises
``ValueError`` through :mod:`ergoloc.validation` (``"u: ..."``,
``"duration: ..."``), a simulated robot built without a generator and
reset without a seed one :data:`NO_GENERATOR`.  :func:`ergoloc.world.check_robot.check_robot` checks
all of this on a robot.

Recommended import::

    from ergoloc.world.robot import Observation, Robot, RobotDescription, RobotError, RunRecord
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ergoloc.validation import check_integer, check_non_negative

#: The message of a step before the first reset.
RESET_FIRST = "reset: call reset() before step()"
#: The message of a reset or step after close.
CLOSED = "close: the robot is closed; build a new one to run again"
#: The message of a simulated robot's reset without a seed when it was built without a generator.
NO_GENERATOR = ("seed: the robot has no noise generator; pass rng= to the constructor or "
                "reset(seed=...)")


class RobotError(RuntimeError):
    """A robot could not go on (lost connection, stale pose, timeout).

    Raised after the backend has commanded a stop; the data recorded so far
    stays valid.
    """


class RobotUsageError(RuntimeError, ValueError):
    """A robot called out of order: stepped before its first reset, or used after close.

    The robot's state, not an argument, is wrong (a ``RuntimeError``); like
    every other misuse of the interface it is also a ``ValueError``, which
    the command line reports as bad input.  The message is
    :data:`RESET_FIRST` or :data:`CLOSED`.
    """


class Lifecycle:
    """The order of a robot's calls: ``step`` after a ``reset``, nothing after ``close``.

    A backend or wrapper calls :meth:`check_reset` first thing in ``reset``
    and :meth:`start` once the reset succeeded, :meth:`check_step` first
    thing in ``step``, and releases its resources in ``close`` only when
    :meth:`close` returns True.

    Attributes
    ----------
    started : bool
        A reset has succeeded.
    closed : bool
        ``close`` has been called.
    """

    def __init__(self):
        self.started = False
        self.closed = False

    def check_reset(self) -> None:
        """Raise :class:`RobotUsageError` after close."""
        if self.closed:
            raise RobotUsageError(CLOSED)

    def start(self) -> None:
        """Record a successful reset."""
        self.started = True

    def check_step(self) -> None:
        """Raise :class:`RobotUsageError` after close or before the first reset."""
        self.check_reset()
        if not self.started:
            raise RobotUsageError(RESET_FIRST)

    def close(self) -> bool:
        """Record the close; True the first time (release the resources then)."""
        first = not self.closed
        self.closed = True
        return first


@dataclass(frozen=True)
class RobotDescription:
    """What a robot tells about itself, fixed when it is built.

    Attributes
    ----------
    n_control : int
        Length ``m`` of a control ``u``, >= 1.
    contact_margin : float
        How far (domain units, >= 0) the sensing point is from an object
        when the sensor reports it: 0 for a sensing point that enters
        objects (the kinematic ``overlap`` sensor), the body radius for a
        robot that senses collisions and stops at the surface.  Stage 1 is
        scored against the objects grown by it.
    sample_travel : float
        How far (domain units, >= 0) from the touch a contact reading may be
        placed: the farthest the robot moves between two samples when a
        collision event is latched until the next sample (the hardware
        loop); 0 when readings are placed where they happened.
    hardware : bool
        A real robot paced in real time (also when its link is a stand-in
        of a dry run): a seeded reset does not repeat it, and a terminated
        run must stop it.
    """

    n_control: int
    contact_margin: float = 0.0
    sample_travel: float = 0.0
    hardware: bool = False

    def __post_init__(self):
        object.__setattr__(self, "n_control", check_integer("n_control", self.n_control, 1))
        object.__setattr__(self, "contact_margin",
                           check_non_negative("contact_margin", self.contact_margin))
        object.__setattr__(self, "sample_travel",
                           check_non_negative("sample_travel", self.sample_travel))
        object.__setattr__(self, "hardware", bool(self.hardware))


@dataclass(frozen=True)
class RunRecord:
    """What a robot leaves of its run since the last reset, beyond the observations.

    Available during and after a run, also after a :class:`RobotError`.

    Attributes
    ----------
    log : dict of str to ndarray
        The backend's log; empty for a robot that keeps none (the kinematic
        robot).  One row per sensor sample the backend took, keys as the
        backend documents: ``t`` (k,), ``position`` (k, v), ``velocity``
        (k, v), ``reading`` (k,) and ``command_velocity`` (k, v) on the
        MuJoCo and hardware robots; the physics' ground truth
        ``true_position`` (k, v), ``contact`` (k,), ``contact_object`` (k,)
        (-1 none, -2 wall), ``qpos`` (k, nq) and ``objects_pose`` (k, 3)
        (the objects' rigid motion in a world that moves) on the MuJoCo
        robot, with its events (``detection_t``, ``bump_*``); ``pose_age``
        (k,) on the hardware.  A wrapper that passes on only some samples adds
        ``reported`` (k,) bool.  Positions are in domain units.
    scene : object or None
        The physics scene the ``qpos`` rows belong to (the MuJoCo robot's
        :class:`~ergoloc.world.physics.scene.Scene`, for the animation);
        None without physics.
    pose_holds : int or None
        How often a stale pose stopped the robot; None for a robot with no
        pose to lose (the kinematic robot).
    late_step_stops : int or None
        How often the next step came too late and the watchdog stopped the
        robot; None for a robot without a step watchdog (the simulations).
    """

    log: dict = field(default_factory=dict)
    scene: object | None = None
    pose_holds: int | None = None
    late_step_stops: int | None = None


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
    """Protocol implemented by simulated and real robots (see the module docstring)."""

    @property
    def description(self) -> RobotDescription:
        """What the robot tells about itself (:class:`RobotDescription`)."""
        ...

    def reset(self, seed: int | None = None) -> Observation:
        """Put the robot at its start state and return the first observation."""
        ...

    def step(self, u: np.ndarray, duration: float) -> Observation:
        """Apply control ``u`` (shape ``(m,)``) for ``duration`` seconds."""
        ...

    def run_record(self) -> RunRecord:
        """What the run since the last reset left (:class:`RunRecord`)."""
        ...

    def close(self) -> None:
        """Stop the robot and release its resources; calling it again does nothing."""
        ...


class RobotWrapper:
    """A robot around another one that forwards every call of :class:`Robot` to it.

    Subclasses override what they change (the controls, the samples passed
    on, the ``info`` side channel) and nothing else: the description and
    the run record are the wrapped robot's unless a subclass says otherwise.

    Parameters
    ----------
    robot : Robot
        Any backend or another wrapper.
    """

    def __init__(self, robot):
        self.robot = robot
        self._lifecycle = Lifecycle()

    @property
    def description(self) -> RobotDescription:
        """The wrapped robot's."""
        return self.robot.description

    def reset(self, seed: int | None = None) -> Observation:
        """Reset the wrapped robot."""
        self._lifecycle.check_reset()
        obs = self.robot.reset(seed)
        self._lifecycle.start()
        return obs

    def step(self, u, duration: float) -> Observation:
        """Step the wrapped robot."""
        self._lifecycle.check_step()
        return self.robot.step(u, duration)

    def run_record(self) -> RunRecord:
        """The wrapped robot's."""
        return self.robot.run_record()

    def close(self) -> None:
        """Close the wrapped robot (once)."""
        if self._lifecycle.close():
            self.robot.close()
