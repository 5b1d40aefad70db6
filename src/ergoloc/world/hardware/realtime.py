"""Real-time robot loop shared by the hardware adapters (paper Sec. VIII).

:class:`RealtimeRobot` implements :class:`ergoloc.world.robot.Robot` on top of
a :class:`Transport` (a Sphero over Bluetooth, a ROS robot over rosbridge):

- ``step(u, duration)`` turns the double-integrator acceleration ``u`` into
  a velocity command (:class:`~ergoloc.world.physics.drive.VelocityCommand`),
  sends it once, then paces itself on a monotonic clock until ``duration``
  has elapsed.  Meanwhile it polls the transport at ``poll_hz``: new poses
  feed an alpha-beta filter (the state estimate, as in the simulation) and
  collision events are latched.
- Sensor samples are taken on the grid ``k / rate_hz`` seconds after reset:
  reading 1 if a collision event arrived since the previous sample, the
  position is the filtered pose.
- The safety rules of :mod:`~ergoloc.world.hardware.safety` apply at every
  poll; on a violation the robot is stopped and
  :class:`~ergoloc.world.robot.RobotError` raised.  Everything recorded up to
  then stays available from :meth:`RealtimeRobot.run_record`.  A stale pose
  first only stops the robot (no sample is taken while it holds); the run
  goes on when a pose is back (:class:`~ergoloc.world.pose_hold.PoseHold`).
- Every other way out of :meth:`~RealtimeRobot.reset` or
  :meth:`~RealtimeRobot.step` -- a rejected command, any exception, a
  ``KeyboardInterrupt``, a ``SystemExit`` from ``SIGTERM`` -- commands a stop
  before it propagates, and a watchdog thread
  (:class:`~ergoloc.world.hardware.safety.StepWatchdog`) stops the robot
  when a step overruns ``step_timeout``, also while a transport call hangs
  (the step then raises), and when the next step does not come within
  ``step_timeout`` of the previous one (the next step drives again; such
  pauses are counted in ``step_watchdog.pauses``, the run record's
  ``late_step_stops``).
- A robot that cannot be reached at reset raises a one-line
  :class:`~ergoloc.world.robot.RobotError` ``"<name>: cannot reach the robot
  (...)"``.

Positions and velocities are in domain units; the transport converts to and
from its own units.

Recommended import::

    from ergoloc.world.hardware.realtime import RealtimeRobot, Transport
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from typing import Protocol, runtime_checkable

import numpy as np

from ergoloc.validation import check_box, check_interval, check_non_negative, check_positive
from ergoloc.world.hardware.safety import (
    Clock,
    PoseWatchdog,
    SafetyConfig,
    StepWatchdog,
    SystemClock,
    as_safety_config,
    stop_and_raise,
)
from ergoloc.world.physics.drive import VelocityCommand
from ergoloc.world.physics.tracker import AlphaBetaFilter
from ergoloc.world.pose_hold import PoseHold
from ergoloc.world.robot import Lifecycle, Observation, RobotDescription, RobotError, RunRecord

_EPS_T = 1e-9


@runtime_checkable
class Transport(Protocol):
    """What a hardware link provides to :class:`RealtimeRobot`.

    Attributes
    ----------
    name : str
        Short name used in error messages.
    """

    name: str

    def open(self) -> None:
        """Connect (idempotent); raise on failure."""
        ...

    def connected(self) -> bool:
        """Whether the link is up."""
        ...

    def send_velocity(self, v: np.ndarray) -> None:
        """Command planar velocity ``v`` (2,) in domain units / s."""
        ...

    def stop(self) -> None:
        """Command zero velocity."""
        ...

    def pose(self) -> tuple[int, np.ndarray] | None:
        """Latest ``(seq, position (2,))`` in domain units; ``seq`` changes per pose."""
        ...

    def take_collisions(self) -> int:
        """Number of collision events since the previous call."""
        ...

    def close(self) -> None:
        """Release the link."""
        ...


class CountedCollisions:
    """Base of the transports whose collision events arrive on a callback thread.

    A callback calls :meth:`_count_collision`; the robot loop takes the count
    with :meth:`take_collisions`.  ``_lock`` also guards whatever else a
    subclass's callbacks share with the loop.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._collisions = 0

    def _count_collision(self) -> None:
        with self._lock:
            self._collisions += 1

    def take_collisions(self) -> int:
        """Collision events since the previous call."""
        with self._lock:
            n, self._collisions = self._collisions, 0
        return n


