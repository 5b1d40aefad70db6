"""The control loop of a stage, one step at a time.

A stage run builds a robot and an informed controller, puts the robot at its
start, then for ``round(duration / dt)`` control steps holds a control for
``dt`` and absorbs what the robot reported: the sensor samples, and whatever
the stage updates with them (the learner of stage 1, the particle filter of
stage 2) and tells the controller.  :class:`StageStepper` does the
bookkeeping; each stage's subclass does the absorbing.

The stage functions drive a stepper with its own controller::

    stepper.reset()
    while not stepper.done:
        stepper.step(stepper.control())

(:meth:`StageStepper.run`), and a gymnasium environment drives the same stepper with an agent's
actions, so the two give the same run when the agent's actions are the
controller's.  Reset, control and step compute with one thread in the
numerical libraries (:mod:`ergoloc.experiments.threads`), so a seeded run
does not depend on the machine's core count.

Recommended import::

    from ergoloc.experiments.stepper import StageStepper
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import numpy as np

from ergoloc.experiments.controllers import InformedController
from ergoloc.experiments.robots import physics_record, run_conditions
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.streams import control_steps
from ergoloc.experiments.threads import ThreadLimit
from ergoloc.names import MAX_FRAMES
from ergoloc.validation import check_positive
from ergoloc.world.escape import longest_stall
from ergoloc.world.hardware.safety import exit_on_terminate
from ergoloc.world.robot import Observation
from ergoloc.world.solid import solid_mask

STALL_RADIUS = 0.03
"""A stall: the robot's centre stays within this distance (domain units) of where it was."""

SOLID_GAP = 0.25
"""Contact band kept in a target ahead of each collision, as a fraction of the robot's
diameter (see :func:`~ergoloc.world.solid.solid_mask`)."""


def solid_depth(scenario, robot) -> float:
    """Diameter of the solid disks of a stage's targets: the robot's with collision sensing.

    Twice the contact margin of the robot's
    :class:`~ergoloc.world.robot.RobotDescription`; 0 (no mask) with overlap
    sensing, where the sensing point enters objects, and for a robot whose
    body size is unknown (margin 0).
    """
    if scenario.sensor.mode != "collision":
        return 0.0
    return 2.0 * robot.description.contact_margin


def frame_indices(n: int) -> np.ndarray:
    """The indices, sorted, of at most :data:`~ergoloc.names.MAX_FRAMES` frames spread
    evenly over ``n`` (all of them when there are no more)."""
    return np.unique(np.linspace(0, n - 1, min(MAX_FRAMES, n)).round().astype(int))


