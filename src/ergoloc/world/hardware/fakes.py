"""Stand-ins for the hardware: a simulated floor behind spherov2's and roslibpy's calls.

A dry run (``ergoloc explore --dry-run``) runs the whole hardware loop --
:class:`~ergoloc.world.hardware.sphero.SpheroRobot` or
:class:`~ergoloc.world.hardware.ros.RosRobot`, their conversions, pacing,
watchdogs and safety stops -- without a robot.  What the real packages
would talk to is replaced by:

- :class:`SimulatedClock`: a monotonic clock whose ``sleep`` advances
  simulated time in ticks, moving the world at every tick (the loop is paced
  on it exactly as on the system clock, only faster);
- :class:`FakeFloor`: a disc robot that follows the last commanded velocity
  among the stage's objects; where it would enter one it reports a collision
  event (at most one per dead time) and rebounds off the surface, it stays
  inside the stage's box, and publishes its position at ``pose_hz``;
- :class:`FakeSpheroAPI`: the calls of spherov2's ``SpheroEduAPI`` the
  adapter makes (heading and speed, ``stop_roll``, the locator in cm along
  and across the aim, collision listeners);
- :class:`FakeRos` and :class:`FakeTopic`: a rosbridge connection and its
  topics (Twist commands in, pose and collision messages out).

Every command the robot receives is logged in :attr:`FakeFloor.commands`
(``("velocity", v)`` or ``("stop", 0)``), so tests can check that the last
one is a stop.  Nothing here needs spherov2 or roslibpy; nothing is random.

Recommended import::

    from ergoloc.world.hardware.fakes import dry_run_robot
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ergoloc.validation import check_choice
from ergoloc.world.hardware.ros import POSE_TYPES, RosRobot
from ergoloc.world.hardware.sphero import SPHERO_SPEED_UNITS, SpheroRobot

#: Simulated seconds per tick of :class:`SimulatedClock`.
TICK = 0.002
#: Distance (domain units) beyond an object's bounding box at which the floor stops measuring.
NEAR = 0.05


class SimulatedClock:
    """A clock that moves only when slept; every tick calls the hooks ``hook(t, dt)``."""

    def __init__(self, t: float = 0.0, tick: float = TICK):
        self.t = float(t)
        self.tick = float(tick)
        self.hooks: list[Callable[[float, float], None]] = []

    def monotonic(self) -> float:
        """Simulated seconds."""
        return self.t

    def sleep(self, seconds: float) -> None:
        """Advance simulated time by ``seconds`` in ticks."""
        t_end = self.t + max(0.0, float(seconds))
        while self.t < t_end - 1e-12:
            dt = min(self.tick, t_end - self.t)
            self.t += dt
            for hook in self.hooks:
                hook(self.t, dt)


class FakeFloor:
    """A disc robot among objects, driven by velocity commands (domain units).

    Parameters
    ----------
    clock : SimulatedClock
    environment : Environment or MovedEnvironment
        The objects it bumps into (``signed_distance``).
    lower, upper : array_like, shape (2,)
        The box it stays in (no collision event at the box).
    x0 : array_like, shape (2,)
        Start position.
    radius : float
        Body radius (domain units, >= 0): it stops this far from an object.
    pose_hz : float
        Pose rate (Hz).
    rebound : float
        How far (domain units) a bump throws the robot back from the surface.
    dead_time : float
        Shortest time (s) between two collision events, as a real detector's.
    """

    def __init__(self, clock: SimulatedClock, environment, lower, upper, x0, radius: float = 0.0,
                 pose_hz: float = 30.0, rebound: float = 0.01, dead_time: float = 0.2):
        self.clock = clock
        self.environment = environment
        shapes = getattr(environment, "as_environment", lambda: environment)()
        self._boxes = [(shape, shape.bounds()) for shape in shapes]
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.p = np.asarray(x0, float).copy()
        self.radius = float(radius)
        self.v = np.zeros(2)
        self.pose_period = 1.0 / float(pose_hz)
        self._next_pose = clock.t
        self.seq = 0
        self.latest: tuple[int, np.ndarray] | None = (0, self.p.copy())
        self.rebound = float(rebound)
        self.dead_time = float(dead_time)
        self._last_event = -math.inf
        self.collisions = 0
        self.commands: list[tuple[str, object]] = []
        self.listeners: list[Callable[[], None]] = []
        clock.hooks.append(self._tick)

    def command(self, v) -> None:
        """Drive at velocity ``v`` (2,); zero is logged as a stop."""
        v = np.asarray(v, dtype=float).copy()
        self.v = v
        self.commands.append(("stop", 0) if not np.any(v) else ("velocity", v))

    def _clearance(self, p: np.ndarray) -> float:
        """Distance from the body to the nearest object; exact only near one (bounding boxes)."""
        pad = self.radius + NEAR
        near = [shape for shape, (lo, hi) in self._boxes
                if np.all(p >= lo - pad) and np.all(p <= hi + pad)]
        if not near:
            return NEAR
        return min(float(shape.signed_distance(p[None])[0]) for shape in near) - self.radius

    def _normal(self) -> np.ndarray:
        """Outward unit normal of the nearest object at the robot (finite differences)."""
        eps = 1e-5
        grad = np.array([self._clearance(self.p + d) - self._clearance(self.p - d)
                         for d in (np.array([eps, 0.0]), np.array([0.0, eps]))])
        norm = float(np.linalg.norm(grad))
        return grad / norm if norm > 0 else np.zeros(2)

    def _tick(self, t: float, dt: float) -> None:
        target = np.clip(self.p + self.v * dt, self.lower, self.upper)
        if self._clearance(target) <= 0:
            # A bump: the event (after the dead time), then a rebound off the surface.
            if t - self._last_event >= self.dead_time:
                self._last_event = t
                self.collisions += 1
                for listener in self.listeners:
                    listener()
            target = np.clip(self.p + self.rebound * self._normal(), self.lower, self.upper)
        if self._clearance(target) > 0:
            self.p = target
        if t >= self._next_pose - 1e-12:
            self.seq += 1
            self.latest = (self.seq, self.p.copy())
            self._next_pose += self.pose_period


class FakeSpheroAPI:
    """The ``SpheroEduAPI`` calls of :class:`~ergoloc.world.hardware.sphero.SpheroTransport`.

    Heading and speed become the floor's velocity with the transport's
    calibration (:meth:`attach`); the locator reports the displacement from
    the start in cm, ``y`` along and ``x`` to the right of the aim, as a new
    dict per pose.
    """

    def __init__(self, floor: FakeFloor):
        self.floor = floor
        self.heading = 0
        self.speed = 0
        self.aim, self.top_speed, self.length_scale = math.pi / 2, 2.0, 1.0
        self.x0 = floor.p.copy()
        self._seen = -1
        self._location = {"x": 0.0, "y": 0.0}
        self._listeners: list[Callable] = []
        floor.listeners.append(self._collided)

    def attach(self, transport) -> None:
        """Take the calibration (aim, top speed, length scale, start) of the transport."""
        self.aim, self.top_speed = transport.aim, transport.top_speed
        self.length_scale, self.x0 = transport.length_scale, transport.x0.copy()

    def _drive(self) -> None:
        world = self.aim - math.radians(self.heading)
        speed = self.speed / SPHERO_SPEED_UNITS * self.top_speed / self.length_scale
        self.floor.command(speed * np.array([math.cos(world), math.sin(world)]))

    def set_heading(self, heading: int) -> None:
        self.heading = int(heading) % 360
        self._drive()

    def set_speed(self, speed: int) -> None:
        self.speed = int(speed)
        self._drive()

    def stop_roll(self, heading=None) -> None:
        self.speed = 0
        self.floor.command(np.zeros(2))

    def register_event(self, event_type, listener) -> None:
        self._listeners.append(listener)

    def _collided(self) -> None:
        for listener in self._listeners:
            listener(self)

    def get_location(self) -> dict:
        seq, p = self.floor.latest
        if seq != self._seen:
            self._seen = seq
            d = (p - self.x0) * self.length_scale * 100.0
            c, s = math.cos(self.aim), math.sin(self.aim)
            self._location = {"x": float(d @ [s, -c]), "y": float(d @ [c, s])}
        return self._location


class FakeRos:
    """A rosbridge connection (``roslibpy.Ros``) in front of a :class:`FakeFloor`.

    Twists on the command topic drive the floor; every new floor pose is
    published on the pose topic in the transport's message type and frame,
    every collision on the collision topic (:meth:`attach` reads the names).
    """

    def __init__(self, floor: FakeFloor):
        self.floor = floor
        self.is_connected = True
        self.callbacks: dict[str, list[Callable]] = {}
        self.link = None
        self._seen = -1
        floor.listeners.append(self._collided)
        floor.clock.hooks.append(self._publish_pose)

    def attach(self, transport) -> None:
        """Use the topics, message types and frame of the transport."""
        self.link = transport

    def run(self, timeout=None) -> None:
        self.is_connected = True

    def close(self) -> None:
        self.is_connected = False

    def _emit(self, topic: str, msg: dict) -> None:
        for callback in list(self.callbacks.get(topic, ())):
            callback(msg)

    def _publish_pose(self, t: float, dt: float) -> None:
        seq, p = self.floor.latest
        if self.link is None or seq == self._seen:
            return
        self._seen = seq
        x, y = self.link.origin + self.link.length_scale * p
        msg: dict = {"x": float(x), "y": float(y), "z": 0.0}
        for key in reversed(POSE_TYPES[self.link.pose_type]):
            msg = {key: msg}
        self._emit(self.link.pose_topic, msg)

    def _collided(self) -> None:
        if self.link is not None:
            bool_msg = self.link.collision_type == "std_msgs/Bool"
            self._emit(self.link.collision_topic, {"data": True} if bool_msg else {})

    def published(self, topic: str, msg: dict) -> None:
        """A message from the robot: a Twist on the command topic drives the floor."""
        if self.link is not None and topic == self.link.cmd_topic:
            lin = msg["linear"]
            self.floor.command(np.array([lin["x"], lin["y"]]) / self.link.length_scale)


class FakeTopic:
    """``roslibpy.Topic(ros, name, message_type)`` on a :class:`FakeRos`."""

    def __init__(self, ros: FakeRos, name: str, message_type: str):
        self.ros, self.name, self.message_type = ros, name, message_type

    def advertise(self) -> None:
        pass

    def unadvertise(self) -> None:
        pass

    def subscribe(self, callback) -> None:
        self.ros.callbacks.setdefault(self.name, []).append(callback)

    def unsubscribe(self) -> None:
        self.ros.callbacks.pop(self.name, None)

    def publish(self, message: dict) -> None:
        if not self.ros.is_connected:
            raise ConnectionError("rosbridge socket closed")
        self.ros.published(self.name, message)


def dry_run_robot(backend: str, environment, lower, upper, x0, **kwargs):
    """A hardware robot of ``backend`` wired to the stand-ins, on a simulated clock.

    Parameters
    ----------
    backend : {"sphero", "ros"}
    environment : Environment or MovedEnvironment
        The objects of the stage.
    lower, upper : array_like, shape (2,)
        The stage's box (the floor's bounds).
    x0 : array_like, shape (2,)
        Start position (domain units).
    **kwargs
        Parameters of the robot class (``[robot.options]``, ``rate_hz``,
        ``u_max``, ``geofence``); for the Sphero ``x0`` is passed on.

    Returns
    -------
    SpheroRobot or RosRobot
        With ``floor`` (the :class:`FakeFloor`) as an attribute.
    """
    check_choice("backend", backend, ("sphero", "ros"))
    clock = SimulatedClock()
    floor = FakeFloor(clock, environment, lower, upper, x0)
    if backend == "sphero":
        api = FakeSpheroAPI(floor)
        robot = SpheroRobot(x0, api=api, clock=clock, collision_event="on_collision", **kwargs)
    else:
        api = FakeRos(floor)
        robot = RosRobot(ros=api, topic_cls=FakeTopic, clock=clock, **kwargs)
    api.attach(robot.transport)
    floor.radius = robot.description.contact_margin
    robot.floor = floor
    return robot
