import numpy as np
import pytest

from ergoloc.baselines import (
    BASELINES,
    EERController,
    LawnmowerController,
    RandomWalkController,
    make_baseline,
)
from ergoloc.baselines.plant import integrator_plant
from ergoloc.dynamics import DoubleIntegrator, SingleIntegrator, Unicycle

LOWER, UPPER = np.zeros(2), np.ones(2)


@pytest.mark.parametrize(
    ("dynamics", "order", "dim"),
    [(SingleIntegrator(2), 1, 2), (SingleIntegrator(3), 1, 3), (DoubleIntegrator(2), 2, 2),
     (DoubleIntegrator(3), 2, 3)],
)
def test_integrators_are_recognised(dynamics, order, dim):
    plant = integrator_plant(dynamics)
    assert (plant.order, plant.dim, plant.n_state) == (order, dim, dynamics.n_state)
    np.testing.assert_array_equal(plant.u_max, dynamics.u_max)


class _DampedDoubleIntegrator(DoubleIntegrator):
    def drift(self, x):
        return np.concatenate([x[2:], -0.5 * x[2:]])


def test_other_dynamics_are_rejected():
    with pytest.raises(ValueError, match="^dynamics:.*Unicycle"):
        integrator_plant(Unicycle())
    with pytest.raises(ValueError, match="^dynamics:.*drift"):
        integrator_plant(_DampedDoubleIntegrator(2))


def test_plant_splits_position_and_velocity():
    plant = integrator_plant(DoubleIntegrator(2))
    x = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(plant.position(x), [1.0, 2.0])
    np.testing.assert_array_equal(plant.velocity(x), [3.0, 4.0])
    with pytest.raises(ValueError, match="^x:"):
        plant.check_state(np.array([1.0, np.nan, 0.0, 0.0]))


@pytest.mark.parametrize(
    ("name", "cls"),
    [("eer", EERController), ("random", RandomWalkController), ("lawnmower", LawnmowerController)],
)
def test_factory_builds_every_baseline_with_the_same_arguments(name, cls):
    dyn = DoubleIntegrator(2, 1.0)
    ctrl = make_baseline(name, dyn, LOWER, UPPER, 0.05, np.random.default_rng(0))
    assert isinstance(ctrl, cls)
    assert name in BASELINES
    x = dyn.initial_state(np.array([0.4, 0.6]))
    ctrl.reset(x)
    if name == "eer":
        ctrl.set_score(lambda p: p[:, 0])
    u = ctrl.control(x)
    assert u.shape == (2,) and np.all(np.abs(u) <= 1.0)


def test_factory_forwards_parameters_and_rejects_unknown_names():
    dyn = SingleIntegrator(2, 1.0)
    ctrl = make_baseline("eer", dyn, LOWER, UPPER, 0.05, np.random.default_rng(0),
                         n_candidates=50)
    assert ctrl.n_candidates == 50
    with pytest.raises(ValueError, match="^name:"):
        make_baseline("ergodic", dyn, LOWER, UPPER, 0.05)
    with pytest.raises(ValueError, match="^rng:"):
        make_baseline("random", dyn, LOWER, UPPER, 0.05)
