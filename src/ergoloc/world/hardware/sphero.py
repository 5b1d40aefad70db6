"""A real Sphero (SPRK+, BB-8, BOLT, ...) through spherov2 (paper Sec. VIII).

:class:`SpheroRobot` is a :class:`~ergoloc.world.hardware.realtime.RealtimeRobot`
over a :class:`SpheroTransport`, which talks to the robot through spherov2's
``SpheroEduAPI`` (Bluetooth LE):

- connect: ``spherov2.scanner.find_toy(toy_name=..., timeout=...)``, then
  ``SpheroEduAPI(toy).__enter__()`` (wakes the robot, configures its
  collision detector and starts sensor streaming);
- command: a planar velocity ``v`` becomes ``api.set_heading(h)`` and
  ``api.set_speed(s)``, only when they change.  Sphero headings are integer
  degrees *clockwise* from the direction the robot was aimed at; with the
  aim pointing along the world direction ``aim`` (rad, counter-clockwise
  from +x), ``h = round(deg(aim - atan2(v_y, v_x))) mod 360``.  Speeds are
  0-255 with ``s = round(255 |v| / top_speed)``, ``top_speed`` (m/s at 255)
  being a calibration constant;
- stop: ``api.stop_roll()``;
- collisions: ``api.register_event(EventType.on_collision, listener)``;
  spherov2 calls the listener in a new thread with the API as argument;
- pose: by default the robot's own locator, ``api.get_location()`` (cm,
  ``x`` to the right of and ``y`` along the aim), placed at the start
  position ``x0`` given by the user.  spherov2 zeroes the locator when the
  API connects, so ``x0`` is where the robot stood at connection, and a
  later ``reset()`` on the same connection does not move that origin.  spherov2
  stores each streamed locator packet as a new dict, so a new object means
  a new pose (the staleness check).  An external tracker (the paper used an
  overhead camera) can be plugged in as ``pose_source``: a callable
  returning ``(seq, position (2,))`` in domain units, or ``None``.

spherov2 is imported only when a connection is opened; without it that
raises a one-line ImportError naming the extra to install.

Recommended import::

    from ergoloc.world.hardware.sphero import SpheroRobot
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from ergoloc.validation import (
    check_array,
    check_bounded,
    check_interval,
    check_number,
    check_positive,
)
from ergoloc.world.hardware.realtime import CountedCollisions, RealtimeRobot
from ergoloc.world.hardware.safety import SafetyConfig
from ergoloc.world.physics.drive import heading_speed

SPHERO_SPEED_UNITS = 255


def import_spherov2():
    """Import spherov2's scanner and Edu API, or raise a one-line ImportError."""
    try:
        from spherov2 import scanner
        from spherov2.sphero_edu import EventType, SpheroEduAPI
    except ImportError as err:
        raise ImportError("SpheroRobot needs spherov2: pip install 'ergoloc[sphero]'") from err
    return scanner, SpheroEduAPI, EventType


def sphero_heading(heading: float, aim: float) -> int:
    """Sphero heading (integer degrees clockwise from the aim) of a world heading.

    Parameters
    ----------
    heading : float
        World heading (rad, counter-clockwise from +x).
    aim : float
        World direction the robot's 0 degrees points to (rad).

    Returns
    -------
    int
        In ``[0, 360)``.
    """
    return int(round(math.degrees(aim - heading))) % 360


