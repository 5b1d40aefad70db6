import math

import numpy as np
import pytest

from ergoloc.world.hardware.realtime import RealtimeRobot, Transport
from ergoloc.world.hardware.safety import (
    PoseWatchdog,
    SafetyConfig,
    as_safety_config,
    stop_and_raise,
)
from ergoloc.world.robot import Robot, RobotError


class FakeClock:
    """Monotonic clock that only moves when slept; hooks see every advance."""

    def __init__(self, t=1000.0):
        self.t = float(t)
        self.hooks = []
        self.sleeps = []

    def monotonic(self):
        return self.t

    def sleep(self, seconds):
        assert seconds >= 0
        self.sleeps.append(seconds)
        self.advance(seconds)

    def advance(self, seconds):
        t_end = self.t + seconds
        while self.t < t_end - 1e-12:
            dt = min(0.001, t_end - self.t)
            self.t += dt
            for hook in self.hooks:
                hook(self.t, dt)


class FakeTransport:
    """Point robot that follows the commanded velocity; poses at a fixed rate."""

    name = "fake"

    def __init__(self, clock, x0=(0.5, 0.5), pose_hz=30.0):
        self.clock = clock
        self.true = np.asarray(x0, float).copy()
        self.v = np.zeros(2)
        self.pose_period = 1.0 / pose_hz
        self._next_pose = clock.t
        self.seq = 0
        self.latest = None
        self.link_up = True
        self.opened = 0
        self.closed = 0
        self.stops = 0
        self.commands = []
        self.events = 0
        self.poses_until = math.inf
        self.fail_commands = False
        self.fail_stop = False
        self.block_command = 0.0
        self.hang = None
        self.received = []
        clock.hooks.append(self._tick)

    def _tick(self, t, dt):
        self.true = self.true + self.v * dt
        if t >= self._next_pose - 1e-12 and t <= self.poses_until:
            self.seq += 1
            self.latest = (self.seq, self.true.copy())
            self._next_pose += self.pose_period

    def open(self):
        self.opened += 1
        if self.latest is None and self.poses_until > self.clock.t:
            self.seq += 1
            self.latest = (self.seq, self.true.copy())

    def connected(self):
        return self.link_up

    def send_velocity(self, v):
        if self.fail_commands:
            raise ConnectionError("radio gone")
        self.commands.append((self.clock.t, np.asarray(v, float).copy()))
        self.received.append("velocity")
        if self.block_command:
            self.clock.advance(self.block_command)
        if self.hang is not None:
            self.hang()
        self.v = np.asarray(v, float).copy()

    def stop(self):
        if self.fail_stop:
            raise ConnectionError("radio gone")
        self.stops += 1
        self.received.append("stop")
        self.v = np.zeros(2)

    def pose(self):
        return self.latest

    def take_collisions(self):
        n, self.events = self.events, 0
        return n

    def close(self):
        self.closed += 1


def make(**kwargs):
    clock = FakeClock()
    transport = FakeTransport(clock)
    robot = RealtimeRobot(transport, clock=clock, **kwargs)
    return robot, transport, clock


def test_fake_satisfies_the_protocols():
    robot, transport, _ = make()
    assert isinstance(transport, Transport)
    assert isinstance(robot, Robot)


def test_step_paces_on_the_clock_and_samples_on_the_grid():
    robot, transport, clock = make(rate_hz=20.0)
    obs = robot.reset()
    np.testing.assert_allclose(obs.state, [0.5, 0.5, 0.0, 0.0])
    t0 = clock.t
    obs = robot.step(np.array([1.0, 0.0]), 0.3)
    assert clock.t - t0 == pytest.approx(0.3, abs=1e-9)
    assert obs.t == pytest.approx(0.3, abs=1e-9)
    np.testing.assert_allclose(obs.sample_t, np.arange(1, 7) * 0.05)
    assert len(transport.commands) == 1
    np.testing.assert_allclose(transport.commands[0][1], [0.3, 0.0])
    assert max(clock.sleeps) <= 0.01 + 1e-12
    obs = robot.step(np.array([0.0, 0.0]), 0.2)
    np.testing.assert_allclose(obs.sample_t, np.arange(7, 11) * 0.05)
    assert transport.true[0] == pytest.approx(0.5 + 0.3 * 0.5, abs=2e-3)
    assert obs.state[2] == pytest.approx(0.3, abs=0.05)


def test_collision_events_are_latched_per_sample():
    robot, transport, clock = make(rate_hz=20.0)
    robot.reset()
    fired = {"done": False}

    def bump(t, dt):
        if not fired["done"] and clock.t - start > 0.12:
            transport.events += 2
            fired["done"] = True

    start = clock.t
    clock.hooks.append(bump)
    obs = robot.step(np.zeros(2), 0.3)
    np.testing.assert_array_equal(obs.sample_readings, [0, 0, 1, 0, 0, 0])


