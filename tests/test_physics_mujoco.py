import math

import numpy as np
import pytest

pytest.importorskip("mujoco")

from ergoloc.world.physics.collision import detection_metrics  # noqa: E402
from ergoloc.world.physics.mujoco_robot import MujocoRobot  # noqa: E402
from ergoloc.world.robot import Observation, Robot  # noqa: E402

BOX = np.array([[0.6, 0.4], [0.8, 0.4], [0.8, 0.6], [0.6, 0.6]])
U_SHAPE = np.array(
    [[0.35, 0.3], [0.65, 0.3], [0.65, 0.7], [0.55, 0.7], [0.55, 0.4], [0.45, 0.4], [0.45, 0.7],
     [0.35, 0.7]]
)
QUIET = {"noise_sd": 0.0, "spike_rate": 0.0}
R = 0.0365


def _drive(robot, u, seconds, dt=0.05):
    obs = None
    for _ in range(round(seconds / dt)):
        obs = robot.step(np.asarray(u, float), dt)
    return obs


def test_implements_robot_protocol_and_samples_at_rate():
    robot = MujocoRobot([BOX], [0, 0], [1, 1], [0.2, 0.5], rate_hz=20.0)
    assert isinstance(robot, Robot)
    obs = robot.reset(seed=0)
    assert isinstance(obs, Observation)
    np.testing.assert_allclose(obs.state, [0.2, 0.5, 0.0, 0.0])
    obs = robot.step(np.array([0.5, 0.0]), 0.25)
    assert obs.t == pytest.approx(0.25)
    np.testing.assert_allclose(obs.sample_t, [0.05, 0.10, 0.15, 0.20, 0.25])
    assert obs.sample_positions.shape == (5, 2)
    assert obs.sample_readings.dtype.kind == "i"
    assert obs.state.shape == (4,)
    np.testing.assert_allclose(obs.position, obs.state[:2])
    obs = robot.step(np.array([0.5, 0.0]), 0.01)
    assert obs.sample_t.size == 0 and obs.sample_positions.shape == (0, 2)


def test_bump_into_box_stops_at_face_and_is_detected():
    robot = MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], collision=QUIET)
    robot.reset(seed=1)
    _drive(robot, [1.0, 0.0], 2.0)
    rec = robot.run_record().log
    x_true = rec["true_position"][:, 0]
    assert x_true.max() <= 0.6 - R + 1e-3
    assert x_true[-1] == pytest.approx(0.6 - R, abs=2e-3)
    assert rec["bump_start"].size >= 1 and rec["bump_object"][0] == 0
    assert rec["contact"].any() and set(rec["contact_object"][rec["contact"] > 0]) == {0}
    first = rec["bump_start"][0]
    assert np.any(np.abs(rec["detection_t"] - first) < 0.05)
    assert rec["bump_speed"][0] > 0.2
    reading_t = rec["t"][rec["reading"] > 0]
    assert reading_t.size >= 1 and reading_t[0] - first < 0.1


def test_never_enters_a_nonconvex_object():
    robot = MujocoRobot([U_SHAPE], [0, 0], [1, 1], [0.5, 0.85], collision=QUIET)
    robot.reset(seed=2)
    rng = np.random.default_rng(5)
    _drive(robot, [0.0, -1.0], 1.5)
    pocket = robot.run_record().log["true_position"]
    assert np.all(np.abs(pocket[:, 0] - 0.5) < 0.05 - R)
    assert pocket[:, 1].min() == pytest.approx(0.4 + R, abs=2e-3)
    for _ in range(6):
        _drive(robot, rng.uniform(-1, 1, 2), 0.5)
    rec = robot.run_record().log
    clearance = robot.scene.clearance(rec["true_position"])
    assert clearance.min() >= R - 2e-3
    assert rec["contact"].any()
    assert rec["true_position"].min() >= R - 2e-3 and rec["true_position"].max() <= 1 - R + 2e-3


def test_free_space_tracking_and_double_integrator_like_motion():
    robot = MujocoRobot([], [0, 0], [1, 1], [0.2, 0.2], drive={"response_time": 0.05})
    robot.reset(seed=3)
    obs = _drive(robot, [0.5, 0.25], 0.6)
    rec = robot.run_record().log
    v_cmd = np.array([0.5, 0.25]) * 0.6
    np.testing.assert_allclose(rec["command_velocity"][-1], v_cmd, atol=1e-12)
    v_true = np.diff(rec["true_position"], axis=0)[-1] / 0.05
    np.testing.assert_allclose(v_true, v_cmd, atol=0.05)
    np.testing.assert_allclose(obs.state[2:], v_true, atol=0.06)
    lag = np.linalg.norm(rec["position"] - rec["true_position"], axis=1)
    assert lag.max() < 0.35 * (0.05 + 1 / 30) + 0.01
    assert not rec["contact"].any() and not rec["reading"].any()


