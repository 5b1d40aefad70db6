import numpy as np
import pytest

from ergoloc.dynamics import DoubleIntegrator, SingleIntegrator, Unicycle
from ergoloc.world.environment import Environment, MovedEnvironment
from ergoloc.world.kinematic import KinematicRobot
from ergoloc.world.robot import Robot
from ergoloc.world.sensor import ContactSensor
from ergoloc.world.shapes import Circle, Rectangle, Sphere

LOWER, UPPER = [0.0, 0.0], [1.0, 1.0]
ENV = Environment([Circle([0.5, 0.5], 0.2), Rectangle([0.8, 0.2], [0.15, 0.15])])


def make_robot(rate_hz=20.0, x0=(0.1, 0.1), dynamics=None, env=ENV, sensor=None, **kwargs):
    kwargs.setdefault("rng", np.random.default_rng(0))
    return KinematicRobot(dynamics or DoubleIntegrator(2, 1.0), env,
                          sensor or ContactSensor(rate_hz=rate_hz), LOWER, UPPER, x0, **kwargs)


def test_implements_robot_protocol():
    robot = make_robot()
    assert isinstance(robot, Robot)
    obs = robot.reset(seed=0)
    assert obs.t == 0.0
    np.testing.assert_array_equal(obs.state, [0.1, 0.1, 0.0, 0.0])
    np.testing.assert_array_equal(obs.position, [0.1, 0.1])
    np.testing.assert_array_equal(obs.sample_t, [0.0])
    assert obs.sample_positions.shape == (1, 2) and obs.sample_readings.shape == (1,)
    robot.close()


def test_one_sample_per_step_at_matching_rate():
    robot = make_robot(rate_hz=20.0)
    robot.reset(seed=0)
    times = []
    for _ in range(200):
        obs = robot.step(np.array([0.3, 0.2]), 0.05)
        assert obs.sample_t.shape == (1,)
        assert obs.sample_t[0] == pytest.approx(obs.t, abs=1e-12)
        np.testing.assert_array_equal(obs.sample_positions[0], obs.position)
        times.append(obs.sample_t[0])
    np.testing.assert_allclose(times, np.arange(1, 201) / 20.0, atol=1e-12)


def test_fast_sensor_samples_along_the_substepped_path():
    robot = make_robot(rate_hz=50.0, x0=(0.2, 0.3))
    robot.reset(seed=0)
    u = np.array([0.4, -0.2])
    for step in range(3):
        obs = robot.step(u, 0.1)
        t = 0.1 * step + 0.02 * np.arange(1, 6)
        np.testing.assert_allclose(obs.sample_t, t, atol=1e-12)
        # Double integrator from rest under constant u: p(t) = x0 + u t^2 / 2.
        np.testing.assert_allclose(obs.sample_positions,
                                   np.array([0.2, 0.3]) + 0.5 * u * t[:, None] ** 2, atol=1e-12)


def test_incommensurate_rate_and_irregular_steps_keep_the_clock():
    robot = make_robot(rate_hz=7.0)
    robot.reset(seed=0)
    rng = np.random.default_rng(1)
    sample_t, t0 = [0.0], 0.0
    while t0 < 10.0:
        obs = robot.step(np.zeros(2), float(rng.uniform(0.01, 0.4)))
        assert np.all(obs.sample_t > t0) and np.all(obs.sample_t <= obs.t + 1e-12)
        sample_t.extend(obs.sample_t)
        t0 = obs.t
    k = np.arange(len(sample_t))
    np.testing.assert_allclose(sample_t, k / 7.0, atol=1e-12)
    assert len(sample_t) == int(np.floor(t0 * 7.0)) + 1


def test_slow_sensor_skips_steps():
    robot = make_robot(rate_hz=5.0)
    robot.reset(seed=0)
    counts = [robot.step(np.zeros(2), 0.05).sample_t.size for _ in range(12)]
    assert counts == [0, 0, 0, 1] * 3
    empty = robot.step(np.zeros(2), 0.05)
    assert empty.sample_positions.shape == (0, 2) and empty.sample_readings.shape == (0,)


def test_walls_clamp_position_and_stop_outward_velocity():
    robot = make_robot(x0=(0.9, 0.5))
    robot.reset(seed=0)
    for _ in range(20):
        obs = robot.step(np.array([1.0, 0.5]), 0.05)
        assert np.all(obs.sample_positions >= 0.0) and np.all(obs.sample_positions <= 1.0)
    x, y, vx, vy = obs.state
    assert x == 1.0 and vx == 0.0
    # The robot slides along the wall: the tangential motion is untouched.
    assert y == pytest.approx(0.5 + 0.5 * 0.5 * 1.0**2) and vy == pytest.approx(0.5)
    # Pulling back starts from rest at the wall.
    back = robot.step(np.array([-1.0, 0.0]), 0.05)
    assert back.state[0] == pytest.approx(1.0 - 0.5 * 0.05**2)


def test_single_integrator_wall():
    robot = make_robot(dynamics=SingleIntegrator(2, 1.0), x0=(0.05, 0.5))
    robot.reset()
    obs = robot.step(np.array([-1.0, 0.0]), 0.5)
    np.testing.assert_allclose(obs.state, [0.0, 0.5])


