"""Kinematic simulated robot (paper Sec. VII-A).

The state follows the control-affine model ``x_dot = g(x) + h(x) u``
(paper Eq. 2) with the input held constant over each :meth:`step`, integrated
by ``dynamics.step`` in sub-steps of at most ``max_substep`` seconds.  After
every sub-step the box ``[lower, upper]`` acts as a hard wall through
``dynamics.confine``: the explored coordinates are clamped to the box and a
velocity component pointing out of the box at a wall is set to zero (the
robot stops against the wall and slides along it).

The sensor samples at ``rate_hz`` on the fixed clock ``t_k = k / rate_hz``
(``k = 0`` at reset), independent of the control step: a step from ``t`` to
``t + duration`` takes every sample with ``t < t_k <= t + duration``, at the
state reached by integrating exactly to ``t_k``.  At 20 Hz with 0.05 s steps
that is one sample at the end of each step; at 50 Hz with 0.1 s steps, five
samples 0.02 s apart.  The robot works in the model frame with an
:class:`~ergoloc.world.environment.Environment` or in the search space with
a :class:`~ergoloc.world.environment.MovedEnvironment`.

A world that moves during a run (``moves``): from each move's time ``at`` on
the sensor reads that move's environment; a sample at ``t_k >= at`` reads the
new one.  The robot itself is not displaced: the overlap sensor lets the
sensing point lie inside an object, so an object may land on it.

Recommended import::

    from ergoloc.world.kinematic import KinematicRobot
"""

from __future__ import annotations

import math

import numpy as np

from ergoloc.grids import as_box
from ergoloc.validation import (
    check_array,
    check_bounded,
    check_event_times,
    check_generator,
    check_instance,
    check_positive,
)
from ergoloc.world.robot import (
    NO_GENERATOR,
    Lifecycle,
    Observation,
    RobotDescription,
    RunRecord,
)
from ergoloc.world.sensor import ContactSensor

_CLOCK_TOL = 1e-9
"""Relative slack on sample times against accumulated rounding of the clock."""


