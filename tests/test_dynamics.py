import numpy as np
import pytest

from ergoloc.dynamics import (
    ControlAffine,
    DoubleIntegrator,
    SingleIntegrator,
    Unicycle,
    make_dynamics,
)

MODELS = [SingleIntegrator(2), SingleIntegrator(3), DoubleIntegrator(2), DoubleIntegrator(3),
          Unicycle()]
IDS = ["si2", "si3", "di2", "di3", "unicycle"]


def random_state_control(model, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, model.n_state), rng.uniform(-1, 1, model.n_control)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_f_is_control_affine(model):
    x, u = random_state_control(model)
    np.testing.assert_allclose(model.f(x, u), model.drift(x) + model.control_matrix(x) @ u,
                               atol=1e-15)
    assert model.control_matrix(x).shape == (model.n_state, model.n_control)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_dfdx_matches_finite_differences(model):
    x, u = random_state_control(model, 1)
    eps = 1e-6
    fd = np.column_stack([(model.f(x + eps * e, u) - model.f(x - eps * e, u)) / (2 * eps)
                          for e in np.eye(model.n_state)])
    np.testing.assert_allclose(model.dfdx(x, u), fd, atol=1e-8)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_step_jacobian_matches_finite_differences(model):
    x, u = random_state_control(model, 2)
    dt, eps = 0.1, 1e-6
    fd = np.column_stack([(model.step(x + eps * e, u, dt) - model.step(x - eps * e, u, dt))
                          / (2 * eps) for e in np.eye(model.n_state)])
    np.testing.assert_allclose(model.step_jacobian(x, u, dt), fd, atol=1e-8)


@pytest.mark.parametrize("dim", [2, 3])
def test_rk4_equals_the_exact_double_integrator_step(dim):
    model = DoubleIntegrator(dim)
    x, u = random_state_control(model, 3)
    dt = 0.37
    rk4 = ControlAffine.step(model, x, u, dt)
    exact = np.concatenate([x[:dim] + dt * x[dim:] + 0.5 * dt**2 * u, x[dim:] + dt * u])
    np.testing.assert_allclose(model.step(x, u, dt), exact, atol=1e-15)
    np.testing.assert_allclose(rk4, exact, atol=1e-14)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_rollouts_equal_repeated_steps(model):
    rng = np.random.default_rng(4)
    x0 = rng.uniform(-1, 1, model.n_state)
    controls = rng.uniform(-1, 1, (3, 6, model.n_control))
    batch = model.rollout_batch(x0, controls, 0.05)
    assert batch.shape == (3, 7, model.n_state)
    for b in range(3):
        states = [x0]
        for u in controls[b]:
            states.append(model.step(states[-1], u, 0.05))
        np.testing.assert_allclose(batch[b], states, atol=1e-14)
        np.testing.assert_allclose(model.rollout(x0, controls[b], 0.05), states, atol=1e-14)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_costate_is_the_gradient_of_a_trajectory_cost(model):
    rng = np.random.default_rng(5)
    x0 = rng.uniform(-1, 1, model.n_state)
    controls = rng.uniform(-1, 1, (5, model.n_control))
    target = rng.uniform(-1, 1, model.n_state)
    dt = 0.1

    def cost(x):
        states = model.rollout(x, controls, dt)
        return 0.5 * np.sum((states[1:] - target) ** 2)

    states = model.rollout(x0, controls, dt)
    forcing = np.zeros_like(states)
    forcing[1:] = states[1:] - target
    rho = model.costate(states, controls, dt, forcing)
    eps = 1e-6
    fd = [(cost(x0 + eps * e) - cost(x0 - eps * e)) / (2 * eps) for e in np.eye(model.n_state)]
    np.testing.assert_allclose(rho[0], fd, atol=1e-7)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
def test_control_gradient_is_h_transpose_rho(model):
    rng = np.random.default_rng(6)
    states = rng.uniform(-1, 1, (4, model.n_state))
    rho = rng.normal(size=(4, model.n_state))
    expected = np.stack([model.control_matrix(x).T @ r for x, r in zip(states, rho,
                                                                        strict=True)])
    np.testing.assert_allclose(model.control_gradient(states, rho), expected, atol=1e-15)


