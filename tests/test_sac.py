import numpy as np
import pytest

from ergoloc.dynamics import ControlAffine, DoubleIntegrator, SingleIntegrator, Unicycle
from ergoloc.ergodic import CosineBasis, ErgodicSAC, ergodic_metric
from ergoloc.ergodic import sac as sac_module


def blob_target(basis, centre, spread, seed=0):
    rng = np.random.default_rng(seed)
    pts = rng.normal(centre, spread, (4000, basis.dim))
    pts = pts[np.all((pts > basis.lower) & (pts < basis.upper), axis=1)]
    return basis.coefficients_from_samples(pts)


def controller_with_history(steps=15, **params):
    basis = CosineBasis([0.0, 0.0], [1.0, 1.0], 8)
    dyn = DoubleIntegrator(2)
    ctrl = ErgodicSAC(dyn, basis, 0.1, **params)
    phik = blob_target(basis, [0.6, 0.4], 0.15)
    ctrl.set_target(phik)
    x = dyn.initial_state([0.3, 0.5])
    ctrl.reset(x)
    history = []
    for _ in range(steps):
        history.append(x[:2].copy())
        x = dyn.step(x, ctrl.control(x), 0.1)
    return ctrl, dyn, basis, phik, np.array(history), x


def batch_metric(basis, phik, history, states):
    pts = np.vstack([history, states[1:, :2]])
    return ergodic_metric(basis.evaluate(pts).mean(axis=0), phik, basis.lambda_k)


def test_normalized_cost_is_the_ergodic_metric_of_past_and_future():
    ctrl, dyn, basis, phik, history, x = controller_with_history(
        cost_scaling="normalized", barrier_weight=0.0)
    controls = np.random.default_rng(1).uniform(-1, 1, (ctrl.horizon_steps, 2))
    states = dyn.rollout(x, controls, 0.1)
    assert ctrl.trajectory_cost(states) == pytest.approx(batch_metric(basis, phik, history,
                                                                      states), rel=1e-12)


def test_elapsed_cost_is_the_metric_times_the_squared_duration():
    ctrl, dyn, basis, phik, history, x = controller_with_history(barrier_weight=0.0)
    controls = np.zeros((ctrl.horizon_steps, 2))
    states = dyn.rollout(x, controls, 0.1)
    duration = 0.1 * (len(history) + ctrl.horizon_steps)
    assert ctrl.trajectory_cost(states) == pytest.approx(
        duration**2 * batch_metric(basis, phik, history, states), rel=1e-12)


@pytest.mark.parametrize("node", [0, 3])
def test_adjoint_matches_finite_differences_of_the_metric(node):
    ctrl, dyn, basis, phik, history, x = controller_with_history(
        cost_scaling="normalized", barrier_weight=0.0)
    controls = np.random.default_rng(2).uniform(-1, 1, (ctrl.horizon_steps, 2))
    states = dyn.rollout(x, controls, 0.1)
    rho = ctrl.costate(states, controls)

    def metric_after(perturbation):
        tail = dyn.rollout(states[node] + perturbation, controls[node:], 0.1)
        return batch_metric(basis, phik, history, np.vstack([states[:node], tail]))

    eps = 1e-6
    fd = [(metric_after(eps * e) - metric_after(-eps * e)) / (2 * eps) for e in np.eye(4)]
    np.testing.assert_allclose(rho[node], fd, rtol=1e-5, atol=1e-10)
    assert np.abs(rho[node]).max() > 1e-4  # a real, non-trivial sensitivity


def test_adjoint_includes_the_wall_barrier():
    ctrl, dyn, basis, phik, history, _ = controller_with_history(barrier_weight=50.0)
    x = np.array([0.97, 0.5, 0.8, 0.0])  # heading out of the box
    controls = np.zeros((ctrl.horizon_steps, 2))
    states = dyn.rollout(x, controls, 0.1)
    rho = ctrl.costate(states, controls)
    eps = 1e-6
    fd = [(ctrl.trajectory_cost(dyn.rollout(x + eps * e, controls, 0.1))
           - ctrl.trajectory_cost(dyn.rollout(x - eps * e, controls, 0.1))) / (2 * eps)
          for e in np.eye(4)]
    np.testing.assert_allclose(rho[0], fd, rtol=1e-5, atol=1e-8)
    assert rho[0][0] > 0 and rho[0][2] > 0  # moving further out costs more