class StageStepper:
    """One run of a stage: a robot, its informed controller and the samples so far.

    A subclass validates its input, calls this constructor (which validates
    the duration), then builds :attr:`robot` and :attr:`controller`.

    Parameters
    ----------
    scenario : Scenario
        The scenario of the run (with any overrides applied); its control
        period ``robot.dt`` and dimension are the stepper's.
    duration : float
        Simulated seconds of the run, > 0; the run has
        :func:`~ergoloc.experiments.streams.control_steps` steps.

    Attributes
    ----------
    scenario : Scenario
    robot : ergoloc.world.robot.Robot
        Built for the stage; closed by :meth:`close`.
    controller : InformedController
    obs : Observation or None
        The latest observation (None before :meth:`reset`).
    step_index : int
        Control steps taken.
    steps : int
        Control steps of the whole run.
    """

    robot: object
    controller: InformedController

    def __init__(self, scenario: Scenario, duration: float):
        check_positive("duration", duration)
        self.scenario = scenario
        self.dt = scenario.robot.dt
        self.dim = scenario.dim
        self.steps = control_steps(duration, self.dt)
        self.duration = float(duration)
        self.obs: Observation | None = None
        self.step_index = 0
        self._sample_t: list[np.ndarray] = []
        self._sample_positions: list[np.ndarray] = []
        self._readings: list[np.ndarray] = []
        self._one_thread = ThreadLimit()

    @property
    def hardware(self) -> bool:
        """Whether the robot is a hardware robot (its description says so): then :meth:`run`
        turns ``SIGTERM`` into ``SystemExit``, so that a terminated run stops the robot on
        its way out."""
        return self.robot.description.hardware

    @property
    def done(self) -> bool:
        """Whether every control step of the run has been taken."""
        return self.step_index >= self.steps

    def reset(self) -> Observation:
        """Put the robot at its start and inform the controller; once per stepper.

        The sample of the start observation is not used by the stage.
        """
        if self.obs is not None:
            raise RuntimeError("reset: a stepper runs once; make a new one for another run")
        with self._one_thread():
            self.obs = self.robot.reset()
            self.controller.reset(self.obs.state)
            self._started()
        return self.obs

    def control(self) -> np.ndarray:
        """The informed controller's control for the next ``dt``, shape (m,)."""
        self._require_running()
        with self._one_thread():
            return self.controller.control(self.obs.state)

    def step(self, u) -> Observation:
        """Hold control ``u`` (shape (m,), within the robot's bounds) for ``dt`` and absorb
        the observation."""
        self._require_running()
        with self._one_thread():
            self.obs = self.robot.step(u, self.dt)
            self.step_index += 1
            if len(self.obs.sample_t):
                self._sample_t.append(self.obs.sample_t)
                self._sample_positions.append(self.obs.sample_positions)
                self._readings.append(self.obs.sample_readings)
                self.controller.observe(self.obs.sample_readings)
            self._absorb(self.obs)
        return self.obs

    def run(self, progress: Callable[[int, int], None] | None = None) -> None:
        """Reset, then take every step with the informed controller's control.

        Parameters
        ----------
        progress : callable, optional
            ``progress(step, steps)`` after each control step.
        """
        with exit_on_terminate() if self.hardware else contextlib.nullcontext():
            self.reset()
            while not self.done:
                self.step(self.control())
                if progress is not None:
                    progress(self.step_index, self.steps)

    def close(self) -> None:
        """Stop the robot and release it."""
        self.robot.close()

    def record(self, scenario: Scenario, environment, dry_run: bool
               ) -> tuple[dict | None, dict, dict]:
        """What the finished run leaves for its result, before :meth:`close`.

        Parameters
        ----------
        scenario : Scenario
            The scenario the stage function was given.
        environment : Environment or MovedEnvironment
            The objects of the stage at its start.
        dry_run : bool
            Whether a hardware backend ran against its stand-ins.

        Returns
        -------
        physics : dict or None
            :func:`~ergoloc.experiments.robots.physics_record`.
        conditions : dict
            :func:`~ergoloc.experiments.robots.run_conditions`.
        motion : dict
            :meth:`motion_metrics`.
        """
        return (physics_record(self.robot, environment),
                run_conditions(self.robot, scenario, dry_run), self.motion_metrics())

    @property
    def has_samples(self) -> bool:
        """Whether any step has brought a sensor sample."""
        return bool(self._sample_t)

    @property
    def sample_t(self) -> np.ndarray:
        """Times of every sample of the steps so far, shape (k,), s."""
        return np.concatenate(self._sample_t) if self._sample_t else np.zeros(0)

    @property
    def sample_positions(self) -> np.ndarray:
        """Positions of those samples, shape (k, v)."""
        if not self._sample_positions:
            return np.zeros((0, self.dim))
        return np.concatenate(self._sample_positions)

    @property
    def readings(self) -> np.ndarray:
        """Readings of those samples, int, shape (k,)."""
        return (np.concatenate(self._readings) if self._readings else np.zeros(0)).astype(int)

    def motion_metrics(self) -> dict:
        """How the robot moved: ``longest_stall_s`` and ``escapes`` (metrics.json fields).

        ``longest_stall_s`` is :func:`~ergoloc.world.escape.longest_stall` of
        the reported samples within :data:`STALL_RADIUS` up to the end of the
        run; ``escapes`` counts the escapes of a robot wrapped in
        :class:`~ergoloc.world.escape.EscapingRobot` (0 otherwise).
        """
        end = self.obs.t if self.obs is not None else 0.0
        return {"longest_stall_s": longest_stall(self.sample_t, self.sample_positions,
                                                 STALL_RADIUS, end),
                "escapes": int(self.obs.info.get("escapes", 0)) if self.obs is not None else 0}

    def _reachable(self, density: np.ndarray, points: np.ndarray) -> np.ndarray:
        """``density`` set to zero where the robot has found the world solid.

        A collision-sensing robot can never be inside an object, so a target
        with mass there keeps pulling it into the object (paper Sec. VIII: the
        target is a density over the robot's positions).  The solid part is
        :func:`~ergoloc.world.solid.solid_mask` of the samples so far, with
        disks of :func:`solid_depth` (0: the density is returned as is).

        Parameters
        ----------
        density : ndarray
            Target on a grid (image convention).
        points : ndarray, shape (density.size, v)
            The grid's cell centres, in the same order.
        """
        depth = solid_depth(self.scenario, self.robot)
        if depth <= 0 or not self.has_samples:
            return density
        solid = solid_mask(points, self.sample_positions, self.readings, depth,
                           SOLID_GAP * depth)
        return np.where(solid.reshape(density.shape), 0.0, density)

    def _require_running(self) -> None:
        if self.obs is None:
            raise RuntimeError("reset: call reset() before stepping")
        if self.done:
            raise RuntimeError(f"step: the run is over after {self.steps} steps")

    def _started(self) -> None:
        """Inform the controller once the robot is at its start (subclasses)."""

    def _absorb(self, obs: Observation) -> None:
        """Use the observation of a step, its samples already recorded (subclasses)."""
