"""Safety rules shared by the hardware robots (Sphero, ROS).

A real robot must not keep rolling when the loop loses sight of it, or when
the loop itself stops.  The adapters command a stop on every way out of a
step or a run, and raise :class:`ergoloc.world.robot.RobotError` when

- the connection is lost (the transport says so or a transport call fails),
- the pose is lost: no new pose for more than ``pose_timeout`` seconds stops
  the robot (:class:`~ergoloc.world.pose_hold.PoseHold`), which resumes when
  a pose is back; none for ``resume_timeout`` more seconds ends the run,
- the tracked pose leaves the geofence, the stage's box grown by
  ``geofence_margin``,
- a step overruns: :class:`StepWatchdog`, a thread of its own, stops the
  robot when a step has not ended ``step_timeout`` seconds after its
  requested duration (a transport call that hangs),
- no first pose arrives within ``connect_timeout`` seconds of a reset.

A rejected command (a control beyond its bound), an exception of the loop,
a ``KeyboardInterrupt`` or a ``SIGTERM`` (turned into ``SystemExit`` by
:func:`exit_on_terminate`) also stop the robot before they propagate.  When
no new step follows the previous one within ``step_timeout`` (the loop
computes, or hangs) the watchdog stops the robot until the next step.

Times come from a :class:`Clock` (``monotonic()`` and ``sleep()``), so tests
drive the rules with a fake clock.  :func:`stop_and_raise` is the single way
out: it commands the stop, then raises a one-line error that names the robot,
the reason, and whether the stop command went through.

Recommended import::

    from ergoloc.world.hardware.safety import (
        Clock, PoseWatchdog, SafetyConfig, StepWatchdog, SystemClock, as_safety_config,
        exit_on_terminate, stop_and_raise)
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import NoReturn, Protocol, runtime_checkable

from ergoloc.validation import check_non_negative, check_positive, check_settings
from ergoloc.world.robot import RobotError


@runtime_checkable
class Clock(Protocol):
    """Monotonic time source with a sleep."""

    def monotonic(self) -> float:
        """Seconds on a clock that never goes back."""
        ...

    def sleep(self, seconds: float) -> None:
        """Block for ``seconds`` (>= 0)."""
        ...


class SystemClock:
    """The process's monotonic clock (:func:`time.monotonic`, :func:`time.sleep`)."""

    def monotonic(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        time.sleep(max(0.0, seconds))


@dataclass(frozen=True)
class SafetyConfig:
    """Limits of the hardware loop (seconds).

    Attributes
    ----------
    pose_timeout : float
        Longest tolerated gap between two new poses, > 0.
    step_timeout : float
        Longest tolerated overrun of a step past its duration, > 0.
    connect_timeout : float
        Longest wait for the connection and the first pose at reset, > 0.
    resume_timeout : float
        Longest wait, after a stale pose stopped the robot, for a pose to come
        back before the run fails, > 0.
    geofence_margin : float
        How far (domain units, >= 0) the tracked pose may leave the stage's
        box before the robot is stopped.
    """

    pose_timeout: float = 0.5
    step_timeout: float = 0.5
    connect_timeout: float = 10.0
    resume_timeout: float = 5.0
    geofence_margin: float = 0.1

    def __post_init__(self):
        for name in ("pose_timeout", "step_timeout", "connect_timeout", "resume_timeout"):
            check_positive(name, getattr(self, name))
        check_non_negative("geofence_margin", self.geofence_margin)


def as_safety_config(value) -> SafetyConfig:
    """A :class:`SafetyConfig` from ``None`` (defaults), a mapping or a config."""
    return check_settings("safety", value, SafetyConfig)


class PoseWatchdog:
    """Tracks when the last new pose arrived.

    A pose source hands out ``(seq, position)`` where ``seq`` changes with
    every new pose; :meth:`feed` says whether a pose is new and remembers its
    arrival time.

    Parameters
    ----------
    timeout : float
        Staleness limit (s).
    """

    def __init__(self, timeout: float):
        self.timeout = float(timeout)
        self.last_seq: object = None
        self.last_time = -math.inf

    def reset(self) -> None:
        """Forget every pose."""
        self.last_seq = None
        self.last_time = -math.inf

    def feed(self, seq, now: float) -> bool:
        """Record pose ``seq`` seen at ``now``; True when it is a new pose."""
        if seq is None or seq == self.last_seq:
            return False
        self.last_seq = seq
        self.last_time = float(now)
        return True

    def age(self, now: float) -> float:
        """Seconds since the last new pose (``inf`` before the first)."""
        return float(now) - self.last_time

    def stale(self, now: float) -> bool:
        """Whether the last new pose is older than the timeout."""
        return self.age(now) > self.timeout


def stop_and_raise(name: str, reason: str, stop: Callable[[], None]) -> NoReturn:
    """Command a stop, then raise :class:`RobotError` with one line.

    Parameters
    ----------
    name : str
        Robot name for the message.
    reason : str
        What went wrong (one line).
    stop : callable
        Sends the stop command; its failure is reported, not raised.

    Raises
    ------
    RobotError
        Always: ``"<name>: <reason>; stop commanded"`` or ``"...; stop
        command failed (<error>)"``.
    """
    try:
        stop()
        outcome = "stop commanded"
    except Exception as err:  # any transport failure is reported
        outcome = f"stop command failed ({type(err).__name__}: {err})"
    raise RobotError(f"{name}: {reason}; {outcome}")


class StepWatchdog:
    """A thread that stops the robot when a deadline on the clock passes.

    The loop arms it with a deadline; if the clock passes the deadline before
    the loop arms it again or disarms it, the watchdog calls ``stop`` from its
    own thread.  A *fatal* deadline (the end of a step plus the step timeout:
    a transport call hangs) is remembered as :attr:`fired`, on which the loop
    raises at its next look.  A deadline that is not fatal (the next step is
    late: the loop computes for longer than the step timeout between two
    steps) only stops the robot until the next step commands it again; such
    stops are counted in :attr:`pauses`.

    Parameters
    ----------
    clock : Clock
        The loop's clock (the watchdog only reads it).
    stop : callable
        Commands the stop; its failure is remembered, not raised.
    check_period : float
        Seconds of real time between two looks at the clock, > 0.
    """

    def __init__(self, clock: Clock, stop: Callable[[], None], check_period: float = 0.01):
        self.check_period = check_positive("check_period", check_period)
        self.clock = clock
        self._stop = stop
        self._lock = threading.Lock()
        self._deadline = math.inf
        self._reason = ""
        self._fatal = True
        self.fired: str | None = None
        self.pauses = 0
        self._closed = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Start the thread (idempotent); forget an earlier firing and the pauses."""
        with self._lock:
            self.fired = None
            self.pauses = 0
            self._deadline = math.inf
        if self._thread is None or not self._thread.is_alive():
            self._closed.clear()
            self._thread = threading.Thread(target=self._watch, name="ergoloc-watchdog",
                                            daemon=True)
            self._thread.start()

    def arm(self, deadline: float, reason: str, fatal: bool = True) -> None:
        """Stop the robot (for ``reason``) unless re-armed before ``deadline`` (clock s)."""
        with self._lock:
            self._deadline = float(deadline)
            self._reason = reason
            self._fatal = bool(fatal)

    def disarm(self) -> None:
        """No deadline until the next :meth:`arm`."""
        with self._lock:
            self._deadline = math.inf

    def close(self) -> None:
        """Stop the thread."""
        self.disarm()
        self._closed.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        self._thread = None

    def _watch(self) -> None:
        while not self._closed.wait(self.check_period):
            with self._lock:
                due = self.clock.monotonic() > self._deadline
                if due:
                    self._deadline = math.inf
                    reason, fatal = self._reason, self._fatal
            if due:
                self._fire(reason, fatal)

    def _fire(self, reason: str, fatal: bool) -> None:
        try:
            self._stop()
            outcome = "stop commanded"
        except Exception as err:  # any transport failure is reported
            outcome = f"stop command failed ({type(err).__name__}: {err})"
        with self._lock:
            if fatal:
                self.fired = f"{reason}; {outcome} by the watchdog"
            else:
                self.pauses += 1


@contextlib.contextmanager
def exit_on_terminate() -> Iterator[None]:
    """Turn ``SIGTERM`` into ``SystemExit(143)`` for the duration of the block.

    A terminated run then unwinds like an interrupted one: the robot's guard
    commands a stop and ``finally`` blocks close the robot.  Outside the main
    thread (where no handler can be installed) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _terminate(signum, frame):
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
