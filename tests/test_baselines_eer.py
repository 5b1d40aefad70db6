import numpy as np
import pytest

from ergoloc.baselines import EERController
from ergoloc.dynamics import DoubleIntegrator, SingleIntegrator, Unicycle

DT = 0.05
LOWER, UPPER = np.zeros(2), np.ones(2)


def distance_score(goal):
    return lambda points: -np.linalg.norm(points - goal, axis=1)


def make(score=None, dynamics=None, seed=0, **kwargs):
    dyn = DoubleIntegrator(2, 1.0) if dynamics is None else dynamics
    ctrl = EERController(dyn, LOWER, UPPER, DT, np.random.default_rng(seed), score=score,
                         **kwargs)
    x = dyn.initial_state(np.array([0.5, 0.5]))
    ctrl.reset(x)
    return ctrl, dyn, x


def test_picks_the_best_scoring_candidate():
    region_lo, region_hi = np.array([0.7, 0.1]), np.array([0.9, 0.3])

    def score(points):
        inside = np.all((points >= region_lo) & (points <= region_hi), axis=1)
        return inside + 0.01 * points[:, 0]

    ctrl, _, x = make(score)
    ctrl.control(x)
    assert ctrl.replan_reason == "start"
    assert ctrl.candidates.shape == (200, 2)
    assert np.all((ctrl.candidates >= LOWER) & (ctrl.candidates <= UPPER))
    np.testing.assert_array_equal(ctrl.target, ctrl.candidates[np.argmax(ctrl.scores)])
    assert np.all((ctrl.target >= region_lo) & (ctrl.target <= region_hi))
    in_region = np.all((ctrl.candidates >= region_lo) & (ctrl.candidates <= region_hi), axis=1)
    assert ctrl.target[0] == ctrl.candidates[in_region, 0].max()


def test_replans_on_arrival_and_drives_to_the_target():
    ctrl, dyn, x = make(distance_score(np.array([0.2, 0.8])))
    reasons = []
    for _ in range(200):
        before = x[:2].copy()
        target = ctrl.target
        u = ctrl.control(x)
        reasons.append(ctrl.replan_reason)
        if ctrl.replan_reason == "arrival":
            assert np.linalg.norm(before - target) <= 0.03
        x = dyn.step(x, u, DT)
    assert reasons[0] == "start"
    assert reasons.count("arrival") >= 1
    assert "timeout" not in reasons
    assert np.linalg.norm(x[:2] - [0.2, 0.8]) < 0.1


def test_replans_on_timeout_every_max_target_time():
    slow = DoubleIntegrator(2, 1e-3)
    ctrl, dyn, x = make(distance_score(np.array([0.0, 0.0])), dynamics=slow)
    steps = []
    for k in range(200):
        u = ctrl.control(x)
        if ctrl.replan_reason is not None:
            steps.append((k, ctrl.replan_reason))
        x = dyn.step(x, u, DT)
    assert steps[0] == (0, "start")
    assert steps[1:] == [(60, "timeout"), (120, "timeout"), (180, "timeout")]


def test_replans_when_the_reading_flips():
    ctrl, _, x = make(distance_score(np.array([0.9, 0.9])))
    ctrl.control(x)
    ctrl.observe(0)
    ctrl.control(x)
    assert ctrl.replan_reason is None
    ctrl.observe(np.array([0, 0, 0]))
    ctrl.control(x)
    assert ctrl.replan_reason is None
    ctrl.observe(np.array([0, 1, 1]))
    ctrl.control(x)
    assert ctrl.replan_reason == "flip"
    ctrl.control(x)
    assert ctrl.replan_reason is None
    ctrl.observe(1)
    ctrl.control(x)
    assert ctrl.replan_reason is None
    ctrl.observe(np.array([0]))
    ctrl.control(x)
    assert ctrl.replan_reason == "flip"
    assert ctrl.n_replans == 3