class KinematicRobot:
    """Simulated robot with a geometric contact sensor (implements ``Robot``).

    Parameters
    ----------
    dynamics : ergoloc.dynamics.ControlAffine
        Robot model: ``n_state``, ``n_control``, ``explore_index``,
        ``u_max``, ``step``, ``initial_state``, ``confine``.
    environment : Environment or MovedEnvironment
        Objects the sensor reads (``dim`` and ``contains``).
    sensor : ContactSensor
        Must be in ``"overlap"`` mode.
    lower, upper : array_like, shape (v,)
        The walls: the box the sensing point stays in.
    x0_position : array_like, shape (v,)
        Start position (at rest), inside the box.
    rng : numpy.random.Generator, optional
        Source of sensor noise; replaced by ``default_rng(seed)`` on
        ``reset(seed)``.  Without either, :meth:`reset` raises: randomness
        only ever comes from a generator the caller chose.
    max_substep : float
        Longest integration sub-step in seconds, > 0.
    moves : sequence of (float, environment)
        ``(at, environment)`` pairs, ``at`` in seconds since reset, strictly
        increasing and > 0: from ``at`` on the sensor reads ``environment``
        (same dimension) instead.  Default none: the world never moves.

    Attributes
    ----------
    description : RobotDescription
        ``n_control`` of the dynamics; contact margin and sample travel 0
        (the sensing point enters objects and reads where it is).
    """

    def __init__(self, dynamics, environment, sensor: ContactSensor, lower, upper, x0_position,
                 rng: np.random.Generator | None = None, max_substep: float = 0.01,
                 moves=()):
        check_instance("sensor", sensor, ContactSensor)
        if sensor.mode != "overlap":
            raise ValueError(f"sensor.mode: the kinematic robot simulates 'overlap' contact only, "
                             f"got {sensor.mode!r} (collisions need a physics backend)")
        try:
            lo, hi = as_box(lower, upper)
        except ValueError as err:
            raise ValueError(f"lower: {err}") from None
        v = len(dynamics.explore_index)
        if lo.size != v:
            raise ValueError(f"lower: must have {v} coordinates (the explored dimension of the "
                             f"dynamics), got {lo.size}")
        if environment.dim != v:
            raise ValueError(f"environment: must be {v}-D like the dynamics, got "
                             f"{environment.dim}-D")
        x0 = check_array("x0_position", x0_position, (v,))
        if np.any(x0 < lo) or np.any(x0 > hi):
            raise ValueError(f"x0_position: must lie in the box {lo.tolist()} - {hi.tolist()}, "
                             f"got {x0.tolist()}")
        if rng is not None:
            check_generator("rng", rng)
        substep = check_positive("max_substep", max_substep)
        self.move_times = check_event_times("moves", [at for at, _ in moves])
        for i, (_, moved) in enumerate(moves):
            if moved.dim != v:
                raise ValueError(f"moves[{i}]: the environment must be {v}-D, got {moved.dim}-D")
        self.dynamics = dynamics
        self.environment = environment
        self.environments = (environment, *(moved for _, moved in moves))
        self.sensor = sensor
        self.lower = lo
        self.upper = hi
        self.x0_position = x0
        self.max_substep = substep
        self._rng = rng
        self._u_max = np.asarray(dynamics.u_max, dtype=float)
        self._x: np.ndarray | None = None
        self._t = 0.0
        self._next_sample = 0
        self._lifecycle = Lifecycle()
        self.description = RobotDescription(n_control=dynamics.n_control)

    # --- state --------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time since reset in seconds."""
        return self._t

    @property
    def state(self) -> np.ndarray:
        """Current state, shape ``(n,)`` (a copy)."""
        self._lifecycle.check_step()
        return self._x.copy()

    @property
    def position(self) -> np.ndarray:
        """Current sensing-point position, shape ``(v,)``."""
        return self.state[self.dynamics.explore_index]

    # --- Robot protocol -----------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> Observation:
        """Start at rest at ``x0_position`` with one sensor sample at ``t = 0``.

        Parameters
        ----------
        seed : int, optional
            Reseeds the noise generator with ``default_rng(seed)``; without it
            the generator continues where it was.
        """
        self._lifecycle.check_reset()
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if self._rng is None:
            raise ValueError(NO_GENERATOR)
        self._x = self.dynamics.initial_state(self.x0_position)
        self._t = 0.0
        self._next_sample = 1
        self._lifecycle.start()
        pos = self._x[self.dynamics.explore_index][None, :]
        return self._observation(np.zeros(1), pos)

    def step(self, u, duration: float) -> Observation:
        """Hold ``u`` for ``duration`` seconds and return the new observation.

        Parameters
        ----------
        u : array_like, shape (m,)
            Control with ``|u_i| <= u_max_i``.
        duration : float
            Seconds, > 0.

        Returns
        -------
        Observation
            State at the end of the step and the sensor samples taken in it.
        """
        self._lifecycle.check_step()
        u = check_bounded("u", u, self._u_max, "u_max", (self.dynamics.n_control,))
        dur = check_positive("duration", duration)
        t_end = self._t + dur
        rate = self.sensor.rate_hz
        slack = _CLOCK_TOL * max(self.sensor.period, t_end)
        k_last = math.floor((t_end + slack) * rate)
        ks = np.arange(self._next_sample, k_last + 1)
        sample_t = ks / rate
        positions = np.empty((ks.size, len(self.dynamics.explore_index)))
        for j, ts in enumerate(sample_t):
            # A sample within rounding of the step's end is taken at the end.
            self._advance(u, t_end if ts >= t_end - slack else ts)
            positions[j] = self._x[self.dynamics.explore_index]
        self._advance(u, t_end)
        self._next_sample = k_last + 1
        return self._observation(sample_t, positions)

    def run_record(self) -> RunRecord:
        """An empty record: the robot keeps no log, has no pose to lose and no watchdog."""
        return RunRecord()

    def close(self) -> None:
        """Nothing to release for a simulated robot; afterwards it refuses to run."""
        self._lifecycle.close()

    # --- internals ----------------------------------------------------------------------------
    def _advance(self, u: np.ndarray, t_target: float) -> None:
        """Integrate up to time ``t_target`` in equal sub-steps with the walls applied."""
        span = t_target - self._t
        if span <= 0.0:
            return
        n = max(1, math.ceil(span / self.max_substep - _CLOCK_TOL))
        h = span / n
        for _ in range(n):
            self._x = self.dynamics.confine(self.dynamics.step(self._x, u, h),
                                            self.lower, self.upper)
        self._t = t_target

    def _contains(self, sample_t: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """Whether each sample lies in an object of the world at its time."""
        segment = np.searchsorted(self.move_times, sample_t, side="right")
        out = np.zeros(len(positions), dtype=bool)
        for k in np.unique(segment):
            at = segment == k
            out[at] = self.environments[k].contains(positions[at])
        return out

    def _observation(self, sample_t: np.ndarray, positions: np.ndarray) -> Observation:
        readings = self.sensor.corrupt(self._contains(sample_t, positions), self._rng)
        return Observation(t=self._t, state=self._x.copy(),
                           position=self._x[self.dynamics.explore_index].copy(),
                           sample_t=sample_t, sample_positions=positions,
                           sample_readings=readings)
