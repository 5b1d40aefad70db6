import math

import numpy as np
import pytest

from ergoloc.world.physics.collision import (
    CollisionConfig,
    CollisionDetector,
    body_frame,
    detection_metrics,
)
from ergoloc.world.physics.drive import SpheroDrive, VelocityCommand, heading_speed
from ergoloc.world.physics.tracker import AlphaBetaFilter, OverheadTracker, TrackerConfig

QUIET = CollisionConfig(noise_sd=0.0, spike_rate=0.0, dead_time=0.2)


def test_body_frame_axes():
    np.testing.assert_allclose(body_frame([1.0, 0.0], 0.0), [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(body_frame([1.0, 0.0], math.pi / 2), [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(body_frame([0.0, 2.0], math.pi / 2), [0.0, 2.0], atol=1e-12)


def test_thresholds_grow_with_speed():
    det = CollisionDetector(QUIET)
    assert det.thresholds(0.0) == (5.0, 5.0)
    assert det.thresholds(1.0) == (8.0, 8.0)
    assert det.thresholds(0.5) == (6.5, 6.5)


def test_detector_threshold_and_dead_time():
    det = CollisionDetector(QUIET)
    rng = np.random.default_rng(0)
    assert not det.process(0.00, [0.0, 4.9], 0.0, rng)
    assert det.process(0.01, [0.0, -5.1], 0.0, rng)
    assert not det.process(0.10, [0.0, 20.0], 0.0, rng)
    assert det.process(0.22, [5.5, 0.0], 0.0, rng)
    assert not det.process(0.50, [6.0, 0.0], 1.0, rng)
    det.reset()
    assert det.process(0.23, [0.0, 9.0], 1.0, rng)


def test_spike_rate_matches_configuration():
    cfg = CollisionConfig(noise_sd=0.0, spike_rate=10.0, spike_sd=1.0, imu_rate_hz=100.0)
    det = CollisionDetector(cfg)
    rng = np.random.default_rng(3)
    n = 20000
    spikes = sum(np.any(det.measure([0.0, 0.0], 1.0, rng) != 0) for _ in range(n))
    assert abs(spikes / n - 0.1) < 5 * math.sqrt(0.1 * 0.9 / n)
    assert not any(np.any(det.measure([0.0, 0.0], 0.0, rng) != 0) for _ in range(500))


def test_white_noise_level():
    det = CollisionDetector(CollisionConfig(noise_sd=0.5, spike_rate=0.0))
    rng = np.random.default_rng(4)
    x = np.array([det.measure([1.0, 2.0], 0.3, rng) for _ in range(4000)])
    np.testing.assert_allclose(x.mean(axis=0), [1.0, 2.0], atol=0.05)
    np.testing.assert_allclose(x.std(axis=0), [0.5, 0.5], rtol=0.06)


@pytest.mark.parametrize(
    "kwargs", [{"x_threshold": 0.0}, {"dead_time": -1.0}, {"imu_rate_hz": float("nan")}]
)
def test_collision_config_validation(kwargs):
    with pytest.raises(ValueError, match="collision."):
        CollisionConfig(**kwargs)


def test_detection_metrics_counts():
    m = detection_metrics(
        detection_t=[1.05, 2.9, 5.0, 7.0],
        bump_start=[1.0, 2.0, 6.99],
        bump_end=[1.2, 3.0, 7.1],
        duration=120.0,
    )
    assert m["n_bumps"] == 3
    assert m["n_detected_bumps"] == 2
    assert m["detection_rate"] == pytest.approx(2 / 3)
    assert m["n_false_alarms"] == 1
    assert m["false_alarms_per_min"] == pytest.approx(0.5)
    empty = detection_metrics([], [], [], 60.0)
    assert math.isnan(empty["detection_rate"]) and empty["n_false_alarms"] == 0
    with pytest.raises(ValueError, match="duration"):
        detection_metrics([], [], [], 0.0)


def test_tracker_latency_and_frame_rate():
    cfg = TrackerConfig(rate_hz=25.0, noise_sd=0.0, latency=0.05, alpha=1.0, beta=0.0)
    tr = OverheadTracker(cfg)
    rng = np.random.default_rng(0)
    tr.reset(0.0, [0.0, 0.0])
    dt = 0.002
    for n in range(1, 501):
        t = n * dt
        tr.capture(t, [0.2 * t, 0.0], rng)
        tr.deliver(t)
    t = 1.0
    t_frame = math.floor((t - 0.05) * 25.0 + 1e-9) / 25.0
    pos, _ = tr.estimate()
    np.testing.assert_allclose(pos, [0.2 * t_frame, 0.0], atol=1e-12)


def test_alpha_beta_converges_to_constant_velocity():
    f = AlphaBetaFilter(alpha=0.5)
    f.reset(0.0, [0.0, 0.0])
    for j in range(1, 120):
        t = j / 30.0
        f.update(t, [0.3 * t, -0.1 * t])
    np.testing.assert_allclose(f.velocity, [0.3, -0.1], atol=1e-6)
    np.testing.assert_allclose(f.position, [0.3 * t, -0.1 * t], atol=1e-6)
    before = f.position.copy()
    f.update(t, [5.0, 5.0])
    np.testing.assert_array_equal(f.position, before)


def test_alpha_beta_smooths_noise():
    cfg = TrackerConfig(noise_sd=0.002, latency=0.0)
    tr = OverheadTracker(cfg)
    rng = np.random.default_rng(1)
    tr.reset(0.0, [0.5, 0.5])
    est = []
    for j in range(1, 3001):
        t = j / 30.0
        tr.capture(t, [0.5, 0.5], rng)
        tr.deliver(t)
        est.append(tr.estimate()[0])
    est = np.array(est[100:])
    assert 0.3 * 0.002 < est[:, 0].std() < 0.8 * 0.002


def test_tracker_prediction_compensates_latency():
    def run(predict):
        cfg = TrackerConfig(rate_hz=30.0, noise_sd=0.0, latency=0.05, predict=predict)
        tr = OverheadTracker(cfg)
        rng = np.random.default_rng(0)
        tr.reset(0.0, [0.0, 0.0])
        dt = 0.002
        for n in range(1, 2001):
            t = n * dt
            tr.capture(t, [0.3 * t, -0.1 * t], rng)
            tr.deliver(t)
        return tr

    t = 4.0
    truth = np.array([0.3 * t, -0.1 * t])
    plain, predicted = run(False), run(True)
    np.testing.assert_array_equal(plain.estimate(t)[0], plain.estimate()[0])
    lag = np.linalg.norm(plain.estimate(t)[0] - truth)
    assert lag > 0.3 * 0.05
    np.testing.assert_allclose(predicted.estimate(t)[0], truth, atol=1e-6)
    np.testing.assert_allclose(predicted.estimate(t)[1], [0.3, -0.1], atol=1e-6)
    np.testing.assert_array_equal(predicted.estimate()[0], plain.estimate()[0])


@pytest.mark.parametrize(
    "kwargs",
    [{"rate_hz": 0.0}, {"noise_sd": -1.0}, {"latency": -0.1}, {"alpha": 0.0}, {"predict": 1}],
)
def test_tracker_config_validation(kwargs):
    with pytest.raises(ValueError, match="tracker."):
        TrackerConfig(**kwargs)


def test_velocity_command_modes():
    cmd = VelocityCommand(max_speed=0.5, u_max=1.0)
    np.testing.assert_allclose(cmd.update([1.0, 0.0], 0.1), [0.1, 0.0])
    np.testing.assert_allclose(cmd.update([1.0, 0.0], 0.1), [0.2, 0.0])
    for _ in range(10):
        v = cmd.update([1.0, 1.0], 0.1)
    assert np.linalg.norm(v) == pytest.approx(0.5)
    fb = VelocityCommand(max_speed=0.5, u_max=1.0, mode="feedback")
    np.testing.assert_allclose(fb.update([0.0, -1.0], 0.1, v_hat=[0.05, 0.0]), [0.05, -0.1])
    with pytest.raises(ValueError, match="v_hat"):
        fb.update([0.0, 0.0], 0.1)


@pytest.mark.parametrize(
    ("u", "msg"), [([1.5, 0.0], "u_max"), ([0.0], "shape"), ([np.inf, 0.0], "finite")]
)
def test_velocity_command_rejects_bad_controls(u, msg):
    with pytest.raises(ValueError, match=msg):
        VelocityCommand(max_speed=0.5, u_max=1.0).update(u, 0.1)


def test_velocity_command_rejects_bad_settings():
    with pytest.raises(ValueError, match="command_mode"):
        VelocityCommand(0.5, 1.0, mode="teleport")
    with pytest.raises(ValueError, match="duration"):
        VelocityCommand(0.5, 1.0).update([0.0, 0.0], 0.0)


def test_heading_speed():
    assert heading_speed([0.0, 0.2]) == pytest.approx((math.pi / 2, 0.2))
    assert heading_speed([0.0, 0.0], previous_heading=1.3) == (1.3, 0.0)


def test_drive_slews_heading_and_limits_acceleration():
    drive = SpheroDrive(max_speed=0.5, max_accel=2.0, response_time=0.1, yaw_rate=math.pi)
    assert drive.slew_heading(0.0, 3.0, 0.1) == pytest.approx(0.1 * math.pi)
    assert drive.slew_heading(3.0, -3.0, 0.5) == pytest.approx(3.0 + (2 * math.pi - 6.0))
    np.testing.assert_allclose(drive.acceleration(0.0, 0.0, 0.4, 0.0, 0.0), [2.0, 0.0])
    np.testing.assert_allclose(drive.acceleration(0.0, 0.0, 0.4, 0.39, 0.0), [0.1, 0.0])
    np.testing.assert_allclose(drive.acceleration(0.0, math.pi, 0.4, 0.1, 0.0), [-1.0, 0.0])
    np.testing.assert_allclose(drive.acceleration(0.0, 0.0, 0.9, 0.0, 0.0), [2.0, 0.0])
    np.testing.assert_allclose(drive.acceleration(0.0, 0.0, 0.9, 0.45, 0.0), [0.5, 0.0])
    with pytest.raises(ValueError, match="drive.max_accel"):
        SpheroDrive(max_accel=0.0)
