import numpy as np
import pytest

from ergoloc.baselines import LawnmowerController, boustrophedon_waypoints
from ergoloc.dynamics import DoubleIntegrator, SingleIntegrator, Unicycle

DT = 0.05
LOWER, UPPER = np.zeros(2), np.ones(2)


def sweep(dynamics, lower=LOWER, upper=UPPER, x0=None, max_steps=5000, sweeps=1, **kwargs):
    ctrl = LawnmowerController(dynamics, lower, upper, DT, **kwargs)
    x = dynamics.initial_state(lower + 0.3 * (upper - lower)) if x0 is None else x0
    ctrl.reset(x)
    states, controls, targets = [x], [], []
    for _ in range(max_steps):
        u = ctrl.control(x)
        targets.append(ctrl.index)
        x = dynamics.step(x, u, DT)
        controls.append(u)
        states.append(x)
        if ctrl.sweeps_completed >= sweeps:
            break
    return ctrl, np.array(states), np.array(controls), np.array(targets)


def coverage(positions, lower, upper, spacing, substeps=10):
    # Densify the sampled path, then count the spacing-sized cells it passes through.
    a, b = positions[:-1], positions[1:]
    s = np.linspace(0.0, 1.0, substeps, endpoint=False)[:, None, None]
    path = (a + s * (b - a)).reshape(-1, positions.shape[1])
    counts = np.ceil((upper - lower) / spacing - 1e-9).astype(int)
    idx = np.clip(((path - lower) / (upper - lower) * counts).astype(int), 0, counts - 1)
    return len({tuple(i) for i in idx}) / np.prod(counts)


def test_waypoints_form_a_boustrophedon():
    wp = boustrophedon_waypoints(LOWER, UPPER, 0.25)
    expected = [[0.125, 0.125], [0.875, 0.125], [0.875, 0.375], [0.125, 0.375],
                [0.125, 0.625], [0.875, 0.625], [0.875, 0.875], [0.125, 0.875]]
    np.testing.assert_allclose(wp, expected)


def test_lane_spacing_never_exceeds_the_requested_spacing():
    wp = boustrophedon_waypoints([0.0, -1.0], [2.0, 0.3], 0.3)
    lanes = np.unique(wp[:, 1])
    assert lanes.size == 5  # ceil(1.3 / 0.3)
    assert np.all(np.diff(lanes) <= 0.3)
    assert lanes[0] - (-1.0) <= 0.15 and 0.3 - lanes[-1] <= 0.15


def test_three_dimensional_snake_moves_one_cell_at_a_time():
    wp = boustrophedon_waypoints(np.zeros(3), np.ones(3), 0.25)
    assert wp.shape == (2 * 16, 3)
    lanes = wp[::2, 1:]
    steps = np.abs(np.diff(lanes, axis=0)).sum(axis=1)
    np.testing.assert_allclose(steps, 0.25)
    assert len({tuple(c) for c in lanes}) == 16
    np.testing.assert_array_equal(wp[0::2, 1:], wp[1::2, 1:])


@pytest.mark.parametrize("dynamics", [DoubleIntegrator(2, 1.0), SingleIntegrator(2, 0.5)])
def test_one_sweep_covers_the_box_within_bounds(dynamics):
    ctrl, states, controls, targets = sweep(dynamics, spacing=0.05)
    assert ctrl.sweeps_completed == 1
    pos = states[:, :2]
    assert np.all(pos >= 0.0) and np.all(pos <= 1.0)
    assert np.all(np.abs(controls) <= dynamics.u_max)
    assert set(targets) == set(range(len(ctrl.waypoints)))
    assert coverage(pos, LOWER, UPPER, 0.05) > 0.95


def test_default_spacing_is_five_percent_of_the_smallest_side():
    lower, upper = np.array([0.0, 0.0]), np.array([2.0, 1.0])
    dyn = DoubleIntegrator(2, 1.0)
    ctrl, states, _, _ = sweep(dyn, lower, upper, max_steps=10000)
    assert ctrl.spacing == pytest.approx(0.05)
    assert np.unique(ctrl.waypoints[:, 1]).size == 20
    assert coverage(states[:, :2], lower, upper, 0.05) > 0.95


def test_sweep_reverses_at_the_end():
    dyn = SingleIntegrator(2, 1.0)
    ctrl, _, _, targets = sweep(dyn, spacing=0.25, sweeps=2, max_steps=20000)
    n = len(ctrl.waypoints)
    visits = [t for i, t in enumerate(targets) if i == 0 or t != targets[i - 1]]
    # Up the list, back down to 0, and turned round again towards 1.
    assert visits == list(range(n)) + list(range(n - 2, -1, -1)) + [1]
    assert ctrl.sweeps_completed == 2


def test_reset_starts_from_the_nearer_end():
    dyn = SingleIntegrator(2, 1.0)
    ctrl = LawnmowerController(dyn, LOWER, UPPER, DT, spacing=0.25)
    ctrl.reset(np.array([0.1, 0.9]))
    assert ctrl.index == len(ctrl.waypoints) - 1
    ctrl.reset(np.array([0.1, 0.1]))
    assert ctrl.index == 0


def test_repeatable():
    dyn = DoubleIntegrator(2, 1.0)
    _, a, _, _ = sweep(dyn, spacing=0.1)
    _, b, _, _ = sweep(dyn, spacing=0.1)
    np.testing.assert_array_equal(a, b)


def test_one_dimensional_cross_section_degenerate_box():
    # A box narrower than the spacing across the lanes has a single lane.
    wp = boustrophedon_waypoints([0.0, 0.0], [1.0, 0.04], 0.05)
    np.testing.assert_allclose(wp, [[0.025, 0.02], [0.975, 0.02]])


@pytest.mark.parametrize(
    ("dynamics", "kwargs", "field"),
    [
        (Unicycle(), {}, "dynamics"),
        (DoubleIntegrator(2, 1.0), {"spacing": 0.0}, "spacing"),
        (DoubleIntegrator(2, 1.0), {"spacing": 0.05, "arrival_tolerance": 0.03},
         "arrival_tolerance"),
        (DoubleIntegrator(2, 1.0), {"gain": 3.0}, "gain"),
        (SingleIntegrator(2, 1.0), {"Q": np.eye(4)}, "Q"),
    ],
)
def test_bad_parameters_raise(dynamics, kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        LawnmowerController(dynamics, LOWER, UPPER, DT, **kwargs)
