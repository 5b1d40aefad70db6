"""check_robot: every backend and wrapper keeps the Robot contract, and a broken robot fails."""

import dataclasses
import importlib.util
import re

import numpy as np
import pytest

from ergoloc.experiments.robots import make_robot
from ergoloc.experiments.scenario import load_scenario, scenario_from_dict
from ergoloc.world.check_robot import check_robot
from ergoloc.world.environment import Environment
from ergoloc.world.escape import EscapingRobot
from ergoloc.world.faults import DropoutRobot
from ergoloc.world.hardware.fakes import dry_run_robot
from ergoloc.world.robot import (
    Observation,
    Robot,
    RobotDescription,
    RobotUsageError,
    RobotWrapper,
    RunRecord,
)
from ergoloc.world.shapes import Circle
from ergoloc.world.travel_gate import TravelGatedRobot

CONTROL = np.array([0.6, 0.3])


def kinematic(name: str = "paper-2d", seed: int = 0):
    return load_scenario(name).kinematic_robot("explore", rng=np.random.default_rng(seed))


def mujoco_robot(**options):
    pytest.importorskip("mujoco")
    from ergoloc.world.physics.mujoco_robot import MujocoRobot

    env = Environment([Circle([0.5, 0.5], 0.1)])
    return MujocoRobot(env.outlines(), [0, 0], [1, 1], [0.35, 0.5], **options)


def stand_in(backend: str):
    env = Environment([Circle([0.5, 0.5], 0.1)])
    return dry_run_robot(backend, env, [0, 0], [1, 1], [0.2, 0.5], rate_hz=20.0, u_max=1.0,
                         geofence=([0, 0], [1, 1]))


def scenario_data(name: str) -> dict:
    """A bundled scenario as a dict; skips when its backend's extra is not installed."""
    data = load_scenario(name).model_dump()
    if data["robot"]["backend"] == "mujoco":
        pytest.importorskip("mujoco")
    return data


def stage_robot(name: str, **sections):
    """The robot a stage builds for a bundled scenario, with some sections changed."""
    data = scenario_data(name)
    for section, values in sections.items():
        data[section].update(values)
    rngs = [np.random.default_rng(i) for i in range(3)]
    return make_robot(scenario_from_dict(data, "x.toml"), "explore", *rngs)


def moving_stage_robot(name: str):
    """The stage 2 robot of a bundled scenario whose world moves during the check's steps."""
    data = scenario_data(name)
    data["localize"]["moves"] = [{"at": 0.1, "theta": [0.7, 0.5, 2.0]}]
    rngs = [np.random.default_rng(i) for i in range(3)]
    return make_robot(scenario_from_dict(data, "x.toml"), "localize", *rngs)


BACKENDS = {
    "kinematic 2-D": lambda: kinematic(),
    "kinematic 3-D": lambda: kinematic("paper-3d"),
    "kinematic escaping": lambda: EscapingRobot(kinematic(), u_max=1.0),
    "kinematic travel gate": lambda: TravelGatedRobot(kinematic(), 0.02),
    "kinematic dropout": lambda: DropoutRobot(kinematic(), 0.3, np.random.default_rng(5)),
    "kinematic stage, min_travel and dropout":
        lambda: stage_robot("paper-2d", sensor={"min_travel": 0.02}, faults={"dropout": 0.2}),
    "mujoco": lambda: mujoco_robot(),
    "mujoco with a tracker outage":
        lambda: mujoco_robot(tracker_outages=[[0.1, 0.3]], pose_timeout=0.1),
    "mujoco stage, escaping and gated": lambda: stage_robot("sphero-experiment"),
    "kinematic stage 2, a world that moves": lambda: moving_stage_robot("paper-2d"),
    "mujoco stage 2, a world that moves": lambda: moving_stage_robot("sphero-experiment"),
    "sphero stand-in": lambda: stand_in("sphero"),
    "ros stand-in": lambda: stand_in("ros"),
    "sphero stand-in, escaping": lambda: EscapingRobot(stand_in("sphero"), u_max=1.0),
}


@pytest.mark.parametrize("name", list(BACKENDS))
def test_every_backend_and_wrapper_passes(name):
    robot = BACKENDS[name]()
    assert isinstance(robot, Robot)
    control = CONTROL if robot.description.n_control == 2 else np.r_[CONTROL, 0.1]
    check_robot(robot, seed=3, steps=10, control=control)