COVERAGE_CASES = [
    (DoubleIntegrator(2), [0.0, 0.0], [1.2, 1.2], 0.1),
    (DoubleIntegrator(3), [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 0.1),
    (Unicycle(), [0.0, 0.0], [1.0, 1.0], 0.05),
    (SingleIntegrator(2), [0.0, 0.0], [1.0, 1.0], 0.05),
]


@pytest.mark.parametrize(("dyn", "lower", "upper", "dt"), COVERAGE_CASES,
                         ids=["di2", "di3", "unicycle", "si2"])
def test_metric_decreases_and_the_robot_stays_inside(dyn, lower, upper, dt):
    basis = CosineBasis(lower, upper, 10 if dyn.dim == 2 else 6)
    lo, hi = basis.lower, basis.upper
    ctrl = ErgodicSAC(dyn, basis, dt)
    ctrl.set_target(blob_target(basis, lo + 0.6 * (hi - lo), 0.15 * (hi - lo)))
    x = dyn.initial_state(lo + 0.2 * (hi - lo))
    ctrl.reset(x)
    checkpoints = {}
    for i in range(1, int(round(40 / dt)) + 1):
        u = ctrl.control(x)
        assert np.all(np.abs(u) <= dyn.u_max)
        x = dyn.step(x, u, dt)  # no walls: the controller alone keeps the robot inside
        pos = x[dyn.explore_index]
        assert np.all(pos >= lo) and np.all(pos <= hi), f"left the box at step {i}: {pos}"
        if i in (int(round(5 / dt)), int(round(40 / dt))):
            checkpoints[i * dt] = ctrl.metric
    early, late = checkpoints.values()
    assert late < 0.3 * early
    assert late < 0.01


def test_target_can_change_during_a_run():
    basis = CosineBasis([0, 0], [1, 1], 10)
    dyn = DoubleIntegrator(2)
    ctrl = ErgodicSAC(dyn, basis, 0.1, window=10.0)
    first, second = blob_target(basis, [0.3, 0.3], 0.1), blob_target(basis, [0.7, 0.7], 0.1)
    ctrl.set_target(first)
    x = dyn.initial_state([0.3, 0.3])
    ctrl.reset(x)
    for step in range(400):
        if step == 200:
            ctrl.set_target(second)
            before = ctrl.metric
        x = dyn.confine(dyn.step(x, ctrl.control(x), 0.1), basis.lower, basis.upper)
    assert ctrl.metric < 0.2 * before
    assert ctrl.statistics.duration <= 10.0 + 1e-9


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_runs_are_repeatable_bit_for_bit(backend):
    def run():
        basis = CosineBasis([0, 0], [1, 1], 10)
        dyn = DoubleIntegrator(2)
        ctrl = ErgodicSAC(dyn, basis, 0.1, backend=backend)
        ctrl.set_target(blob_target(basis, [0.5, 0.5], 0.2))
        x = dyn.initial_state([0.2, 0.8])
        ctrl.reset(x)
        out = []
        for _ in range(100):
            out.append(ctrl.control(x))
            x = dyn.step(x, out[-1], 0.1)
        return np.array(out)

    np.testing.assert_array_equal(run(), run())


def test_plan_and_prediction_are_consistent():
    ctrl, dyn, *_ , x = controller_with_history()
    u = ctrl.control(x)
    np.testing.assert_array_equal(u, ctrl.plan[0])
    np.testing.assert_allclose(ctrl.predicted_states, dyn.rollout(x, ctrl.plan, 0.1))
    assert ctrl.t == pytest.approx(1.6)


def test_horizon_shorter_than_a_step_still_plans_one_step():
    basis = CosineBasis([0, 0], [1, 1], 5)
    dyn = SingleIntegrator(2)
    ctrl = ErgodicSAC(dyn, basis, 0.1, horizon=0.01)
    assert ctrl.horizon_steps == 1
    ctrl.set_target(basis.uniform_coefficients())
    ctrl.reset(dyn.initial_state([0.5, 0.5]))
    assert ctrl.control(np.array([0.5, 0.5])).shape == (2,)


def test_invalid_use_and_parameters():
    basis = CosineBasis([0, 0], [1, 1], 5)
    dyn = DoubleIntegrator(2)
    ctrl = ErgodicSAC(dyn, basis, 0.1)
    with pytest.raises(RuntimeError, match="^phik:"):
        ctrl.control(np.zeros(4))
    with pytest.raises(ValueError, match="^phik:"):
        ctrl.set_target(np.zeros(3))
    with pytest.raises(ValueError, match="^phik:"):
        ctrl.set_target(np.full(25, np.nan))
    with pytest.raises(ValueError, match="^x0:"):
        ctrl.reset(np.array([1.5, 0.5, 0.0, 0.0]))
    ctrl.set_target(basis.uniform_coefficients())
    with pytest.raises(ValueError, match="^x:"):
        ctrl.control(np.zeros(2))
    with pytest.raises(RuntimeError, match="^ck:"):
        _ = ctrl.metric
    bad = [({"R": [[1.0, 2.0], [2.0, 1.0]]}, "R"), ({"R": -1.0}, "R"),
           ({"horizon": 0.0}, "horizon"),
           ({"tau_window": (0.5, 0.2)}, "tau_window"), ({"armijo": 1.5}, "armijo"),
           ({"default_control": "zero"}, "default_control"),
           ({"cost_scaling": "paper"}, "cost_scaling"), ({"barrier_margin": 0.6}, "barrier_margin"),
           ({"line_search_steps": -1}, "line_search_steps"), ({"window": 0.0}, "window")]
    for params, field in bad:
        with pytest.raises(ValueError, match=f"^{field}:"):
            ErgodicSAC(dyn, basis, 0.1, **params)
    with pytest.raises(ValueError, match="^dynamics:"):
        ErgodicSAC(DoubleIntegrator(3), basis, 0.1)
    with pytest.raises(ValueError, match="^dt:"):
        ErgodicSAC(dyn, basis, 0.0)


@pytest.mark.parametrize("params", [{"default_control": "nominal"}, {"tau_window": (0.0, 0.3)},
                                    {"backend": "numpy"}, {"insertions": 1},
                                    {"R": [5.0, 20.0], "line_search_steps": 0}])
def test_alternative_settings_also_cover(params):
    basis = CosineBasis([0, 0], [1, 1], 10)
    dyn = DoubleIntegrator(2)
    ctrl = ErgodicSAC(dyn, basis, 0.1, **params)
    ctrl.set_target(blob_target(basis, [0.5, 0.5], 0.15))
    x = dyn.initial_state([0.2, 0.2])
    ctrl.reset(x)
    metrics = []
    for step in range(1, 301):
        x = dyn.confine(dyn.step(x, ctrl.control(x), 0.1), basis.lower, basis.upper)
        if step in (30, 300):
            metrics.append(ctrl.metric)
    assert metrics[1] < 0.3 * metrics[0]


class DampedPoint(ControlAffine):
    """A model that defines only g, h and df/dx: the generic RK4 paths are used."""

    n_state, n_control = 4, 2
    explore_index = np.arange(2)
    u_max = np.ones(2)
    state_names = ("x", "y", "vx", "vy")

    def drift(self, x):
        return np.concatenate([x[2:], -0.5 * x[2:]])

    def control_matrix(self, x):
        return np.vstack([np.zeros((2, 2)), np.eye(2)])

    def dfdx(self, x, u):
        return np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), -0.5 * np.eye(2)]])