class SpheroTransport(CountedCollisions):
    """spherov2 link of :class:`SpheroRobot` (see the module docstring).

    Parameters
    ----------
    x0 : array_like, shape (2,)
        Where the robot stands at connection (domain units); origin of the
        locator.
    api : object, optional
        A ready ``SpheroEduAPI``-like object (already entered); when given,
        no scanning or connecting is done.
    toy_name : str, optional
        Bluetooth name to look for (``"SK-1234"``); any Sphero when ``None``.
    scan_timeout : float
        Seconds to scan for the robot.
    aim : float
        World direction of the robot's 0-degree heading (rad).
    top_speed : float
        Speed at Sphero speed 255 (m/s).
    length_scale : float
        Metres per domain unit.
    pose_source : callable, optional
        Replaces the locator: ``() -> (seq, position (2,)) | None``.
    collision_event : object, optional
        Event key for collisions; ``EventType.on_collision`` by default.
    """

    name = "sphero"

    def __init__(
        self,
        x0,
        api=None,
        toy_name: str | None = None,
        scan_timeout: float = 10.0,
        aim: float = math.pi / 2,
        top_speed: float = 2.0,
        length_scale: float = 1.0,
        pose_source: Callable[[], tuple[int, np.ndarray] | None] | None = None,
        collision_event=None,
    ):
        self.x0 = check_array("x0", x0, (2,))
        self.scan_timeout = check_positive("scan_timeout", scan_timeout)
        self.top_speed = check_positive("top_speed", top_speed)
        self.length_scale = check_positive("length_scale", length_scale)
        self.api = api
        self._owns_api = api is None
        self.toy_name = toy_name
        self.aim = check_number("aim", aim)
        self.pose_source = pose_source
        self.collision_event = collision_event
        super().__init__()
        self._registered = False
        self._heading: int | None = None
        self._speed: int | None = None
        self._world_heading = 0.0
        self._last_location = None
        self._seq = 0

    def _on_collision(self, *_args) -> None:
        self._count_collision()

    def open(self) -> None:
        """Find and connect the robot (unless an API was given), register collisions."""
        if self.api is None or (self.collision_event is None and not self._registered):
            scanner, edu_api, event_type = import_spherov2()
            if self.collision_event is None:
                self.collision_event = event_type.on_collision
            if self.api is None:
                toy = scanner.find_toy(toy_name=self.toy_name, timeout=self.scan_timeout)
                api = edu_api(toy)
                api.__enter__()
                self.api = api
        if not self._registered:
            self.api.register_event(self.collision_event, self._on_collision)
            self._registered = True

    def connected(self) -> bool:
        """True once opened; spherov2 reports a lost link by failing calls."""
        return self.api is not None

    def speed_units(self, speed: float) -> int:
        """Sphero speed (0-255) of a speed in m/s (at most ``top_speed``)."""
        speed = float(check_bounded("speed", speed, self.top_speed, "top_speed"))
        return int(round(SPHERO_SPEED_UNITS * speed / self.top_speed))

    def send_velocity(self, v) -> None:
        """Command velocity ``v`` (2,) in domain units / s as heading and speed."""
        v_m = np.asarray(v, dtype=float) * self.length_scale
        self._world_heading, speed = heading_speed(v_m, self._world_heading)
        heading = sphero_heading(self._world_heading, self.aim)
        units = self.speed_units(speed)
        if heading != self._heading:
            self.api.set_heading(heading)
            self._heading = heading
        if units != self._speed:
            self.api.set_speed(units)
            self._speed = units

    def stop(self) -> None:
        """Stop rolling."""
        if self.api is not None:
            self.api.stop_roll()
            self._speed = 0

    def pose(self) -> tuple[int, np.ndarray] | None:
        """Latest pose: from ``pose_source`` or the locator (see the module docstring)."""
        if self.pose_source is not None:
            return self.pose_source()
        loc = self.api.get_location()
        if loc is None:
            return None
        if loc is not self._last_location:
            self._last_location = loc
            self._seq += 1
        c, s = math.cos(self.aim), math.sin(self.aim)
        fwd, right = 0.01 * float(loc["y"]), 0.01 * float(loc["x"])
        offset = np.array([fwd * c + right * s, fwd * s - right * c]) / self.length_scale
        return self._seq, self.x0 + offset

    def close(self) -> None:
        """Disconnect if this transport opened the connection."""
        if self.api is not None and self._owns_api:
            self.api.__exit__(None, None, None)
            self.api = None
            self._registered = False


class SpheroRobot(RealtimeRobot):
    """A Sphero driven by double-integrator commands in real time.

    Parameters
    ----------
    x0 : array_like, shape (2,)
        Start position (domain units).
    rate_hz, u_max, command_mode, safety, poll_hz, clock, alpha, beta, geofence :
        See :class:`~ergoloc.world.hardware.realtime.RealtimeRobot`.
    body_radius : float
        Distance (m, >= 0) from the tracked point to an object the robot
        touches (SPRK+: 0.0365 m); the contact margin stage 1 is scored with.
    max_speed : float
        Top commanded speed (m/s), at most ``top_speed``.
    api, toy_name, scan_timeout, aim, top_speed, length_scale, pose_source,
    collision_event :
        See :class:`SpheroTransport`.
    """

    def __init__(
        self,
        x0,
        rate_hz: float = 20.0,
        u_max: float = 1.0,
        max_speed: float = 0.5,
        command_mode: str = "integrate",
        safety: SafetyConfig | Mapping | None = None,
        poll_hz: float = 100.0,
        clock=None,
        alpha: float = 0.5,
        beta: float | None = None,
        geofence=None,
        body_radius: float = 0.0365,
        api=None,
        toy_name: str | None = None,
        scan_timeout: float = 10.0,
        aim: float = math.pi / 2,
        top_speed: float = 2.0,
        length_scale: float = 1.0,
        pose_source=None,
        collision_event=None,
    ):
        check_interval("max_speed", max_speed, 0.0, top_speed, closed="right")
        transport = SpheroTransport(
            x0,
            api=api,
            toy_name=toy_name,
            scan_timeout=scan_timeout,
            aim=aim,
            top_speed=top_speed,
            length_scale=length_scale,
            pose_source=pose_source,
            collision_event=collision_event,
        )
        super().__init__(
            transport,
            rate_hz=rate_hz,
            u_max=u_max,
            max_speed=max_speed / length_scale,
            command_mode=command_mode,
            safety=safety,
            poll_hz=poll_hz,
            clock=clock,
            alpha=alpha,
            beta=beta,
            geofence=geofence,
            contact_margin=body_radius / length_scale,
        )
