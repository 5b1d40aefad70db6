"""Safety rules shared by the hardware robots (Sphero, ROS).

A real robot must not keep rolling when the loop loses sight of it.  The
adapters stop it and raise :class:`ergoloc.world.robot.RobotError` when

- the connection is lost (the transport says so or a transport call fails),
- the pose is stale: no new pose for more than ``pose_timeout`` seconds,
- a step overruns: it ends more than ``step_timeout`` seconds after its
  requested duration (a blocked transport), or no first pose arrives within
  ``connect_timeout`` seconds of a reset.

Times come from a :class:`Clock` (``monotonic()`` and ``sleep()``), so tests
drive the rules with a fake clock.  :func:`stop_and_raise` is the single way
out: it commands the stop, then raises a one-line error that names the robot,
the reason, and whether the stop command went through.

Recommended import::

    from ergoloc.world.hardware.safety import (
        Clock, PoseWatchdog, SafetyConfig, SystemClock, as_safety_config, stop_and_raise)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NoReturn, Protocol, runtime_checkable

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
    """

    pose_timeout: float = 0.5
    step_timeout: float = 0.5
    connect_timeout: float = 10.0

    def __post_init__(self):
        for name in ("pose_timeout", "step_timeout", "connect_timeout"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be > 0, got {value}")


def as_safety_config(value) -> SafetyConfig:
    """A :class:`SafetyConfig` from ``None`` (defaults), a mapping or a config."""
    if value is None:
        return SafetyConfig()
    if isinstance(value, SafetyConfig):
        return value
    if isinstance(value, Mapping):
        try:
            return SafetyConfig(**value)
        except TypeError as err:
            raise ValueError(f"safety: unknown setting ({err})") from err
    raise ValueError(f"safety: must be a SafetyConfig or a mapping, got {type(value).__name__}")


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