def test_flip_replanning_can_be_disabled_and_empty_batches_are_ignored():
    ctrl, _, x = make(distance_score(np.array([0.9, 0.9])), replan_on_flip=False)
    ctrl.control(x)
    ctrl.observe(np.array([0, 1, 0], dtype=int))
    ctrl.observe(np.array([], dtype=int))
    ctrl.control(x)
    assert ctrl.replan_reason is None and ctrl.n_replans == 1


def test_reset_clears_target_and_readings():
    ctrl, _, x = make(distance_score(np.array([0.9, 0.9])))
    ctrl.control(x)
    ctrl.observe(1)
    ctrl.reset(x, t0=2.0)
    assert ctrl.target is None and ctrl.t == 2.0
    ctrl.control(x)
    assert ctrl.replan_reason == "start"
    ctrl.observe(0)
    ctrl.control(x)
    assert ctrl.replan_reason is None


def test_long_run_with_hard_walls_stays_in_the_box_and_respects_limits():
    # Corner-seeking score: the targets lie near the walls.
    ctrl, dyn, x = make(lambda p: np.linalg.norm(p - 0.5, axis=1), seed=4)
    worst_excursion = 0.0
    for _ in range(3000):
        u = ctrl.control(x)
        assert np.all(np.abs(u) <= dyn.u_max)
        assert np.all((ctrl.target >= LOWER) & (ctrl.target <= UPPER))
        free = dyn.step(x, u, DT)
        worst_excursion = max(worst_excursion, np.max(np.r_[LOWER - free[:2], free[:2] - UPPER]))
        x = dyn.confine(free, LOWER, UPPER)
    assert worst_excursion < 0.02
    assert ctrl.n_replans > 50


def test_single_integrator_is_driven_with_the_speed_limit():
    dyn = SingleIntegrator(2, 0.4)
    ctrl, dyn, x = make(distance_score(np.array([0.1, 0.9])), dynamics=dyn)
    for _ in range(100):
        u = ctrl.control(x)
        assert np.all(np.abs(u) <= 0.4 + 1e-12)
        x = dyn.step(x, u, DT)
    assert np.linalg.norm(x - [0.1, 0.9]) < 0.1


def test_deterministic_given_the_generator():
    runs = []
    for _ in range(2):
        ctrl, dyn, x = make(lambda p: np.sin(7 * p[:, 0]) * np.cos(5 * p[:, 1]), seed=11)
        controls = []
        for _ in range(300):
            u = ctrl.control(x)
            controls.append(u)
            x = dyn.step(x, u, DT)
        runs.append(np.array(controls))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_usage_errors():
    dyn = DoubleIntegrator(2, 1.0)
    x = dyn.initial_state(np.array([0.5, 0.5]))
    ctrl = EERController(dyn, LOWER, UPPER, DT, np.random.default_rng(0))
    with pytest.raises(RuntimeError, match="reset"):
        ctrl.control(x)
    ctrl.reset(x)
    with pytest.raises(RuntimeError, match="set_score"):
        ctrl.control(x)
    ctrl.set_score(lambda p: np.zeros(3))
    with pytest.raises(ValueError, match="^score:"):
        ctrl.control(x)
    with pytest.raises(ValueError, match="^score:"):
        ctrl.set_score(3.0)
    with pytest.raises(ValueError, match="^readings:"):
        ctrl.observe(np.array([0, 2]))
    with pytest.raises(ValueError, match="^x0:"):
        ctrl.reset(np.zeros(3))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"dynamics": Unicycle()}, "dynamics"),
        ({"lower": np.zeros(3), "upper": np.ones(3)}, "bounds"),
        ({"rng": 0}, "rng"),
        ({"n_candidates": 0}, "n_candidates"),
        ({"arrival_tolerance": 0.0}, "arrival_tolerance"),
        ({"max_target_time": -1.0}, "max_target_time"),
        ({"gain": 2.0}, "gain"),
    ],
)
def test_bad_parameters_raise(kwargs, field):
    args = {"dynamics": DoubleIntegrator(2, 1.0), "lower": LOWER, "upper": UPPER, "dt": DT,
            "rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        EERController(**args)
