"""The travel gate: free readings per distance travelled, every contact kept."""

import numpy as np
import pytest

from ergoloc.dynamics import DoubleIntegrator
from ergoloc.experiments.robots import ground_truth, make_robot
from ergoloc.experiments.scenario import load_scenario, scenario_from_dict
from ergoloc.world.environment import Environment
from ergoloc.world.kinematic import KinematicRobot
from ergoloc.world.robot import Observation, Robot, RobotDescription, RunRecord
from ergoloc.world.sensor import ContactSensor
from ergoloc.world.shapes import Circle
from ergoloc.world.travel_gate import TravelGatedRobot


class ScriptedRobot:
    """Replays fixed sample positions and readings, one chunk per step, and logs them."""

    description = RobotDescription(n_control=2)

    def __init__(self, chunks):
        self.chunks = chunks

    def reset(self, seed=None):
        self._i, self._log = 0, []
        return Observation(t=0.0, state=np.zeros(4), position=np.zeros(2))

    def step(self, u, duration):
        pos, y = self.chunks[self._i]
        self._i += 1
        pos = np.asarray(pos, dtype=float).reshape(-1, 2)
        self._log.extend(np.asarray(y).tolist())
        return Observation(t=float(self._i), state=np.zeros(4), position=pos[-1],
                           sample_t=self._i - 1 + np.arange(1, len(y) + 1) / len(y),
                           sample_positions=pos, sample_readings=np.asarray(y, dtype=int))

    def close(self):
        self.closed = True

    def run_record(self):
        y = np.asarray(self._log, dtype=int)
        return RunRecord(log={"t": np.arange(len(self._log)), "reading": y,
                              "contact_object": np.where(y == 1, 0, -1)}, scene="scene")


class FailingRobot(ScriptedRobot):
    """Logs its samples, then stops with an error before returning them."""

    def step(self, u, duration):
        if self._i == len(self.chunks) - 1:
            self._log.extend(np.asarray(self.chunks[self._i][1]).tolist())
            raise RuntimeError("connection lost")
        return super().step(u, duration)


def test_free_readings_are_kept_per_distance_and_contacts_always():
    x = np.arange(1, 11) * 0.005  # 5 mm apart along the x axis
    moving = (np.c_[x, np.zeros(10)], np.zeros(10, dtype=int))
    still = (np.tile([[0.05, 0.0]], (6, 1)), np.array([0, 0, 1, 0, 0, 1]))
    robot = TravelGatedRobot(ScriptedRobot([moving, still]), min_travel=0.02)
    assert isinstance(robot, Robot)
    robot.reset(seed=0)
    first = robot.step(np.zeros(2), 1.0)
    np.testing.assert_allclose(first.sample_positions[:, 0], [0.02, 0.04])
    np.testing.assert_array_equal(first.sample_readings, [0, 0])
    np.testing.assert_allclose(first.sample_t, [0.4, 0.8])
    second = robot.step(np.zeros(2), 1.0)  # standing still: only the two contacts pass
    np.testing.assert_array_equal(second.sample_readings, [1, 1])
    np.testing.assert_allclose(second.sample_t, [1 + 3 / 6, 2.0])
    np.testing.assert_allclose(second.position, [0.05, 0.0])
    log = robot.run_record().log
    assert log["reported"].tolist() == [False, False, False, True, False, False, False, True,
                                        False, False, False, False, True, False, False, True]
    assert robot.run_record().scene == "scene"
    robot.close()
    assert robot.robot.closed


def test_ground_truth_follows_the_reported_samples():
    y = np.array([0, 0, 1, 0, 0, 0, 0, 0, 0, 0])
    moving = (np.c_[np.arange(1, 11) * 0.005, np.zeros(10)], y)
    robot = TravelGatedRobot(ScriptedRobot([moving]), min_travel=0.019)
    robot.reset()
    obs = robot.step(np.zeros(2), 1.0)
    sc = load_scenario("paper-2d")
    contact, index = ground_truth(robot, sc, "explore", obs.sample_positions)
    np.testing.assert_array_equal(obs.sample_readings, [1, 0])  # the contact, then x = 0.035
    np.testing.assert_array_equal(contact, [True, False])
    np.testing.assert_array_equal(index, [0, -1])


def test_samples_logged_by_a_failed_step_are_marked_unreported():
    chunk = (np.c_[np.arange(1, 5) * 0.03, np.zeros(4)], np.zeros(4, dtype=int))
    robot = TravelGatedRobot(FailingRobot([chunk, chunk]), min_travel=0.02)
    robot.reset()
    robot.step(np.zeros(2), 1.0)
    with pytest.raises(RuntimeError, match="connection lost"):
        robot.step(np.zeros(2), 1.0)
    assert robot.run_record().log["reported"].tolist() == [True] * 4 + [False] * 4


def test_recorded_is_absent_when_the_robot_keeps_no_log():
    env = Environment([Circle([0.5, 0.5], 0.2)])
    inner = KinematicRobot(DoubleIntegrator(2, 1.0), env, ContactSensor(), [0, 0], [1, 1],
                           [0.1, 0.1], rng=np.random.default_rng(0))
    robot = TravelGatedRobot(inner, 0.01)
    assert robot.run_record().log == {}
    robot.reset(seed=0)
    total = 0
    last = np.array([0.1, 0.1])
    for _ in range(100):
        obs = robot.step(np.array([1.0, 0.4]), 0.05)
        for p, y in zip(obs.sample_positions, obs.sample_readings, strict=True):
            assert y or np.linalg.norm(p - last) >= 0.01 - 1e-12
            last = p
        total += obs.sample_readings.size
    assert 0 < total < 100


@pytest.mark.parametrize("value", [0.0, -0.01, float("nan"), float("inf")])
def test_min_travel_must_be_positive(value):
    with pytest.raises(ValueError, match="^min_travel: must be > 0"):
        TravelGatedRobot(ScriptedRobot([]), value)


def test_step_before_reset_is_refused():
    with pytest.raises(ValueError, match="reset"):
        TravelGatedRobot(ScriptedRobot([]), 0.02).step(np.zeros(2), 0.05)


def test_scenario_min_travel_wraps_the_robot_and_keeps_ground_truth_aligned():
    data = load_scenario("paper-2d").model_dump()
    rngs = np.random.default_rng(0), np.random.default_rng(1)
    plain = make_robot(scenario_from_dict(data, "x.toml"), "explore", *rngs)
    assert not isinstance(plain, TravelGatedRobot)
    data["sensor"]["min_travel"] = 0.03
    sc = scenario_from_dict(data, "x.toml")
    robot = make_robot(sc, "explore", *rngs)
    assert isinstance(robot, TravelGatedRobot) and robot.min_travel == 0.03
    robot.reset(seed=0)
    positions = [robot.step(np.array([0.8, 0.6]), 0.05).sample_positions for _ in range(40)]
    positions = np.concatenate(positions)
    contact, index = ground_truth(robot, sc, "explore", positions)
    np.testing.assert_array_equal(index, sc.environment().object_index(positions))
    assert contact.shape == (positions.shape[0],) and positions.shape[0] < 40