def test_a_generic_control_affine_model_is_controlled():
    basis = CosineBasis([0, 0], [1, 1], 8)
    dyn = DampedPoint()
    ctrl = ErgodicSAC(dyn, basis, 0.1)
    ctrl.set_target(blob_target(basis, [0.4, 0.6], 0.15))
    x = dyn.initial_state([0.8, 0.2])
    ctrl.reset(x)
    for step in range(1, 301):
        x = dyn.step(x, ctrl.control(x), 0.1)
        assert np.all((x[:2] >= 0) & (x[:2] <= 1))
        if step == 30:
            early = ctrl.metric
    assert ctrl.metric < 0.3 * early


# Without the excursion rule of the line search each of these runs leaves the box by 1-3 cm.
@pytest.mark.parametrize(("centre", "dt"), [((0.5, 0.98), 0.1), ((0.03, 0.03), 0.05),
                                            ((0.98, 0.3), 0.1)])
def test_unicycle_stays_inside_when_the_target_lies_on_a_wall(centre, dt):
    basis = CosineBasis([0, 0], [1.2, 1.2], 10)
    dyn = Unicycle()
    ctrl = ErgodicSAC(dyn, basis, dt)
    ctrl.set_target(blob_target(basis, 1.2 * np.array(centre), 0.06))
    x = dyn.initial_state([0.6, 0.6])
    ctrl.reset(x)
    for _ in range(int(round(60 / dt))):
        x = dyn.step(x, ctrl.control(x), dt)
        assert np.all((x[:2] >= 0) & (x[:2] <= 1.2)), x


