import numpy as np
import pytest

from ergoloc.baselines.lqr import LQRTracker, double_integrator_zoh
from ergoloc.dynamics import DoubleIntegrator

DT = 0.05


def run_to(tracker, dynamics, target, seconds):
    x = dynamics.initial_state(np.zeros(tracker.dim))
    states, controls = [], []
    for _ in range(int(round(seconds / DT))):
        u = tracker.control(x, target)
        x = dynamics.step(x, u, DT)
        controls.append(u)
        states.append(x)
    return np.array(states), np.array(controls)


def test_zoh_matches_exact_double_integrator_step():
    a, b = double_integrator_zoh(DT, 2)
    dyn = DoubleIntegrator(2, 1.0)
    x = np.array([0.1, -0.3, 0.7, 0.2])
    u = np.array([0.4, -0.9])
    np.testing.assert_allclose(a @ x + b @ u, dyn.step(x, u, DT), atol=1e-14)


@pytest.mark.parametrize("dim", [2, 3])
def test_gain_solves_the_riccati_equation(dim):
    lqr = LQRTracker(DT, dim=dim)
    a, b, q, r, p = lqr.A, lqr.B, lqr.Q, lqr.R, lqr.P
    gram = r + b.T @ p @ b
    residual = a.T @ p @ a - a.T @ p @ b @ np.linalg.solve(gram, b.T @ p @ a) + q - p
    assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(p))
    np.testing.assert_allclose(lqr.K, np.linalg.solve(gram, b.T @ p @ a), atol=1e-12)
    assert np.all(np.linalg.eigvalsh(p) > 0)


def test_default_weights_are_the_documented_ones():
    lqr = LQRTracker(DT, dim=2)
    np.testing.assert_array_equal(lqr.Q, np.diag([1.0, 1.0, 0.1, 0.1]))
    np.testing.assert_array_equal(lqr.R, 0.01 * np.eye(2))


def test_closed_loop_is_stable():
    lqr = LQRTracker(DT, dim=2)
    assert np.max(np.abs(np.linalg.eigvals(lqr.closed_loop))) < 1.0


def test_unsaturated_control_is_linear_feedback():
    lqr = LQRTracker(DT, dim=2)
    x = np.array([0.2, 0.1, 0.05, -0.02])
    target = np.array([0.21, 0.12])
    expected = -lqr.K @ (x - np.r_[target, 0.0, 0.0])
    np.testing.assert_allclose(lqr.control(x, target), expected)


def test_saturation_is_componentwise_at_the_actuator_limit():
    lqr = LQRTracker(DT, dim=2, u_max=[1.0, 0.5])
    u = lqr.control(np.zeros(4), np.array([5.0, -5.0]))
    np.testing.assert_array_equal(u, [1.0, -0.5])


def test_tracks_a_target_from_rest_within_bounds():
    dyn = DoubleIntegrator(2, 1.0)
    lqr = LQRTracker(DT, dim=2, u_max=dyn.u_max)
    target = np.array([0.6, -0.4])
    states, controls = run_to(lqr, dyn, target, 5.0)
    assert np.all(np.abs(controls) <= 1.0 + 1e-12)
    np.testing.assert_allclose(states[-1, :2], target, atol=1e-3)
    np.testing.assert_allclose(states[-1, 2:], 0.0, atol=1e-3)


def test_a_1_2_move_takes_about_two_seconds_with_little_overshoot():
    dyn = DoubleIntegrator(2, 1.0)
    lqr = LQRTracker(DT, dim=2, u_max=dyn.u_max)
    target = np.array([1.2, 0.0])
    states, _ = run_to(lqr, dyn, target, 8.0)
    within = np.linalg.norm(states[:, :2] - target, axis=1) <= 0.03
    arrival = (np.argmax(within) + 1) * DT
    assert within.any() and 1.0 <= arrival <= 4.0
    assert states[:, 0].max() - 1.2 < 0.1
    assert np.all(np.abs(states[:, 1]) < 1e-12)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"dt": 0.0}, "dt"),
        ({"dim": 0}, "dim"),
        ({"Q": -np.eye(4)}, "Q"),
        ({"Q": np.eye(3)}, "Q"),
        ({"R": np.zeros((2, 2))}, "R"),
        ({"R": np.array([[1.0, 0.5], [0.0, 1.0]])}, "R"),
        ({"u_max": -1.0}, r"u_max\[0\]"),
    ],
)
def test_bad_parameters_raise(kwargs, field):
    args = {"dt": DT, "dim": 2} | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        LQRTracker(**args)


def test_bad_state_or_target_shape_raises():
    lqr = LQRTracker(DT, dim=2)
    with pytest.raises(ValueError, match="^x:"):
        lqr.control(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="^target_position:"):
        lqr.control(np.zeros(4), np.zeros(3))
