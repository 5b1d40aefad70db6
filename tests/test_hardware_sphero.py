import inspect
import math
import sys

import numpy as np
import pytest
from test_hardware_safety import FakeClock

from ergoloc.world.hardware.sphero import SpheroRobot, SpheroTransport, sphero_heading
from ergoloc.world.robot import Robot, RobotError

COLLISION = "on_collision"


class FakeSpheroAPI:
    """The part of spherov2's SpheroEduAPI the adapter uses, on a fake clock.

    The robot rolls at ``speed / 255 * top_speed`` m/s towards the Sphero
    heading (degrees clockwise from the aim); the locator streams a new dict
    in cm (x right of, y along the aim) every ``locator_period`` seconds.
    """

    def __init__(self, clock, aim=math.pi / 2, top_speed=2.0, locator_period=0.15):
        self.clock = clock
        self.aim = aim
        self.top_speed = top_speed
        self.heading = 0
        self.speed = 0
        self.offset = np.zeros(2)
        self.listeners = {}
        self.calls = []
        self.locator_period = locator_period
        self._next_loc = clock.t
        self.location = {"x": 0.0, "y": 0.0}
        self.stream_until = math.inf
        self.fail_after = math.inf
        clock.hooks.append(self._tick)

    def _check(self):
        if self.clock.t > self.fail_after:
            raise ConnectionError("BLE link lost")

    def _tick(self, t, dt):
        world = self.aim - math.radians(self.heading)
        v = self.speed / 255 * self.top_speed
        self.offset = self.offset + v * dt * np.array([math.cos(world), math.sin(world)])
        if t >= self._next_loc and t <= self.stream_until:
            c, s = math.cos(self.aim), math.sin(self.aim)
            fwd = self.offset @ [c, s]
            right = self.offset @ [s, -c]
            self.location = {"x": 100 * right, "y": 100 * fwd}
            self._next_loc += self.locator_period

    def set_heading(self, heading):
        self._check()
        self.calls.append(("set_heading", heading))
        self.heading = heading % 360

    def set_speed(self, speed):
        self._check()
        self.calls.append(("set_speed", speed))
        self.speed = speed

    def stop_roll(self, heading=None):
        self._check()
        self.calls.append(("stop_roll", heading))
        self.speed = 0

    def register_event(self, event_type, listener):
        self.listeners.setdefault(event_type, set()).add(listener)

    def get_location(self):
        self._check()
        return self.location

    def collide(self):
        for f in self.listeners.get(COLLISION, ()):
            f(self)


def make(x0=(0.2, 0.3), **kwargs):
    clock = FakeClock()
    api = FakeSpheroAPI(clock)
    robot = SpheroRobot(x0, api=api, clock=clock, collision_event=COLLISION, **kwargs)
    return robot, api, clock


def test_heading_convention():
    aim = math.pi / 2
    assert sphero_heading(math.pi / 2, aim) == 0
    assert sphero_heading(0.0, aim) == 90
    assert sphero_heading(math.pi, aim) == 270
    assert sphero_heading(-math.pi / 2, aim) == 180
    assert sphero_heading(0.0, 0.0) == 0
    assert sphero_heading(math.radians(30), 0.0) == 330


def test_speed_units_and_validation():
    transport = SpheroTransport([0.0, 0.0], api=object(), top_speed=2.0)
    assert transport.speed_units(0.5) == 64
    assert transport.speed_units(2.0) == 255
    with pytest.raises(ValueError, match="top_speed"):
        transport.speed_units(2.5)
    with pytest.raises(ValueError, match="x0"):
        SpheroTransport([0.0], api=object())
    with pytest.raises(ValueError, match="max_speed"):
        SpheroRobot([0.0, 0.0], api=object(), max_speed=3.0, top_speed=2.0)