# --- issue 10: the mode insertion gradient and the choice of tau ----------------------------
EXACT_MODELS = [(DoubleIntegrator(2), 0.1), (SingleIntegrator(2), 0.1), (Unicycle(), 0.05)]


def controller_on(dyn, dt, steps=20, **params):
    """A controller with some history on a blob target, and the state it reached."""
    basis = CosineBasis([0.0, 0.0], [1.0, 1.0], 8)
    ctrl = ErgodicSAC(dyn, basis, dt, **params)
    ctrl.set_target(blob_target(basis, [0.6, 0.4], 0.15))
    x = dyn.initial_state([0.3, 0.5])
    ctrl.reset(x)
    for _ in range(steps):
        x = dyn.step(x, ctrl.control(x), dt)
    return ctrl, x


def inserted(controls, step, action, duration, dt):
    """``controls`` with ``action`` applied for ``duration <= dt`` inside ``step``."""
    out = controls.copy()
    out[step] += (duration / dt) * (action - controls[step])
    return out


@pytest.mark.parametrize(("dyn", "dt"), EXACT_MODELS, ids=["di2", "si2", "unicycle"])
def test_mode_insertion_gradient_matches_finite_differences_of_the_cost(dyn, dt):
    ctrl, x = controller_on(dyn, dt)
    rng = np.random.default_rng(3)
    controls = rng.uniform(-0.5, 0.5, (ctrl.horizon_steps, dyn.n_control)) * dyn.u_max
    actions = rng.uniform(-1, 1, controls.shape) * dyn.u_max
    states = dyn.rollout(x, controls, dt)
    slope = ctrl.mode_insertion_gradient(states, controls, actions)
    eps = 1e-6 * dt
    fd = [(ctrl.trajectory_cost(dyn.rollout(x, inserted(controls, j, actions[j], eps, dt), dt))
           - ctrl.trajectory_cost(dyn.rollout(x, inserted(controls, j, actions[j], -eps, dt),
                                              dt))) / (2 * eps)
          for j in range(ctrl.horizon_steps)]
    np.testing.assert_allclose(slope, fd, rtol=1e-5, atol=1e-8 * np.abs(fd).max())
    assert np.abs(fd).max() > 1e-3  # the cost really depends on the insertion


@pytest.mark.parametrize("backend", ["numpy", "auto"])
@pytest.mark.parametrize("window", [None, (0.2, 0.5)])
def test_tau_minimizes_the_mode_insertion_gradient_of_u_star(backend, window):
    dyn, dt = DoubleIntegrator(2), 0.1
    ctrl, x = controller_on(dyn, dt, tau_window=window, insertions=1, backend=backend)
    t0 = ctrl.t
    u_def = np.vstack([ctrl.plan[1:], dyn.nominal_control])
    ctrl.control(x)  # records x, as the planner does before it plans
    states = dyn.rollout(x, u_def, dt)
    u_star = ctrl.optimal_controls(states, u_def)
    # dJ/dlambda of u_* at each step by finite differences of the cost: tau is their argmin.
    eps = 1e-6 * dt
    fd = np.array([(ctrl.trajectory_cost(dyn.rollout(x, inserted(u_def, j, u_star[j], eps, dt),
                                                     dt))
                    - ctrl.trajectory_cost(states)) / eps for j in range(ctrl.horizon_steps)])
    lo, hi = (0, ctrl.horizon_steps) if window is None else (2, 5)
    best = lo + int(np.argmin(fd[lo:hi]))
    [insertion] = ctrl.last_insertions
    assert insertion["tau"] == pytest.approx(t0 + (best + 0.5) * dt)
    np.testing.assert_allclose(insertion["action"], np.clip(u_star[best], -1, 1), atol=1e-12)
    assert insertion["duration"] > 0 and fd[best] < 0
    assert ctrl.trajectory_cost(ctrl.predicted_states) < ctrl.trajectory_cost(states)