_FIELDS = ("t", "position", "velocity", "reading", "command_velocity", "pose_age")


def _geofence(box, margin: float) -> tuple[np.ndarray, np.ndarray] | None:
    if box is None:
        return None
    lower, upper = check_box(*box, names="geofence", dim=2)
    return lower - margin, upper + margin


class RealtimeRobot:
    """Paced, guarded robot loop over a :class:`Transport`.

    Parameters
    ----------
    transport : Transport
    rate_hz : float
        Contact-sensor sample rate (Hz), > 0.
    u_max : float
        Bound on ``|u_i|`` (domain units / s^2).
    max_speed : float
        Top commanded speed (domain units / s).
    command_mode : {"integrate", "feedback"}
    safety : SafetyConfig or mapping, optional
    poll_hz : float
        How often the transport is polled within a step (Hz), >= rate_hz.
    clock : Clock, optional
        Defaults to the system's monotonic clock.
    alpha, beta : float
        Alpha-beta filter gains for the state estimate.
    geofence : (array_like, array_like), optional
        The box ``(lower (2,), upper (2,))`` the robot works in (domain
        units); a tracked pose more than ``safety.geofence_margin`` outside
        it stops the robot.  No geofence when ``None``.
    contact_margin : float
        Distance (domain units, >= 0) from the tracked position to an object
        when the robot touches it (its body radius); what stage 1 is scored
        against.

    Attributes
    ----------
    description : RobotDescription
        Controls of length 2, ``contact_margin``, a sample travel of
        ``max_speed / rate_hz`` (a collision event is latched until the next
        sample, placed where the robot is then), hardware.
    """

    def __init__(
        self,
        transport: Transport,
        rate_hz: float = 20.0,
        u_max: float = 1.0,
        max_speed: float = 0.5,
        command_mode: str = "integrate",
        safety: SafetyConfig | Mapping | None = None,
        poll_hz: float = 100.0,
        clock: Clock | None = None,
        alpha: float = 0.5,
        beta: float | None = None,
        geofence=None,
        contact_margin: float = 0.0,
    ):
        self.rate_hz = check_positive("rate_hz", rate_hz)
        self.poll_period = 1.0 / check_interval("poll_hz", poll_hz, self.rate_hz, math.inf)
        margin = check_non_negative("contact_margin", contact_margin)
        self.safety = as_safety_config(safety)
        self.transport = transport
        self.clock = clock or SystemClock()
        self.command = VelocityCommand(max_speed, u_max, command_mode)
        self.filter = AlphaBetaFilter(alpha, beta)
        self.watchdog = PoseWatchdog(self.safety.pose_timeout)
        self.hold = PoseHold(self.safety.pose_timeout, self.safety.resume_timeout)
        self.step_watchdog = StepWatchdog(self.clock, lambda: self.transport.stop())
        self.geofence = _geofence(geofence, self.safety.geofence_margin)
        self.description = RobotDescription(
            n_control=2, contact_margin=margin,
            sample_travel=self.command.max_speed / self.rate_hz, hardware=True)
        self._lifecycle = Lifecycle()
        self._t0: float | None = None
        self._next_sample = 1
        self._events = 0
        self._v_cmd = np.zeros(2)
        self._failure: str | None = None
        self._log: dict[str, list] = {k: [] for k in _FIELDS}

    @property
    def name(self) -> str:
        """The transport's name."""
        return self.transport.name

    # --------------------------------------------------------------- safety
    def _fail(self, reason: str):
        self._failure = reason
        self.step_watchdog.disarm()
        stop_and_raise(self.name, reason, self.transport.stop)

    def _call(self, what: str, fn, *args):
        try:
            return fn(*args)
        except (RobotError, ImportError):
            raise
        except ValueError as err:  # the transport refused what it was given
            self._fail(f"rejected {what} ({err})")
        except Exception as err:  # any transport failure stops the robot
            self._fail(f"lost connection ({what}: {type(err).__name__}: {err})")

    def _stop_on_way_out(self, err: BaseException) -> None:
        """Command a stop for an error that is about to propagate; its failure is ignored."""
        self.step_watchdog.disarm()
        if not isinstance(err, ValueError):  # a rejected command leaves the robot usable
            self._failure = f"{type(err).__name__}: {err}".rstrip(": ")
        try:
            self.transport.stop()
        except Exception:  # the original error is the one to report
            pass

    def _check_watchdog(self) -> None:
        """Raise once the watchdog has fired, stopping again: a hung command may have
        gone through after the watchdog's stop."""
        fired = self.step_watchdog.fired
        if fired is not None:
            self._fail(fired)

    def _check_geofence(self, p: np.ndarray) -> None:
        if self.geofence is None:
            return
        lower, upper = self.geofence
        if np.any(p < lower) or np.any(p > upper):
            m = self.safety.geofence_margin
            self._fail(f"geofence: pose [{p[0]:.3f}, {p[1]:.3f}] left the box "
                       f"{np.round(lower + m, 6).tolist()} - {np.round(upper - m, 6).tolist()} "
                       f"by more than geofence_margin={m}")

    def _poll(self, now: float) -> None:
        """Check the link, the watchdog, a new pose, the pose's age and the collision events."""
        self._check_watchdog()
        if not self._call("connection check", self.transport.connected):
            self._fail("lost connection")
        got = self._call("pose", self.transport.pose)
        if got is not None and self.watchdog.feed(got[0], now):
            p = np.asarray(got[1], dtype=float)
            self._check_geofence(p)
            self.filter.update(now - self._t0, p)
        action = self.hold.check(self.watchdog.age(now))
        if action == "stop":
            self._call("stop", self.transport.stop)
            self.command.reset()
            self._v_cmd = np.zeros(2)
        elif action == "abort":
            self._fail(
                f"stale pose: none for {self.watchdog.age(now):.3f} s "
                f"(pose_timeout={self.safety.pose_timeout} s, "
                f"resume_timeout={self.safety.resume_timeout} s)"
            )
        self._events += int(self._call("collisions", self.transport.take_collisions))

    # ------------------------------------------------------------ protocol
    def reset(self, seed: int | None = None) -> Observation:
        """Connect, stop, wait for a first pose and start the clock at t = 0.

        Parameters
        ----------
        seed : int, optional
            Ignored (a real robot has no seed); accepted for the protocol.

        Raises
        ------
        RobotError
            ``"<name>: cannot reach the robot (...)"`` when the connection
            fails, or after a stop when no pose arrives in time.
        """
        del seed
        self._lifecycle.check_reset()
        self._failure = None
        self._connect()
        try:
            obs = self._start()
            self._lifecycle.start()
            return obs
        except RobotError:
            raise
        except BaseException as err:  # an interrupt while waiting: stop, then propagate
            self._stop_on_way_out(err)
            raise

    def _connect(self) -> None:
        try:
            self.transport.open()
        except ImportError:
            raise
        except Exception as err:
            self._failure = "cannot reach the robot"
            raise RobotError(f"{self.name}: cannot reach the robot ({type(err).__name__}: "
                             f"{' '.join(str(err).split())})") from None

    def _start(self) -> Observation:
        self._call("stop", self.transport.stop)
        self.step_watchdog.start()
        self.watchdog.reset()
        self.hold.reset()
        start = self.clock.monotonic()
        while True:
            now = self.clock.monotonic()
            if not self._call("connection check", self.transport.connected):
                self._fail("lost connection while waiting for the first pose")
            got = self._call("pose", self.transport.pose)
            if got is not None:
                self.watchdog.feed(got[0], now)
                break
            if now - start > self.safety.connect_timeout:
                self._fail(f"no pose within connect_timeout={self.safety.connect_timeout} s")
            self.clock.sleep(self.poll_period)
        self._call("collisions", self.transport.take_collisions)
        self._t0 = now
        p = np.asarray(got[1], dtype=float).copy()
        self._check_geofence(p)
        self.filter.reset(0.0, p)
        self.command.reset()
        self._v_cmd = np.zeros(2)
        self._next_sample = 1
        self._events = 0
        self._log = {k: [] for k in _FIELDS}
        return Observation(t=0.0, state=np.r_[p, 0.0, 0.0], position=p)

    def _sample(self, t: float, now: float, out: dict) -> None:
        y = int(self._events > 0)
        self._events = 0
        if self.hold.holding:  # no pose to place a reading at
            return
        p = self.filter.position.copy()
        log = self._log
        log["t"].append(t)
        log["position"].append(p)
        log["velocity"].append(self.filter.velocity.copy())
        log["reading"].append(y)
        log["command_velocity"].append(self._v_cmd.copy())
        log["pose_age"].append(self.watchdog.age(now))
        out["t"].append(t)
        out["p"].append(p)
        out["y"].append(y)

    def step(self, u, duration: float) -> Observation:
        """Send the command for ``u`` and wait ``duration`` seconds, sampling.

        Parameters
        ----------
        u : array_like, shape (2,)
            Double-integrator acceleration (domain units / s^2).
        duration : float
            Seconds (> 0), measured on the clock from the call.

        Returns
        -------
        Observation

        Raises
        ------
        RobotError
            After stopping the robot, on a lost connection, a lost pose, a
            pose outside the geofence or a step overrunning by more than
            ``step_timeout``.
        ValueError
            After stopping the robot, for a rejected command (``u`` beyond
            its bound); the robot may be stepped again.
        """
        self._lifecycle.check_step()
        if self._failure is not None:
            raise RobotError(f"{self.name}: stopped after an earlier error ({self._failure})")
        duration = check_positive("duration", duration)
        try:
            self._check_watchdog()
            return self._step(u, duration)
        except RobotError:
            raise
        except BaseException as err:  # rejected command, interrupt, SIGTERM, any error
            self._stop_on_way_out(err)
            raise

    def _step(self, u, duration: float) -> Observation:
        timeout = self.safety.step_timeout
        t_end = self.clock.monotonic() + duration
        self.step_watchdog.arm(t_end + timeout, f"timeout: step of {duration} s not over "
                                                f"{timeout} s after its end (step_timeout)")
        v_d = self.command.update(u, duration, self.filter.velocity)
        self._v_cmd = v_d
        if not self.hold.holding:
            self._call("command", self.transport.send_velocity, v_d)
        sample_period = 1.0 / self.rate_hz
        out: dict[str, list] = {"t": [], "p": [], "y": []}
        while True:
            now = self.clock.monotonic()
            self._poll(now)
            while self._t0 + self._next_sample * sample_period <= now + _EPS_T:
                self._sample(self._next_sample * sample_period, now, out)
                self._next_sample += 1
            if now >= t_end - _EPS_T:
                break
            next_sample = self._t0 + self._next_sample * sample_period
            wake = min(t_end, next_sample, now + self.poll_period)
            self.clock.sleep(wake - now)
        if now - t_end > timeout:
            self._fail(
                f"timeout: step overran its {duration} s by {now - t_end:.3f} s "
                f"(step_timeout={timeout} s)"
            )
        self.step_watchdog.arm(now + timeout, "late step", fatal=False)
        p = self.filter.position.copy()
        return Observation(
            t=now - self._t0,
            state=np.r_[p, self.filter.velocity],
            position=p,
            sample_t=np.asarray(out["t"], dtype=float),
            sample_positions=np.asarray(out["p"], dtype=float).reshape(-1, 2),
            sample_readings=np.asarray(out["y"], dtype=int),
        )

    def close(self) -> None:
        """Stop the watchdog and the robot, and release the transport.

        A stop that fails because the link is already gone is not an error
        here: there is nothing left to stop through it.  After a failure
        (which the caller is reporting) a failing release is ignored too.
        Closing again does nothing.
        """
        if not self._lifecycle.close():
            return
        self.step_watchdog.close()
        try:
            self.transport.stop()
        except Exception:  # the link may already be down
            pass
        try:
            self.transport.close()
        except Exception:
            if self._failure is None:
                raise

    def run_record(self) -> RunRecord:
        """The run since reset, also after a :class:`RobotError`.

        Returns
        -------
        RunRecord
            ``pose_holds`` (stale poses that stopped the robot),
            ``late_step_stops`` (``step_watchdog.pauses``) and the ``log``:
            ``t`` (k,), ``position`` (k, 2), ``velocity`` (k, 2) estimates,
            ``reading`` (k,), ``command_velocity`` (k, 2) and ``pose_age``
            (k,) seconds since the last new pose; domain units.  No sample is
            recorded while a stale pose holds the robot.
        """
        log = self._log
        arrays = {
            "t": np.asarray(log["t"], dtype=float),
            "position": np.asarray(log["position"], dtype=float).reshape(-1, 2),
            "velocity": np.asarray(log["velocity"], dtype=float).reshape(-1, 2),
            "reading": np.asarray(log["reading"], dtype=int),
            "command_velocity": np.asarray(log["command_velocity"], dtype=float).reshape(-1, 2),
            "pose_age": np.asarray(log["pose_age"], dtype=float),
        }
        return RunRecord(log=arrays, pose_holds=self.hold.holds,
                         late_step_stops=self.step_watchdog.pauses)