def test_command_conversion_sends_heading_and_speed_once():
    robot, api, _ = make(length_scale=1.0)
    assert isinstance(robot, Robot)
    robot.reset()
    assert api.calls == [("stop_roll", None)]
    robot.step(np.array([1.0, 0.0]), 0.25)
    assert api.calls[1:] == [("set_heading", 90), ("set_speed", 32)]
    robot.step(np.array([0.0, 0.0]), 0.25)
    assert api.calls[3:] == []
    robot.step(np.array([-1.0, 1.0]), 0.25)
    assert api.calls[3:] == [("set_heading", 0)]
    robot.step(np.array([0.0, 1.0]), 0.25)
    assert api.calls[4:] == [("set_speed", 64)]


def test_locator_pose_follows_the_robot():
    robot, api, clock = make(x0=(0.2, 0.3), length_scale=0.5)
    robot.reset()
    for _ in range(10):
        obs = robot.step(np.array([0.4, 0.0]), 0.1)
    true = np.array([0.2, 0.3]) + api.offset / 0.5
    assert true[0] > 0.4
    assert abs(true[1] - 0.3) < 1e-9
    assert np.linalg.norm(obs.position - true) < 0.25 * (0.8 / 0.5) + 0.01
    assert obs.state[2] > 0.2


def test_collision_events_reach_the_samples():
    robot, api, clock = make()
    robot.reset()
    robot.step(np.zeros(2), 0.1)
    api.collide()
    api.collide()
    obs = robot.step(np.zeros(2), 0.1)
    np.testing.assert_array_equal(obs.sample_readings, [1, 0])


def test_stale_locator_stops_the_robot():
    robot, api, clock = make(safety={"pose_timeout": 0.4, "resume_timeout": 0.5})
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.5)
    api.stream_until = clock.t
    with pytest.raises(RobotError, match=r"^sphero: stale pose.*stop commanded$"):
        for _ in range(20):
            robot.step(np.array([1.0, 0.0]), 0.1)
    assert api.calls[-1] == ("stop_roll", None) and api.speed == 0
    assert robot.run_record().log["t"].size >= 10


def test_lost_bluetooth_link_reports_failed_stop():
    robot, api, clock = make()
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.2)
    api.fail_after = clock.t + 0.05
    with pytest.raises(
        RobotError, match=r"lost connection \(pose: ConnectionError: BLE.*stop command failed"
    ):
        robot.step(np.array([1.0, 0.0]), 0.5)
    rec = robot.run_record().log
    assert rec["t"].size >= 4
    np.testing.assert_allclose(rec["command_velocity"][-1], [0.5, 0.0])


def test_external_pose_source_replaces_the_locator():
    clock = FakeClock()
    api = FakeSpheroAPI(clock)
    feed = {"seq": 1, "p": np.array([0.7, 0.1])}
    robot = SpheroRobot(
        [0.0, 0.0],
        api=api,
        clock=clock,
        collision_event=COLLISION,
        pose_source=lambda: (feed["seq"], feed["p"]),
        safety={"pose_timeout": 0.3, "resume_timeout": 0.1},
    )
    obs = robot.reset()
    np.testing.assert_allclose(obs.position, [0.7, 0.1])
    with pytest.raises(RobotError, match="stale pose"):
        robot.step(np.zeros(2), 0.5)


def test_missing_spherov2_gives_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "spherov2", None)
    robot = SpheroRobot([0.5, 0.5])
    with pytest.raises(ImportError, match=r"pip install 'ergoloc\[sphero\]'"):
        robot.reset()


def test_real_spherov2_api_matches_the_calls_used():
    pytest.importorskip("spherov2")
    from spherov2 import scanner
    from spherov2.sphero_edu import EventType, SpheroEduAPI

    assert "toy_name" in inspect.signature(scanner.find_toy).parameters
    for name, params in {
        "set_heading": ["heading"],
        "set_speed": ["speed"],
        "stop_roll": ["heading"],
        "register_event": ["event_type", "listener"],
        "get_location": [],
    }.items():
        sig = inspect.signature(getattr(SpheroEduAPI, name))
        assert list(sig.parameters)[1:] == params
    clock = FakeClock()
    api = FakeSpheroAPI(clock)
    transport = SpheroTransport([0.0, 0.0], api=api)
    transport.open()
    assert transport.collision_event is EventType.on_collision
    assert EventType.on_collision in api.listeners
