import numpy as np
import pytest

from ergoloc.baselines import RandomWalkController
from ergoloc.dynamics import DoubleIntegrator, SingleIntegrator, Unicycle

DT = 0.05
LOWER, UPPER = np.zeros(2), np.ones(2)


def run(dynamics, seed, steps, x0=None, **kwargs):
    ctrl = RandomWalkController(dynamics, LOWER, UPPER, DT, np.random.default_rng(seed), **kwargs)
    x = dynamics.initial_state(np.array([0.5, 0.5])) if x0 is None else x0
    ctrl.reset(x)
    states, controls = [x], []
    for _ in range(steps):
        u = ctrl.control(x)
        x = dynamics.step(x, u, DT)
        controls.append(u)
        states.append(x)
    return np.array(states), np.array(controls)


def covered_fraction(positions, cells=10):
    idx = np.clip((positions * cells).astype(int), 0, cells - 1)
    return len({tuple(i) for i in idx}) / cells**2


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_double_integrator_never_leaves_the_box_without_walls(seed):
    dyn = DoubleIntegrator(2, 1.0)
    states, controls = run(dyn, seed, 4000)
    pos = states[:, :2]
    assert np.all(pos >= -1e-12) and np.all(pos <= 1.0 + 1e-12)
    assert np.all(np.abs(controls) <= 1.0)
    assert np.max(np.abs(states[:, 2:])) < 0.5 + 0.1
    assert covered_fraction(pos) > 0.6


def test_single_integrator_stays_inside_and_obeys_the_speed_limit():
    dyn = SingleIntegrator(2, 0.3)
    states, controls = run(dyn, 5, 4000)
    assert np.all(states >= 0.0) and np.all(states <= 1.0)
    assert np.all(np.abs(controls) <= 0.3)
    assert covered_fraction(states) > 0.6


def test_braking_guard_stops_a_robot_heading_for_the_wall():
    # With k_v = 0.5 the velocity loop asks for |u| <= 0.5 (|v - v_ref| < 0.9) and
    # would coast into the wall; only the guard can command the full -u_max.
    dyn = DoubleIntegrator(2, 1.0)
    x0 = np.array([0.9, 0.5, 0.4, 0.0])  # stopping distance 0.08 < 0.1 to the wall
    states, controls = run(dyn, 0, 80, x0=x0, max_speed=0.5, velocity_gain=0.5)
    assert states[:, 0].max() <= 1.0 + 1e-12
    assert states[:, 0].max() > 0.97
    assert np.any(controls[:, 0] == -1.0)


def test_three_dimensional_walk_stays_inside():
    dyn = DoubleIntegrator(3, 0.5)
    ctrl = RandomWalkController(dyn, np.zeros(3), np.ones(3), DT, np.random.default_rng(9))
    x = dyn.initial_state(np.full(3, 0.5))
    ctrl.reset(x)
    for _ in range(2000):
        x = dyn.step(x, ctrl.control(x), DT)
        assert np.all(x[:3] >= -1e-12) and np.all(x[:3] <= 1.0 + 1e-12)


def test_deterministic_given_the_generator_and_seed_dependent():
    dyn = DoubleIntegrator(2, 1.0)
    a, _ = run(dyn, 7, 300)
    b, _ = run(dyn, 7, 300)
    c, _ = run(dyn, 8, 300)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_reset_restarts_the_reference_process():
    dyn = SingleIntegrator(2, 1.0)
    ctrl = RandomWalkController(dyn, LOWER, UPPER, DT, np.random.default_rng(0))
    x = np.array([0.5, 0.5])
    ctrl.reset(x)
    ctrl.control(x)
    ctrl.reset(x, t0=1.5)
    np.testing.assert_array_equal(ctrl.z, 0.0)
    assert ctrl.t == 1.5


@pytest.mark.parametrize(
    ("dynamics", "kwargs", "field"),
    [
        (Unicycle(), {}, "dynamics"),
        (SingleIntegrator(2, 0.3), {"max_speed": 0.5}, "max_speed"),
        (SingleIntegrator(2, 1.0), {"margin": 0.01}, "margin"),
        (DoubleIntegrator(2, 1.0), {"margin": 0.6}, "margin"),
        (DoubleIntegrator(2, 1.0), {"velocity_gain": 40.0}, "velocity_gain"),
        (DoubleIntegrator(2, 1.0), {"correlation_time": 0.0}, "correlation_time"),
        (DoubleIntegrator(2, 1.0), {"rng": None}, "rng"),
    ],
)
def test_bad_parameters_raise(dynamics, kwargs, field):
    args = {"rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        RandomWalkController(dynamics, LOWER, UPPER, DT, **args)


def test_start_outside_the_box_raises():
    dyn = DoubleIntegrator(2, 1.0)
    ctrl = RandomWalkController(dyn, LOWER, UPPER, DT, np.random.default_rng(0))
    with pytest.raises(ValueError, match="^x0:"):
        ctrl.reset(np.array([1.2, 0.5, 0.0, 0.0]))
    with pytest.raises(RuntimeError, match="reset"):
        ctrl.control(np.zeros(4))
