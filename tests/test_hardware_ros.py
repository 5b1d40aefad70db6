import sys

import numpy as np
import pytest
from test_hardware_safety import FakeClock

from ergoloc.world.hardware.ros import (
    POSE_TYPES,
    RosRobot,
    RosTransport,
    message_position,
    twist,
)
from ergoloc.world.robot import Robot, RobotError


class FakeRos:
    """roslibpy.Ros stand-in: a connection flag and a topic -> callbacks table."""

    def __init__(self):
        self.is_connected = True
        self.callbacks = {}
        self.closed = False

    def emit(self, topic, msg):
        for cb in self.callbacks.get(topic, []):
            cb(msg)

    def close(self):
        self.closed = True


class FakeTopic:
    """roslibpy.Topic stand-in recording what is published."""

    published = []

    def __init__(self, ros, name, message_type):
        self.ros, self.name, self.message_type = ros, name, message_type
        self.advertised = self.subscribed = False

    def advertise(self):
        self.advertised = True

    def unadvertise(self):
        self.advertised = False

    def subscribe(self, callback):
        self.subscribed = True
        self.ros.callbacks.setdefault(self.name, []).append(callback)

    def unsubscribe(self):
        self.subscribed = False
        self.ros.callbacks.pop(self.name, None)

    def publish(self, message):
        if not self.ros.is_connected:
            raise ConnectionError("socket closed")
        FakeTopic.published.append((self.name, self.message_type, dict(message)))


class FakeWorld:
    """Point robot following the last Twist; odometry at 30 Hz on the fake clock."""

    def __init__(self, clock, ros, start=(0.6, 0.4)):
        self.ros = ros
        self.p = np.asarray(start, float)
        self.next_odom = clock.t
        self.publishing = True
        clock.hooks.append(self.tick)

    def tick(self, t, dt):
        twists = [m for (n, _, m) in FakeTopic.published if n == "/cmd_vel"]
        if twists:
            lin = twists[-1]["linear"]
            self.p = self.p + dt * np.array([lin["x"], lin["y"]])
        if self.publishing and t >= self.next_odom:
            msg = {"header": {"stamp": {"secs": 0, "nsecs": 0}}, "pose": {"pose": {
                "position": {"x": self.p[0], "y": self.p[1], "z": 0.0}}}}
            self.ros.emit("/odom", msg)
            self.next_odom += 1 / 30


@pytest.fixture()
def rig():
    FakeTopic.published = []
    clock = FakeClock()
    ros = FakeRos()
    world = FakeWorld(clock, ros)
    robot = RosRobot(
        ros=ros, topic_cls=FakeTopic, clock=clock, length_scale=0.5, origin=(0.1, 0.0),
        safety={"pose_timeout": 0.3, "connect_timeout": 1.0, "resume_timeout": 0.5},
    )
    return robot, ros, world, clock


def test_topics_and_twist_conversion(rig):
    robot, ros, world, clock = rig
    assert isinstance(robot, Robot)
    obs = robot.reset()
    np.testing.assert_allclose(obs.position, [(0.6 - 0.1) / 0.5, 0.4 / 0.5])
    assert set(ros.callbacks) == {"/odom", "/collision"}
    robot.step(np.array([1.0, -0.5]), 0.2)
    name, msg_type, msg = FakeTopic.published[-1]
    assert (name, msg_type) == ("/cmd_vel", "geometry_msgs/Twist")
    assert msg["linear"] == pytest.approx({"x": 0.2 * 0.5, "y": -0.1 * 0.5, "z": 0.0})
    assert msg["angular"] == {"x": 0.0, "y": 0.0, "z": 0.0}
    for _ in range(5):
        obs = robot.step(np.zeros(2), 0.1)
    truth = (world.p - [0.1, 0.0]) / 0.5
    assert np.linalg.norm(obs.position - truth) < 0.05
    np.testing.assert_allclose(obs.state[2:], [0.2, -0.1], atol=0.03)