@pytest.mark.parametrize("model", MODELS, ids=IDS)
@pytest.mark.parametrize("turn", [1.3, 1e-5, 0.0])
def test_step_control_gradient_is_the_derivative_of_the_step(model, turn):
    x, u = random_state_control(model, 7)
    if isinstance(model, Unicycle):
        u[1] = turn  # straight drives and near-straight arcs take the series branch
    rho = np.random.default_rng(8).normal(size=model.n_state)
    dt, eps = 0.1, 1e-6
    fd = [(model.step(x, u + eps * e, dt) - model.step(x, u - eps * e, dt)) @ rho / (2 * eps)
          for e in np.eye(model.n_control)]
    rate = model.step_control_gradient(x[None], u[None], rho[None], dt)[0]
    np.testing.assert_allclose(dt * rate, fd, atol=1e-9)


def test_unicycle_steps_are_the_exact_arc():
    model = Unicycle()
    x, u, dt = np.array([0.2, 0.4, 0.7]), np.array([0.8, 2.5]), 0.1
    fine = x.copy()
    for _ in range(1000):  # RK4 at a thousandth of the step converges to the arc
        fine = ControlAffine.step(model, fine, u, dt / 1000)
    np.testing.assert_allclose(model.step(x, u, dt), fine, atol=1e-13)
    straight = model.step(x, np.array([0.8, 0.0]), dt)
    np.testing.assert_allclose(straight, x + [0.08 * np.cos(0.7), 0.08 * np.sin(0.7), 0.0],
                               atol=1e-16)


@pytest.mark.parametrize("model", MODELS[:4], ids=IDS[:4])
def test_integrators_are_linear_steps(model):
    x, u = random_state_control(model, 9)
    kind, a_mat, b_mat = model.compiled_form(0.1)
    assert kind == "linear"
    np.testing.assert_allclose(a_mat @ x + b_mat @ u, model.step(x, u, 0.1), atol=1e-15)
    assert Unicycle().compiled_form(0.1)[0] == "unicycle"


def test_walls_clamp_and_stop_only_outward_motion():
    model = DoubleIntegrator(2)
    x = model.confine(np.array([1.2, 0.5, 0.3, -0.4]), np.zeros(2), np.ones(2))
    np.testing.assert_allclose(x, [1.0, 0.5, 0.0, -0.4])
    x = model.confine(np.array([0.0, -0.1, -0.3, 0.2]), np.zeros(2), np.ones(2))
    np.testing.assert_allclose(x, [0.0, 0.0, 0.0, 0.2])
    inside = np.array([0.5, 0.5, 0.3, -0.4])
    np.testing.assert_array_equal(model.confine(inside, np.zeros(2), np.ones(2)), inside)
    uni = Unicycle().confine(np.array([-0.2, 0.5, 2.0]), np.zeros(2), np.ones(2))
    np.testing.assert_allclose(uni, [0.0, 0.5, 2.0])


def test_states_names_and_nominal_controls():
    di = make_dynamics("double_integrator", 3, 2.0)
    np.testing.assert_array_equal(di.initial_state([0.1, 0.2, 0.3]), [0.1, 0.2, 0.3, 0, 0, 0])
    assert di.state_names == ("x", "y", "z", "vx", "vy", "vz")
    np.testing.assert_array_equal(di.u_max, [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(di.nominal_control, np.zeros(3))
    uni = make_dynamics("unicycle", 2)
    np.testing.assert_array_equal(uni.u_max, [1.0, 3.0])
    np.testing.assert_allclose(uni.nominal_control, [0.3, 0.0])
    assert make_dynamics("single_integrator", 2, 0.5).explore_index.tolist() == [0, 1]


@pytest.mark.parametrize(("args", "field"), [
    (("car", 2), "dynamics"), (("unicycle", 3), "dim"), (("double_integrator", 4), "dim"),
    (("single_integrator", 2, -1.0), "u_max"), (("double_integrator", 2, [1.0, 2.0, 3.0]),
                                                "u_max"),
])
def test_bad_dynamics_arguments(args, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        make_dynamics(*args)


def test_initial_state_checks_the_position_length():
    with pytest.raises(ValueError, match="^position:"):
        DoubleIntegrator(2).initial_state([0.1, 0.2, 0.3])
