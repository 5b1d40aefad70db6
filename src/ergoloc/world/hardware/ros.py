"""A ROS robot through rosbridge with roslibpy (paper Sec. VIII).

The paper's experiment ran its tracker, controller and robot over ROS.
:class:`RosRobot` is a :class:`~ergoloc.world.hardware.realtime.RealtimeRobot`
over a :class:`RosTransport`:

- connection: ``roslibpy.Ros(host, port)`` and ``ros.run(timeout)``;
  ``ros.is_connected`` is the link state;
- command: ``geometry_msgs/Twist`` on ``cmd_topic`` with ``linear.x,
  linear.y`` the planar velocity in m/s in the pose frame and zero angular
  velocity (a holonomic velocity interface, as the Sphero ROS drivers offer);
  stop is an all-zero Twist;
- pose: ``pose_topic`` of type ``nav_msgs/Odometry`` (``pose.pose.position``),
  ``geometry_msgs/PoseStamped`` (``pose.position``), ``geometry_msgs/Pose``
  (``position``), ``geometry_msgs/PointStamped`` (``point``),
  ``geometry_msgs/Point`` or ``geometry_msgs/Pose2D`` (``x, y``); a tracker
  topic works as well as odometry.  Freshness is judged on arrival, not on
  header stamps, so clock offsets between machines do not matter;
- collisions: ``collision_topic`` of type ``std_msgs/Bool`` (an event per
  ``data: true``) or ``std_msgs/Empty`` (an event per message).

Positions map to the domain by ``x_domain = (x_m - origin) / length_scale``.
roslibpy callbacks run in its own threads; shared state is locked.
roslibpy is imported only when a connection is opened; without it that
raises a one-line ImportError naming the extra to install.

Recommended import::

    from ergoloc.world.hardware.ros import RosRobot
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ergoloc.validation import check_array, check_choice, check_positive, check_text
from ergoloc.world.hardware.realtime import CountedCollisions, RealtimeRobot
from ergoloc.world.hardware.safety import SafetyConfig, as_safety_config

POSE_TYPES = {
    "nav_msgs/Odometry": ("pose", "pose", "position"),
    "geometry_msgs/PoseStamped": ("pose", "position"),
    "geometry_msgs/Pose": ("position",),
    "geometry_msgs/PointStamped": ("point",),
    "geometry_msgs/Point": (),
    "geometry_msgs/Pose2D": (),
}
COLLISION_TYPES = ("std_msgs/Bool", "std_msgs/Empty")
TWIST = "geometry_msgs/Twist"


def import_roslibpy():
    """Import roslibpy or raise a one-line ImportError."""
    try:
        import roslibpy
    except ImportError as err:
        raise ImportError("RosRobot needs roslibpy: pip install 'ergoloc[ros]'") from err
    return roslibpy


def twist(vx: float, vy: float) -> dict:
    """A ``geometry_msgs/Twist`` message with planar linear velocity (m/s)."""
    return {
        "linear": {"x": float(vx), "y": float(vy), "z": 0.0},
        "angular": {"x": 0.0, "y": 0.0, "z": 0.0},
    }


def message_position(msg: dict, msg_type: str) -> np.ndarray:
    """The ``(x, y)`` position (m) carried by a pose message.

    Parameters
    ----------
    msg : dict
        Decoded rosbridge message.
    msg_type : str
        One of ``POSE_TYPES``.

    Returns
    -------
    ndarray, shape (2,)

    Raises
    ------
    KeyError, TypeError, ValueError
        If the message does not have the fields of its type.
    """
    node = msg
    for key in POSE_TYPES[msg_type]:
        node = node[key]
    return check_array("position", [node["x"], node["y"]])


class RosTransport(CountedCollisions):
    """rosbridge link of :class:`RosRobot` (see the module docstring).

    Parameters
    ----------
    host : str
        rosbridge host.
    port : int
        rosbridge websocket port.
    cmd_topic, pose_topic, collision_topic : str
        Topic names.
    pose_type : str
        One of ``POSE_TYPES``.
    collision_type : str
        One of ``COLLISION_TYPES``.
    length_scale : float
        Metres per domain unit.
    origin : array_like, shape (2,)
        Pose-frame position (m) of the domain origin.
    connect_timeout : float
        Seconds to wait for rosbridge.
    transport : str, optional
        roslibpy transport backend (``"twisted"``, ``"asyncio"``); roslibpy's
        default when ``None``.  Twisted's reactor cannot be restarted within
        a process, asyncio's can reconnect.
    ros : object, optional
        A ``roslibpy.Ros``-like connection to use instead of creating one.
    topic_cls : type, optional
        A ``roslibpy.Topic``-like class ``(ros, name, message_type)``.
    """

    name = "ros"

    def __init__(
        self,
        host: str = "localhost",
        port: int = 9090,
        cmd_topic: str = "/cmd_vel",
        pose_topic: str = "/odom",
        collision_topic: str = "/collision",
        pose_type: str = "nav_msgs/Odometry",
        collision_type: str = "std_msgs/Bool",
        length_scale: float = 1.0,
        origin=(0.0, 0.0),
        connect_timeout: float = 10.0,
        transport: str | None = None,
        ros=None,
        topic_cls=None,
    ):
        check_choice("pose_type", pose_type, sorted(POSE_TYPES))
        check_choice("collision_type", collision_type, COLLISION_TYPES)
        self.length_scale = check_positive("length_scale", length_scale)
        self.connect_timeout = check_positive("connect_timeout", connect_timeout)
        for field, value in (
            ("cmd_topic", cmd_topic),
            ("pose_topic", pose_topic),
            ("collision_topic", collision_topic),
        ):
            check_text(field, value)
        self.origin = check_array("origin", origin, (2,))
        self.host, self.port = host, int(port)
        self.cmd_topic, self.pose_topic, self.collision_topic = (
            cmd_topic,
            pose_topic,
            collision_topic,
        )
        self.pose_type, self.collision_type = pose_type, collision_type
        self.transport = transport
        self.ros = ros
        self._owns_ros = ros is None
        self.topic_cls = topic_cls
        self._topics: dict[str, object] = {}
        super().__init__()
        self._pose: tuple[int, np.ndarray] | None = None
        self._seq = 0
        self.malformed = 0

    # ----------------------------------------------------------- callbacks
    def _on_pose(self, msg) -> None:
        try:
            p = message_position(msg, self.pose_type)
        except (KeyError, TypeError, ValueError):
            with self._lock:
                self.malformed += 1
            return
        with self._lock:
            self._seq += 1
            self._pose = (self._seq, (p - self.origin) / self.length_scale)

    def _on_collision(self, msg) -> None:
        hit = self.collision_type == "std_msgs/Empty" or bool(msg.get("data", False))
        if hit:
            self._count_collision()

    # ----------------------------------------------------------- transport
    def open(self) -> None:
        """Connect to rosbridge (unless a connection was given) and set up topics."""
        if self.ros is None or self.topic_cls is None:
            roslibpy = import_roslibpy()
            if self.topic_cls is None:
                self.topic_cls = roslibpy.Topic
            if self.ros is None:
                extra = {} if self.transport is None else {"transport": self.transport}
                self.ros = roslibpy.Ros(host=self.host, port=self.port, **extra)
                self.ros.run(timeout=self.connect_timeout)
        if self._topics:
            return
        cmd = self.topic_cls(self.ros, self.cmd_topic, TWIST)
        cmd.advertise()
        pose = self.topic_cls(self.ros, self.pose_topic, self.pose_type)
        pose.subscribe(self._on_pose)
        coll = self.topic_cls(self.ros, self.collision_topic, self.collision_type)
        coll.subscribe(self._on_collision)
        self._topics = {"cmd": cmd, "pose": pose, "collision": coll}

    def connected(self) -> bool:
        """``ros.is_connected``."""
        return self.ros is not None and bool(self.ros.is_connected)

    def send_velocity(self, v) -> None:
        """Publish velocity ``v`` (2,) in domain units / s as a Twist in m/s."""
        vx, vy = np.asarray(v, dtype=float) * self.length_scale
        self._topics["cmd"].publish(twist(vx, vy))

    def stop(self) -> None:
        """Publish an all-zero Twist."""
        if "cmd" in self._topics:
            self._topics["cmd"].publish(twist(0.0, 0.0))

    def pose(self) -> tuple[int, np.ndarray] | None:
        """Latest ``(seq, position)`` in domain units, or ``None`` before the first."""
        with self._lock:
            return self._pose

    def close(self) -> None:
        """Unsubscribe, unadvertise and close the connection if this transport made it."""
        for key in ("pose", "collision"):
            if key in self._topics:
                self._topics[key].unsubscribe()
        if "cmd" in self._topics:
            self._topics["cmd"].unadvertise()
        self._topics = {}
        if self.ros is not None and self._owns_ros:
            self.ros.close()
            self.ros = None


class RosRobot(RealtimeRobot):
    """A ROS robot driven by double-integrator commands in real time.

    Parameters
    ----------
    rate_hz, u_max, command_mode, safety, poll_hz, clock, alpha, beta, geofence :
        See :class:`~ergoloc.world.hardware.realtime.RealtimeRobot`.
    body_radius : float
        Distance (m, >= 0) from the tracked point to an object the robot
        touches (a bumper at the tracked point: 0 m); the contact margin stage 1 is scored with.
    max_speed : float
        Top commanded speed (m/s).
    host, port, cmd_topic, pose_topic, collision_topic, pose_type,
    collision_type, length_scale, origin, transport, ros, topic_cls :
        See :class:`RosTransport`; its ``connect_timeout`` is
        ``safety.connect_timeout``.
    """

    def __init__(
        self,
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
        body_radius: float = 0.0,
        host: str = "localhost",
        port: int = 9090,
        cmd_topic: str = "/cmd_vel",
        pose_topic: str = "/odom",
        collision_topic: str = "/collision",
        pose_type: str = "nav_msgs/Odometry",
        collision_type: str = "std_msgs/Bool",
        length_scale: float = 1.0,
        origin=(0.0, 0.0),
        transport: str | None = None,
        ros=None,
        topic_cls=None,
    ):
        safety = as_safety_config(safety)
        link = RosTransport(
            host=host,
            port=port,
            cmd_topic=cmd_topic,
            pose_topic=pose_topic,
            collision_topic=collision_topic,
            pose_type=pose_type,
            collision_type=collision_type,
            length_scale=length_scale,
            origin=origin,
            connect_timeout=safety.connect_timeout,
            transport=transport,
            ros=ros,
            topic_cls=topic_cls,
        )
        check_positive("max_speed", max_speed)
        super().__init__(
            link,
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