def test_unicycle_follows_the_exact_arc_at_any_substep():
    v, w = 0.3, 1.0
    exact = np.array([0.3 + v / w * np.sin(w), 0.3 + v / w * (1 - np.cos(w))])
    for max_substep in (0.2, 0.1, 0.01):
        robot = make_robot(dynamics=Unicycle(1.0), x0=(0.3, 0.3), max_substep=max_substep)
        robot.reset()
        for _ in range(5):
            obs = robot.step(np.array([v, w]), 0.2)
        assert obs.state[2] == pytest.approx(w)
        np.testing.assert_allclose(obs.position, exact, atol=1e-13)


def test_reproducible_with_seed():
    sensor = ContactSensor(false_positive=0.3, false_negative=0.3)
    controls = np.random.default_rng(2).uniform(-1, 1, (100, 2))

    def run(robot, seed):
        first = robot.reset(seed=seed)
        obs = [robot.step(u, 0.05) for u in controls]
        readings = np.concatenate([first.sample_readings] + [o.sample_readings for o in obs])
        return readings, np.array([o.state for o in obs])

    robot = make_robot(sensor=sensor)
    r1, s1 = run(robot, 3)
    r2, s2 = run(robot, 3)
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_array_equal(s1, s2)
    r3, s3 = run(robot, 4)
    np.testing.assert_array_equal(s1, s3)  # noise does not move the robot
    assert not np.array_equal(r1, r3)
    r4, _ = run(robot, None)  # no seed: the generator continues
    assert not np.array_equal(r4, r3)
    r5, _ = run(make_robot(sensor=sensor, rng=np.random.default_rng(3)), None)
    np.testing.assert_array_equal(r5, r1)


def test_noise_free_readings_match_the_environment():
    robot = make_robot(x0=(0.1, 0.5))
    robot.reset(seed=0)
    pos, readings = [], []
    for _ in range(40):
        obs = robot.step(np.array([0.5, 0.0]), 0.05)
        pos.append(obs.sample_positions)
        readings.append(obs.sample_readings)
    pos, readings = np.vstack(pos), np.concatenate(readings)
    assert readings.any() and not readings.all()
    np.testing.assert_array_equal(readings, ENV.contains(pos).astype(int))


def test_runs_in_the_search_space_with_a_moved_environment():
    theta = np.array([0.6, 0.55, 0.7])
    moved = MovedEnvironment(ENV, theta, [0.5, 0.5])
    robot = KinematicRobot(DoubleIntegrator(2, 1.0), moved, ContactSensor(), [0, 0], [1.2, 1.2],
                           [0.6, 0.1])
    robot.reset(seed=0)
    pos, readings = [], []
    for _ in range(30):
        obs = robot.step(np.array([0.0, 1.0]), 0.05)
        pos.append(obs.sample_positions)
        readings.append(obs.sample_readings)
    pos, readings = np.vstack(pos), np.concatenate(readings)
    assert readings.any()  # the moved disc sits at t = (0.6, 0.55)
    np.testing.assert_array_equal(readings, moved.contains(pos).astype(int))


def test_three_dimensional_robot():
    env = Environment([Sphere([0.5, 0.5, 0.5], 0.2)])
    robot = KinematicRobot(DoubleIntegrator(3, 1.0), env, ContactSensor(), [0, 0, 0], [1, 1, 1],
                           [0.5, 0.5, 0.1])
    robot.reset(seed=0)
    obs = [robot.step(np.array([0.0, 0.0, 1.0]), 0.05) for _ in range(20)]
    assert obs[-1].sample_positions.shape == (1, 3)
    assert any(o.sample_readings[0] == 1 for o in obs)


def test_control_bound_tolerance():
    robot = make_robot()
    robot.reset()
    robot.step(np.array([1.0 + 1e-12, -1.0]), 0.05)  # rounding slack is accepted
    with pytest.raises(ValueError, match=r"^u: must satisfy \|u_i\| <= u_max"):
        robot.step(np.array([1.001, 0.0]), 0.05)


@pytest.mark.parametrize("call, message", [
    (lambda r: r.step(np.zeros(3), 0.05), r"^u: must have shape \(2,\)"),
    (lambda r: r.step(np.array([np.nan, 0.0]), 0.05), "^u: must be finite"),
    (lambda r: r.step(np.zeros(2), 0.0), "^duration: must be > 0"),
    (lambda r: r.step(np.zeros(2), -0.1), "^duration: must be > 0"),
])
def test_bad_step_raises(call, message):
    robot = make_robot()
    robot.reset()
    with pytest.raises(ValueError, match=message):
        call(robot)


def test_step_before_reset_raises():
    with pytest.raises(RuntimeError, match="^reset:"):
        make_robot().step(np.zeros(2), 0.05)


@pytest.mark.parametrize("kwargs, message", [
    ({"sensor": ContactSensor(mode="collision")}, "^sensor.mode: the kinematic robot simulates"),
    ({"x0": (1.2, 0.5)}, "^x0_position: must lie in the box"),
    ({"x0": (0.5,)}, r"^x0_position: must have shape \(2,\)"),
    ({"env": Environment([Sphere([0, 0, 0], 1)])}, "^environment: must be 2-D"),
    ({"dynamics": DoubleIntegrator(3, 1.0)}, "^lower: must have 3 coordinates"),
    ({"rng": 42}, "^rng: must be a numpy.random.Generator"),
    ({"max_substep": 0.0}, "^max_substep: must be > 0"),
])
def test_bad_construction_raises(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_robot(**kwargs)


def test_reset_without_any_generator_is_refused():
    robot = make_robot(rng=None)
    with pytest.raises(ValueError, match="^seed: the robot has no noise generator"):
        robot.reset()
    assert robot.reset(seed=3).sample_readings.shape == (1,)
