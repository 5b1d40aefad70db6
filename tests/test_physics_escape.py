"""The rolling robot started inside a concave pocket leaves it and reaches every object."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

import ergoloc.experiments.robots as robots  # noqa: E402
from ergoloc.experiments.explore_stepper import ExploreStepper  # noqa: E402
from ergoloc.experiments.scenario import scenario_from_dict  # noqa: E402

# A U open towards -y, 9 cm wide inside (the robot is 7.3 cm across), and two more objects
# up and to the right, where the controller's first plans lead: straight through the U.
U_OPEN_BELOW = [[0.25, 0.47], [0.45, 0.47], [0.45, 0.25], [0.395, 0.25], [0.395, 0.42],
                [0.305, 0.42], [0.305, 0.25], [0.25, 0.25]]
POCKET = {
    "name": "pocket",
    "domain": {"lower": [0.0, 0.0], "upper": [1.0, 1.0]},
    "objects": [{"shape": "polygon", "vertices": U_OPEN_BELOW},
                {"shape": "circle", "center": [0.8, 0.75], "radius": 0.07},
                {"shape": "rectangle", "center": [0.75, 0.2], "size": [0.2, 0.08],
                 "angle": 0.4}],
    "robot": {"dynamics": "double_integrator", "dt": 0.05, "u_max": 1.0, "x0": [0.35, 0.37],
              "backend": "mujoco"},
    "sensor": {"mode": "collision", "rate_hz": 20.0, "false_positive": 0.0,
               "false_negative": 0.0},
    "explore": {"duration": 60.0, "learner": "kernel"},
}


def _run(seed: int = 0):
    stepper = ExploreStepper(scenario_from_dict(POCKET), seed=seed)
    stepper.run()
    record = stepper.robot.run_record().log
    stepper.close()
    below = record["true_position"][:, 1] < 0.24
    left_at = record["t"][np.argmax(below)] if below.any() else np.inf
    return stepper, record, left_at


def test_the_robot_leaves_the_pocket_and_reaches_the_other_objects():
    stepper, record, left_at = _run()
    motion = stepper.motion_metrics()
    assert left_at < 10.0
    assert set(record["bump_object"].tolist()) == {0, 1, 2}
    assert motion["escapes"] >= 1
    assert motion["longest_stall_s"] < 5.0


def test_without_escapes_the_same_robot_stays_in_the_pocket(monkeypatch):
    monkeypatch.setattr(robots, "EscapingRobot", lambda robot, u_max: robot)
    stepper, _, left_at = _run()
    assert left_at > 20.0
    motion = stepper.motion_metrics()
    assert motion["escapes"] == 0 and motion["longest_stall_s"] > 20.0