def test_backends_fail_alike_on_misuse():
    robots = [kinematic(), EscapingRobot(kinematic(), u_max=1.0), stand_in("ros")]
    if importlib.util.find_spec("mujoco") is not None:
        robots.append(mujoco_robot())
    for robot in robots:
        with pytest.raises(RobotUsageError, match=r"^reset: call reset\(\) before step\(\)$"):
            robot.step(np.zeros(2), 0.05)
        assert isinstance(robot.reset(seed=0), Observation)
        with pytest.raises(ValueError, match=r"^u: must have shape \(2,\), got shape \(3,\)$"):
            robot.step(np.zeros(3), 0.05)
        with pytest.raises(ValueError, match="^u: must be finite"):
            robot.step(np.array([np.inf, 0.0]), 0.05)
        with pytest.raises(ValueError, match=r"^duration: must be > 0, got -0\.05$"):
            robot.step(np.zeros(2), -0.05)
        robot.close()
        robot.close()
        with pytest.raises(RobotUsageError, match="^close: the robot is closed"):
            robot.step(np.zeros(2), 0.05)
        with pytest.raises(RobotUsageError, match="^close: the robot is closed"):
            robot.reset(seed=0)


def test_descriptions_and_records_of_the_backends():
    assert kinematic().description == RobotDescription(n_control=2)
    assert kinematic().run_record() == RunRecord()
    sphero = stand_in("sphero")
    assert sphero.description.hardware and sphero.description.contact_margin == 0.0365
    assert sphero.description.sample_travel == pytest.approx(0.5 / 20.0)
    sphero.reset()
    sphero.step(CONTROL, 0.2)
    record = sphero.run_record()
    assert (record.pose_holds, record.late_step_stops, record.scene) == (0, 0, None)
    assert record.log["t"].size == 4
    sphero.close()
    with pytest.raises(ValueError, match="^n_control: must be an integer >= 1"):
        RobotDescription(n_control=0)
    with pytest.raises(ValueError, match="^contact_margin: must be >= 0"):
        RobotDescription(n_control=2, contact_margin=-0.1)


class WrongState(RobotWrapper):
    """Reports one state entry too many after a step."""

    def step(self, u, duration):
        obs = super().step(u, duration)
        return dataclasses.replace(obs, state=np.r_[obs.state, 0.0])


class FrozenClock(RobotWrapper):
    """Reports the time of the reset after every step."""

    def step(self, u, duration):
        return dataclasses.replace(super().step(u, duration), t=0.0, sample_t=np.zeros(0),
                                   sample_positions=np.zeros((0, 2)),
                                   sample_readings=np.zeros(0, dtype=int))


class Careless(RobotWrapper):
    """Steps before a reset without complaint, and cannot be closed twice."""

    def __init__(self, robot):
        super().__init__(robot)
        self.closes = 0

    def step(self, u, duration):
        return self.robot.step(u, duration) if self._lifecycle.started else None

    def close(self):
        self.closes += 1
        if self.closes > 1:
            raise RuntimeError("already closed")
        super().close()


class Forgetful(RobotWrapper):
    """Flips its readings after the first run: a seeded reset that does not repeat."""

    def __init__(self, robot):
        super().__init__(robot)
        self.runs = 0

    def reset(self, seed=None):
        self.runs += 1
        return super().reset(seed)

    def step(self, u, duration):
        obs = super().step(u, duration)
        if self.runs < 2:
            return obs
        return dataclasses.replace(obs, sample_readings=1 - obs.sample_readings)


@pytest.mark.parametrize("wrapper, lines", [
    (WrongState, [r"step 1: state: must have shape \(4,\), got \(5,\)"]),
    (FrozenClock, [r"step 1: t: must be 0\.05 \(the previous t plus the duration\), got 0\.0"]),
    (Careless, [r"step before reset\(\): must raise RobotUsageError 'reset:', raised nothing",
                r"close\(\) #2: raised RuntimeError: already closed"]),
    (Forgetful, [r"reset\(seed=0\): a second run differs from the first .*"]),
])
def test_a_broken_robot_fails_with_every_broken_rule(wrapper, lines):
    with pytest.raises(AssertionError) as failure:
        check_robot(wrapper(kinematic()), control=CONTROL)
    first, *found = str(failure.value).splitlines()
    assert first == f"check_robot: {wrapper.__name__} breaks {len(lines)} rule(s):"
    assert len(found) == len(lines)
    for line, pattern in zip(found, lines, strict=True):
        assert re.fullmatch(f"- {pattern}", line), line


def test_a_robot_without_the_interface_fails_at_once():
    class Bare:
        def reset(self, seed=None):
            return Observation(t=0.0, state=np.zeros(2), position=np.zeros(2))

    with pytest.raises(AssertionError, match="description: must be a RobotDescription, got "
                                             "NoneType"):
        check_robot(Bare())