def test_collision_topics(rig):
    robot, ros, world, clock = rig
    robot.reset()
    ros.emit("/collision", {"data": False})
    obs = robot.step(np.zeros(2), 0.05)
    assert obs.sample_readings.tolist() == [0]
    ros.emit("/collision", {"data": True})
    obs = robot.step(np.zeros(2), 0.05)
    assert obs.sample_readings.tolist() == [1]

    empty = RosTransport(ros=FakeRos(), topic_cls=FakeTopic, collision_type="std_msgs/Empty")
    empty._on_collision({})
    empty._on_collision({})
    assert empty.take_collisions() == 2 and empty.take_collisions() == 0


def test_lost_connection_stops_and_keeps_data(rig):
    robot, ros, world, clock = rig
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.3)
    ros.is_connected = False
    with pytest.raises(RobotError, match=r"^ros: lost connection.*; stop command failed"):
        robot.step(np.array([1.0, 0.0]), 0.3)
    assert robot.run_record().log["t"].size == 6


def test_stale_odometry_stops_with_zero_twist(rig):
    robot, ros, world, clock = rig
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.2)
    world.publishing = False
    with pytest.raises(RobotError, match=r"^ros: stale pose.*stop commanded$"):
        robot.step(np.array([1.0, 0.0]), 1.0)
    assert FakeTopic.published[-1][2] == twist(0.0, 0.0)


def test_no_odometry_at_reset_times_out(rig):
    robot, ros, world, clock = rig
    world.publishing = False
    ros.callbacks.clear()
    with pytest.raises(RobotError, match="no pose within connect_timeout=1.0"):
        robot.reset()


@pytest.mark.parametrize(
    ("msg_type", "msg"),
    [
        ("nav_msgs/Odometry", {"pose": {"pose": {"position": {"x": 1.0, "y": 2.0, "z": 0}}}}),
        ("geometry_msgs/PoseStamped", {"header": {}, "pose": {"position": {"x": 1.0, "y": 2.0}}}),
        ("geometry_msgs/Pose", {"position": {"x": 1.0, "y": 2.0}, "orientation": {}}),
        ("geometry_msgs/PointStamped", {"point": {"x": 1.0, "y": 2.0, "z": 0.0}}),
        ("geometry_msgs/Point", {"x": 1.0, "y": 2.0, "z": 0.0}),
        ("geometry_msgs/Pose2D", {"x": 1.0, "y": 2.0, "theta": 0.3}),
    ],
)
def test_pose_message_types(msg_type, msg):
    assert msg_type in POSE_TYPES
    np.testing.assert_allclose(message_position(msg, msg_type), [1.0, 2.0])


def test_malformed_pose_is_counted_not_used():
    t = RosTransport(ros=FakeRos(), topic_cls=FakeTopic, pose_type="geometry_msgs/PoseStamped")
    t._on_pose({"position": {"x": 1.0, "y": 2.0}})
    t._on_pose({"pose": {"position": {"x": "nan", "y": 2.0}}})
    assert t.pose() is None and t.malformed == 2
    t._on_pose({"pose": {"position": {"x": 1.0, "y": 2.0}}})
    assert t.pose()[0] == 1


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"pose_type": "sensor_msgs/Imu"}, "pose_type"),
        ({"collision_type": "std_msgs/Int32"}, "collision_type"),
        ({"cmd_topic": ""}, "cmd_topic"),
        ({"length_scale": -1.0}, "length_scale"),
        ({"origin": (0.0,)}, "origin"),
    ],
)
def test_transport_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RosTransport(**kwargs)


def test_close_releases_topics_but_not_a_given_connection(rig):
    robot, ros, world, clock = rig
    robot.reset()
    robot.close()
    assert ros.callbacks == {} and not ros.closed
    assert FakeTopic.published[-1][2] == twist(0.0, 0.0)


def test_missing_roslibpy_gives_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "roslibpy", None)
    robot = RosRobot(host="127.0.0.1", port=1)
    with pytest.raises(ImportError, match=r"pip install 'ergoloc\[ros\]'"):
        robot.reset()


@pytest.mark.parametrize("field", ["cmd_topic", "pose_topic", "collision_topic"])
def test_empty_topic_names_are_refused(field):
    with pytest.raises(ValueError, match=f"^{field}: must be a non-empty string"):
        RosRobot(host="127.0.0.1", port=1, **{field: ""})
