"""[faults]: validation, sample dropout in both stages, tracker outages on the physics backend."""

import tomllib

import numpy as np
import pytest

from ergoloc.experiments.bundled import resolve_scenario
from ergoloc.experiments.explore import explore
from ergoloc.experiments.localize import localize
from ergoloc.experiments.scenario import ScenarioError, scenario_from_dict
from ergoloc.world.faults import DropoutRobot, check_outages, in_outage
from ergoloc.world.robot import Observation, RobotDescription, RunRecord
from ergoloc.world.travel_gate import TravelGatedRobot


def with_faults(name="paper-2d", source="x.toml", **faults):
    data = tomllib.loads(resolve_scenario(name).read_text())
    if faults:
        data["faults"] = faults
    return scenario_from_dict(data, source)


@pytest.mark.parametrize(("faults", "line"), [
    ({"dropout": 1.5}, "x.toml: faults.dropout: must be in [0, 1), got 1.5"),
    ({"dropout": 1.0}, "x.toml: faults.dropout: must be in [0, 1), got 1.0"),
    ({"dropout": -0.1}, "x.toml: faults.dropout: must be in [0, 1), got -0.1"),
    ({"dropout": "x"}, "x.toml: faults.dropout: must be a number, got 'x'"),
    ({"dropout": float("nan")}, "x.toml: faults.dropout: must be finite, got nan"),
    ({"tracker_outages": [[2.0, 1.0]]},
     "x.toml: faults.tracker_outages[0]: must satisfy 0 <= start < end, got [2, 1]"),
    ({"tracker_outages": [[1.0]]},
     "x.toml: faults.tracker_outages[0]: must be two finite times [start, end], got [1.0]"),
    ({"tracker_outages": [[1.0, 2.0]]},
     "x.toml: faults.tracker_outages: needs the physics backend's tracker (robot.backend = "
     "'mujoco'), got robot.backend = 'kinematic'"),
    ({"noise": 0.1}, "x.toml: faults.noise: unknown key"),
])
def test_faults_are_validated_like_every_field(faults, line):
    with pytest.raises(ScenarioError) as exc:
        with_faults(**faults)
    assert exc.value.problems == (line,)


def test_faults_are_refused_on_hardware():
    data = tomllib.loads(resolve_scenario("paper-2d").read_text())
    data["robot"]["backend"] = "ros"
    data["faults"] = {"dropout": 0.1}
    with pytest.raises(ScenarioError, match=r"x.toml: faults: injected faults are for the "
                                            r"simulated backends \(kinematic, mujoco\)"):
        scenario_from_dict(data, "x.toml")


def test_no_fault_and_zero_dropout_leave_results_unchanged():
    plain = explore(with_faults(), seed=2, duration=3.0, learner="kernel")
    zero = explore(with_faults(dropout=0.0), seed=2, duration=3.0, learner="kernel")
    np.testing.assert_array_equal(plain.sample_positions, zero.sample_positions)
    np.testing.assert_array_equal(plain.readings, zero.readings)
    assert plain.metrics.keys() == zero.metrics.keys() and "faults" not in plain.metrics


def test_dropout_loses_samples_in_stage_1_repeatably():
    sc = with_faults(dropout=0.4)
    a = explore(sc, seed=2, duration=5.0, learner="kernel")
    b = explore(sc, seed=2, duration=5.0, learner="kernel")
    np.testing.assert_array_equal(a.sample_t, b.sample_t)
    assert 30 <= a.readings.size <= 90  # of 100 samples, about 60 kept
    assert np.all(np.isin(np.round(a.sample_t * 20), np.arange(1, 101)))
    assert a.true_contact.size == a.readings.size
    assert a.metrics["faults"] == {"dropout": 0.4, "tracker_outages": []}


def test_dropout_loses_samples_in_stage_2(paper_model):
    result = localize(with_faults(dropout=0.5), paper_model, seed=1, duration=3.0,
                      particles=100)
    assert 10 <= result.readings.size <= 50  # of 60 samples
    assert result.t.size == 60 and np.all(np.isfinite(result.estimates))


class LoggingRobot:
    """Two samples a step, one log row each; the second is a contact."""

    description = RobotDescription(n_control=2)

    def __init__(self):
        self.rows = 0

    def reset(self, seed=None):
        self.rows = 0
        return Observation(t=0.0, state=np.zeros(4), position=np.zeros(2))

    def step(self, u, duration):
        self.rows += 2
        t = np.array([self.rows - 1, self.rows], dtype=float)
        p = np.column_stack([t, np.zeros(2)])
        return Observation(t=t[-1], state=np.zeros(4), position=p[-1], sample_t=t,
                           sample_positions=p, sample_readings=np.array([0, 1]))

    def close(self):
        pass

    def run_record(self):
        return RunRecord(log={"t": np.arange(1, self.rows + 1, dtype=float)})


def test_dropout_and_travel_gate_stack_and_mark_what_was_reported():
    robot = TravelGatedRobot(DropoutRobot(LoggingRobot(), 0.5, np.random.default_rng(0)), 2.5)
    robot.reset()
    passed = [robot.step(np.zeros(2), 1.0).sample_t for _ in range(20)]
    log = robot.run_record().log
    np.testing.assert_array_equal(log["t"][log["reported"]], np.concatenate(passed))
    assert 0 < log["reported"].sum() < 40
    with pytest.raises(ValueError, match="dropout"):
        DropoutRobot(LoggingRobot(), 1.0, np.random.default_rng(0))


def test_a_seeded_reset_repeats_the_losses():
    robot = DropoutRobot(LoggingRobot(), 0.5, np.random.default_rng(0))
    kept = []
    for _ in range(2):
        robot.reset(seed=4)
        kept.append([robot.step(np.zeros(2), 1.0).sample_t.size for _ in range(20)])
    assert kept[0] == kept[1] and 0 < sum(kept[0]) < 40


def test_outage_intervals():
    assert check_outages([[3, 4], [1.0, 2.0]]) == [(1.0, 2.0), (3.0, 4.0)]
    assert in_outage([(1.0, 2.0)], 1.0) and not in_outage([(1.0, 2.0)], 2.0)


def test_tracker_outage_stops_the_physics_robot_then_resumes():
    pytest.importorskip("mujoco")
    from ergoloc.world.physics.mujoco_robot import MujocoRobot

    def run(outages):
        robot = MujocoRobot([], [0, 0], [2, 2], [0.3, 1.0], rng=np.random.default_rng(0),
                            tracker_outages=outages, walls=False)
        robot.reset()
        speeds, samples = [], []
        for _ in range(60):
            obs = robot.step(np.array([0.5, 0.0]), 0.05)
            speeds.append(float(np.linalg.norm(robot.data.qvel[0:2])))
            samples.append(obs.sample_t.size)
        return np.array(speeds), np.array(samples), robot

    free_speeds, free_samples, _ = run(())
    speeds, samples, robot = run([[0.5, 1.5]])
    assert robot.hold.holds == 1
    t = 0.05 * np.arange(1, 61)
    held = (t > 1.2) & (t <= 1.5)  # outage start + pose_timeout + the drive's slowdown
    assert speeds[held].max() < 0.25 * free_speeds[held].min()
    assert samples[(t > 1.1) & (t <= 1.5)].sum() == 0 and free_samples.sum() == 60
    assert speeds[-1] > 0.1 and samples[-10:].sum() == 10  # resumed
