"""RosRobot with the real roslibpy against a minimal rosbridge server on 127.0.0.1."""

import asyncio
import json
import threading

import numpy as np
import pytest

pytest.importorskip("roslibpy")
pytest.importorskip("websockets")

from websockets.asyncio.server import serve  # noqa: E402

from ergoloc.world.hardware.ros import RosRobot  # noqa: E402
from ergoloc.world.robot import RobotError  # noqa: E402


class MiniBridge:
    """Speaks the rosbridge JSON protocol: records ops, streams odometry at 30 Hz."""

    def __init__(self):
        self.received = []
        self.subscribed = set()
        self.connections = set()
        self.x = 0.3
        self.loop = asyncio.new_event_loop()
        self._started = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        assert self._started.wait(10), "bridge did not start"

    def _run(self):
        asyncio.set_event_loop(self.loop)
        self.loop.run_until_complete(self._main())

    async def _main(self):
        self._stop = asyncio.Event()
        async with serve(self._handler, "127.0.0.1", 0) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._started.set()
            await self._stop.wait()

    async def _odometry(self, ws):
        while True:
            if "/odom" in self.subscribed:
                msg = {"pose": {"pose": {"position": {"x": self.x, "y": 0.25, "z": 0.0}}}}
                await ws.send(json.dumps({"op": "publish", "topic": "/odom", "msg": msg}))
            await asyncio.sleep(1 / 30)

    async def _handler(self, ws):
        self.connections.add(ws)
        task = asyncio.ensure_future(self._odometry(ws))
        try:
            async for raw in ws:
                msg = json.loads(raw)
                self.received.append(msg)
                if msg["op"] == "subscribe":
                    self.subscribed.add(msg["topic"])
        finally:
            task.cancel()
            self.connections.discard(ws)

    def publish(self, topic, msg):
        for ws in list(self.connections):
            data = json.dumps({"op": "publish", "topic": topic, "msg": msg})
            asyncio.run_coroutine_threadsafe(ws.send(data), self.loop).result(5)

    def drop(self):
        for ws in list(self.connections):
            asyncio.run_coroutine_threadsafe(ws.close(), self.loop).result(5)

    def shutdown(self):
        self.loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(10)


@pytest.fixture()
def bridge():
    b = MiniBridge()
    yield b
    b.shutdown()


def test_ros_robot_over_a_local_rosbridge(bridge):
    robot = RosRobot(
        host="127.0.0.1",
        port=bridge.port,
        transport="asyncio",
        length_scale=0.5,
        safety={"pose_timeout": 1.0, "connect_timeout": 10.0},
    )
    obs = robot.reset()
    np.testing.assert_allclose(obs.position, [0.6, 0.5])
    ops = {(m["op"], m.get("topic")) for m in bridge.received}
    assert {("advertise", "/cmd_vel"), ("subscribe", "/odom"), ("subscribe", "/collision")} <= ops
    subscribe = next(m for m in bridge.received if m.get("topic") == "/odom")
    assert subscribe["type"] == "nav_msgs/Odometry"

    robot.step(np.array([1.0, 0.0]), 0.1)
    bridge.publish("/collision", {"data": True})
    readings = [robot.step(np.array([0.0, 0.0]), 0.1).sample_readings for _ in range(4)]
    assert np.concatenate(readings).sum() == 1
    twists = [m["msg"] for m in bridge.received if m["op"] == "publish"]
    assert twists[0] == {"linear": {"x": 0.0, "y": 0.0, "z": 0.0},
                         "angular": {"x": 0.0, "y": 0.0, "z": 0.0}}
    assert twists[1]["linear"]["x"] == pytest.approx(0.1 * 0.5)

    bridge.drop()
    with pytest.raises(RobotError, match="^ros: lost connection"):
        for _ in range(50):
            robot.step(np.array([0.0, 0.0]), 0.1)
    assert robot.run_record().log["t"].size >= 10
    robot.close()
