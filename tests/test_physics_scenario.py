import math

import numpy as np
import pytest

from ergoloc.experiments.scenario import load_scenario

SCENARIO = "sphero-experiment"


def test_sphero_scenario_matches_the_paper_experiment():
    s = load_scenario(SCENARIO)
    assert s.robot.backend == "mujoco" and s.robot.dynamics == "double_integrator"
    assert s.sensor.mode == "collision"
    assert s.explore.duration == 120.0 and s.localize.duration == 130.0
    np.testing.assert_allclose(s.localize.theta, [0.5, 0.6, -1.1])
    np.testing.assert_allclose(s.localize.prior_lower, [0.0, 0.0, -math.pi])
    np.testing.assert_allclose(s.localize.prior_upper, [1.2, 1.0, math.pi])
    assert len(s.objects) == 3


@pytest.mark.parametrize("stage", ["explore", "localize"])
def test_sphero_scenario_builds_the_mujoco_robot(stage):
    pytest.importorskip("mujoco")
    from ergoloc.world.physics.mujoco_robot import MujocoRobot

    s = load_scenario(SCENARIO)
    if stage == "explore":
        env, lo, hi, x0 = s.environment(), s.domain.lower, s.domain.upper, s.robot.x0
    else:
        loc = s.localize
        env, lo, hi, x0 = s.moved_environment(), loc.search_lower, loc.search_upper, loc.x0
    robot = MujocoRobot(env.outlines(), lo, hi, x0, rate_hz=s.sensor.rate_hz,
                        u_max=s.robot.u_max, **dict(s.robot.options))
    robot.reset(seed=0)
    assert robot.collision_config.x_threshold == s.robot.options["collision"]["x_threshold"]
    assert robot.tracker_config.latency == s.robot.options["tracker"]["latency"]
    assert sorted(set(robot.scene.geom_object.values())) == [0, 1, 2]
    assert robot.reading_position == "event" and robot.tracker_config.predict
    for _ in range(20):
        obs = robot.step(np.array([1.0, 1.0]), s.robot.dt)
    assert obs.t == pytest.approx(1.0)
    assert np.all(env.object_index(robot.run_record().log["true_position"]) == -1)