def test_events_before_reset_are_discarded():
    robot, transport, _ = make()
    transport.events = 3
    robot.reset()
    obs = robot.step(np.zeros(2), 0.1)
    assert not obs.sample_readings.any()


def test_stale_pose_stops_and_keeps_data():
    robot, transport, clock = make(safety={"pose_timeout": 0.2, "resume_timeout": 0.3})
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.25)
    transport.poses_until = clock.t + 0.05
    with pytest.raises(RobotError, match=r"^fake: stale pose.*stop commanded$"):
        robot.step(np.array([1.0, 0.0]), 1.0)
    assert transport.stops >= 2 and np.all(transport.v == 0)
    rec = robot.run_record().log
    assert rec["t"].size >= 5 and np.all(np.diff(rec["t"]) > 0)
    assert rec["pose_age"].max() <= 0.2 + 1e-9
    with pytest.raises(RobotError, match="earlier error"):
        robot.step(np.zeros(2), 0.05)
    robot.reset()
    assert robot.step(np.zeros(2), 0.05).sample_t.size == 1


def test_lost_link_and_failing_calls_stop_the_robot():
    robot, transport, clock = make()
    robot.reset()
    robot.step(np.zeros(2), 0.1)
    transport.link_up = False
    with pytest.raises(RobotError, match=r"fake: lost connection; stop commanded"):
        robot.step(np.zeros(2), 0.1)
    assert robot.run_record().log["t"].size == 2

    robot, transport, clock = make()
    robot.reset()
    transport.fail_commands = True
    transport.fail_stop = True
    with pytest.raises(RobotError, match=r"lost connection \(command: ConnectionError.*stop "
                       r"command failed"):
        robot.step(np.zeros(2), 0.1)


def test_overrunning_step_times_out():
    robot, transport, _ = make(safety={"step_timeout": 0.3})
    robot.reset()
    transport.block_command = 0.2
    robot.step(np.zeros(2), 0.1)
    transport.block_command = 0.45
    with pytest.raises(RobotError, match="timeout: step overran"):
        robot.step(np.zeros(2), 0.1)
    assert transport.stops >= 2


def test_reset_without_pose_times_out():
    robot, transport, clock = make(safety={"connect_timeout": 0.5})
    transport.poses_until = -math.inf
    t0 = clock.t
    with pytest.raises(RobotError, match="no pose within connect_timeout"):
        robot.reset()
    assert clock.t - t0 == pytest.approx(0.5, abs=0.02)


def test_feedback_mode_commands_from_the_estimate():
    robot, transport, _ = make(command_mode="feedback")
    robot.reset()
    robot.step(np.array([0.5, 0.0]), 0.5)
    robot.step(np.array([0.0, 0.0]), 0.5)
    v_est = robot.filter.velocity.copy()
    assert v_est[0] == pytest.approx(0.25, abs=0.02)
    robot.step(np.array([0.0, 0.0]), 0.1)
    np.testing.assert_allclose(transport.commands[-1][1], v_est)


def test_input_validation_and_close():
    robot, transport, _ = make()
    with pytest.raises(ValueError, match="reset"):
        robot.step(np.zeros(2), 0.1)
    robot.reset()
    with pytest.raises(ValueError, match="u_max"):
        robot.step(np.array([2.0, 0.0]), 0.1)
    with pytest.raises(ValueError, match="duration"):
        robot.step(np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="poll_hz"):
        RealtimeRobot(transport, rate_hz=50.0, poll_hz=20.0)
    transport.fail_stop = True
    robot.close()
    assert transport.closed == 1


def test_safety_pieces():
    with pytest.raises(ValueError, match="pose_timeout"):
        SafetyConfig(pose_timeout=0.0)
    with pytest.raises(ValueError, match="safety"):
        as_safety_config({"pose_timeout": 1.0, "bogus": 1})
    assert as_safety_config(None) == SafetyConfig()
    dog = PoseWatchdog(0.5)
    assert dog.stale(0.0)
    assert dog.feed(1, 10.0) and not dog.feed(1, 10.4)
    assert not dog.stale(10.4) and dog.stale(10.6)
    assert dog.feed(2, 10.6) and dog.age(10.7) == pytest.approx(0.1)

    calls = []
    with pytest.raises(RobotError, match=r"^bot: lost; stop commanded$"):
        stop_and_raise("bot", "lost", lambda: calls.append(1))
    assert calls == [1]