def test_detector_is_not_the_contact_list():
    deaf = {"x_threshold": 1e6, "y_threshold": 1e6, **QUIET}
    robot = MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], collision=deaf)
    robot.reset(seed=4)
    _drive(robot, [1.0, 0.0], 1.5)
    rec = robot.run_record().log
    assert rec["contact"].any() and not rec["reading"].any()

    jumpy = {"spike_rate": 50.0, "spike_sd": 20.0}
    robot = MujocoRobot([], [0, 0], [1, 1], [0.3, 0.5], collision=jumpy)
    robot.reset(seed=4)
    _drive(robot, [1.0, 0.0], 1.0)
    rec = robot.run_record().log
    assert rec["reading"].any() and not rec["contact"].any()
    m = detection_metrics(rec["detection_t"], rec["bump_start"], rec["bump_end"], 1.0)
    assert m["n_false_alarms"] == rec["detection_t"].size > 0


def test_seeded_runs_repeat_bit_for_bit():
    def run(seed):
        robot = MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.45])
        robot.reset(seed=seed)
        _drive(robot, [1.0, 0.3], 1.0)
        return robot.run_record().log

    a, b, c = run(7), run(7), run(8)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["position"], c["position"])


def test_reset_restarts_the_run():
    robot = MujocoRobot([BOX], [0, 0], [1, 1], np.array([0.3, 0.45, 0.0, 0.0]))
    robot.reset(seed=0)
    _drive(robot, [1.0, 0.0], 0.5)
    obs = robot.reset(seed=0)
    assert obs.t == 0.0 and robot.run_record().log["t"].size == 0
    np.testing.assert_allclose(obs.position, [0.3, 0.45])


def test_rng_from_constructor_and_input_validation():
    robot = MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="reset"):
        robot.step(np.zeros(2), 0.05)
    robot.reset()
    with pytest.raises(ValueError, match="u_max"):
        robot.step(np.array([1.5, 0.0]), 0.05)
    with pytest.raises(ValueError, match="duration"):
        robot.step(np.zeros(2), 0.0511)
    with pytest.raises(ValueError, match="duration"):
        robot.step(np.zeros(2), -0.05)
    bare = MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5])
    with pytest.raises(ValueError, match="seed"):
        bare.reset()
    with pytest.raises(ValueError, match="x0"):
        MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5, 0.1, 0.0])
    with pytest.raises(ValueError, match="collision"):
        MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], collision={"threshold": 1.0})
    with pytest.raises(ValueError, match="rate_hz"):
        MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], rate_hz=0.0)


def test_length_scale_maps_domain_to_metres():
    robot = MujocoRobot([], [0, 0], [2, 2], [0.5, 1.0], length_scale=0.5, collision=QUIET,
                        walls=True)
    robot.reset(seed=0)
    np.testing.assert_allclose(robot.data.qpos[0:2], [0.25, 0.5])
    _drive(robot, [1.0, 0.0], 3.0)
    rec = robot.run_record().log
    assert rec["true_position"][:, 0].max() <= 2.0 - R / 0.5 + 4e-3
    top = np.max(np.linalg.norm(np.diff(rec["true_position"], axis=0), axis=1)) / 0.05
    assert top <= robot.drive.max_speed / 0.5 * 1.05
    assert math.isclose(robot.command.max_speed, robot.drive.max_speed / 0.5)


def test_reading_placed_at_the_collision_event():
    def first_reading(reading_position, predict):
        robot = MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], rate_hz=4.0, collision=QUIET,
                            tracker={"predict": predict}, reading_position=reading_position)
        robot.reset(seed=1)
        _drive(robot, [1.0, 0.0], 2.0)
        rec = robot.run_record().log
        hit = rec["reading"] > 0
        assert hit.any() and rec["t"][hit][0] - rec["detection_t"][0] > 0.05
        return rec["position"][hit][0] - [0.6 - R, 0.5]

    # Latency-compensated estimate at the IMU event: at the face the robot hit.
    assert np.all(np.abs(first_reading("event", True)) < 4e-3)
    # The estimate predicted to the later sample overshoots into the box (the
    # robot stopped); the plain estimate at the event lags behind by the latency.
    assert first_reading("sample", True)[0] > 0.02
    assert first_reading("event", False)[0] < -0.02
    with pytest.raises(ValueError, match="reading_position"):
        MujocoRobot([BOX], [0, 0], [1, 1], [0.3, 0.5], reading_position="later")