def test_each_insertion_pass_lowers_the_predicted_cost():
    dyn, dt = DoubleIntegrator(2), 0.1
    one, x = controller_on(dyn, dt, insertions=1)
    two, _ = controller_on(dyn, dt, insertions=1)
    two.insertions = 2
    one.control(x)
    two.control(x)
    assert len(two.last_insertions) == 2
    first, again = two.last_insertions[0], one.last_insertions[0]
    assert first["tau"] == again["tau"] and first["duration"] == again["duration"]
    np.testing.assert_allclose(first["action"], again["action"], atol=1e-12)
    assert two.trajectory_cost(two.predicted_states) < one.trajectory_cost(one.predicted_states)


# --- the compiled step ----------------------------------------------------------------------
needs_numba = pytest.mark.skipif(not sac_module.HAVE_NUMBA,
                                 reason="the compiled step needs the extra 'fast' (numba)")
LOCKSTEP_CASES = [(DoubleIntegrator(2), [1.0, 1.0], 0.1, {}),
                  (DoubleIntegrator(3), [1.0, 1.0, 1.0], 0.1, {"window": 5.0}),
                  (SingleIntegrator(2), [1.2, 0.8], 0.05, {"cost_scaling": "normalized"}),
                  (Unicycle(), [1.0, 1.0], 0.05, {"tau_window": (0.1, 0.4)})]


@needs_numba
@pytest.mark.parametrize(("dyn", "upper", "dt", "params"), LOCKSTEP_CASES,
                         ids=["di2", "di3", "si2", "unicycle"])
def test_the_compiled_step_plans_what_numpy_plans(dyn, upper, dt, params):
    basis = CosineBasis(np.zeros(len(upper)), upper, 6 if len(upper) == 3 else 10)
    target = blob_target(basis, 0.6 * basis.upper, 0.15)
    ref, fast = (ErgodicSAC(dyn, basis, dt, backend=b, **params) for b in ("numpy", "numba"))
    assert (ref.backend, fast.backend) == ("numpy", "numba")
    x = dyn.initial_state(0.3 * basis.upper)
    for ctrl in (ref, fast):
        ctrl.set_target(target)
        ctrl.reset(x)
    for _ in range(150):  # both see the numpy run's states
        u = ref.control(x)
        fast.control(x)
        np.testing.assert_allclose(fast.plan, ref.plan, rtol=0, atol=1e-10)
        np.testing.assert_allclose(fast.predicted_states, ref.predicted_states, rtol=0,
                                   atol=1e-10)
        assert [i["tau"] for i in fast.last_insertions] == [i["tau"] for i in
                                                             ref.last_insertions]
        x = dyn.confine(dyn.step(x, u, dt), basis.lower, basis.upper)
    assert fast.metric == pytest.approx(ref.metric, rel=1e-10)


def test_backend_is_validated_and_generic_models_use_numpy():
    basis = CosineBasis([0, 0], [1, 1], 5)
    with pytest.raises(ValueError, match="^backend:"):
        ErgodicSAC(DoubleIntegrator(2), basis, 0.1, backend="gpu")
    assert ErgodicSAC(DampedPoint(), basis, 0.1).backend == "numpy"
    assert ErgodicSAC(DoubleIntegrator(2), basis, 0.1, backend="numpy").backend == "numpy"
    if sac_module.HAVE_NUMBA:
        with pytest.raises(ValueError, match="^backend: no compiled step"):
            ErgodicSAC(DampedPoint(), basis, 0.1, backend="numba")
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="^insertions:"):
            ErgodicSAC(DoubleIntegrator(2), basis, 0.1, insertions=bad)
