"""Single and double integrators in 2-D and 3-D (paper Sec. VII).

Single integrator: state ``x = p`` (shape ``(d,)``), input the velocity,
``x_dot = u``.  Double integrator: state ``x = [p, v]`` (shape ``(2d,)``),
input the acceleration, ``x_dot = [v, u]`` (the paper's simulation model).

Both are linear and time invariant with a nilpotent state matrix, so for an
input held constant over ``dt`` the exact step is a polynomial in ``dt``:

    single:  p' = p + dt u
    double:  p' = p + dt v + dt^2/2 u,   v' = v + dt u,

which is also what RK4 returns (RK4 is exact for these systems).  Rollouts
and the discrete adjoint are cumulative sums, computed without a Python
loop.  Both are linear, ``x' = A_d x + B_d u``: :meth:`discrete_linear`
gives the two matrices (used by the compiled controller step).

Recommended import::

    from ergoloc.dynamics import DoubleIntegrator, SingleIntegrator
"""

from __future__ import annotations

import numpy as np

from ergoloc.dynamics.base import ControlAffine, as_bound

_AXES = ("x", "y", "z")


def _check_dim(dim) -> int:
    if dim not in (2, 3):
        raise ValueError(f"dim: must be 2 or 3, got {dim}")
    return int(dim)


def _reverse_cumsum(a: np.ndarray) -> np.ndarray:
    return np.add.accumulate(a[::-1], axis=0)[::-1]


class SingleIntegrator(ControlAffine):
    """Velocity-controlled point ``x_dot = u`` in ``dim`` dimensions.

    Parameters
    ----------
    dim : {2, 3}
        Number of coordinates.
    u_max : float or array_like, shape (dim,)
        Speed bound per axis, in length units per second.
    """

    def __init__(self, dim: int = 2, u_max=1.0):
        self.n_state = _check_dim(dim)
        self.n_control = self.n_state
        self.explore_index = np.arange(self.n_state)
        self.u_max = as_bound(u_max, self.n_control)
        self.state_names = _AXES[: self.n_state]
        self._h = np.eye(self.n_state)

    def drift(self, x):
        return np.zeros(self.n_state)

    def control_matrix(self, x):
        return self._h

    def dfdx(self, x, u):
        return np.zeros((self.n_state, self.n_state))

    def control_gradient(self, states, costates):
        return costates.copy()

    def step_control_gradient(self, states, controls, costates, dt):
        return costates.copy()

    def discrete_linear(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A_d, B_d)`` of the exact step ``x' = A_d x + B_d u``: ``(I, dt I)``."""
        eye = np.eye(self.n_state)
        return eye, dt * eye

    def compiled_form(self, dt):
        return ("linear", *self.discrete_linear(dt))

    def step(self, x, u, dt):
        return x + dt * u

    def step_jacobian(self, x, u, dt):
        return np.eye(self.n_state)

    def rollout(self, x0, controls, dt):
        return self.rollout_batch(x0, controls[None], dt)[0]

    def rollout_batch(self, x0, controls, dt):
        states = np.empty((*controls.shape[:-2], controls.shape[-2] + 1, self.n_state))
        states[..., 0, :] = x0
        np.add.accumulate(controls, axis=-2, out=states[..., 1:, :])
        states[..., 1:, :] *= dt
        states[..., 1:, :] += x0
        return states

    def costate(self, states, controls, dt, forcing):
        return _reverse_cumsum(forcing)


class DoubleIntegrator(ControlAffine):
    """Acceleration-controlled point ``x_dot = [v, u]`` in ``dim`` dimensions.

    Parameters
    ----------
    dim : {2, 3}
        Number of position coordinates; the state has ``2 dim`` entries
        ``[p, v]``.
    u_max : float or array_like, shape (dim,)
        Acceleration bound per axis, in length units per second squared.
    """

    def __init__(self, dim: int = 2, u_max=1.0):
        d = _check_dim(dim)
        self.n_state = 2 * d
        self.n_control = d
        self.explore_index = np.arange(d)
        self.u_max = as_bound(u_max, d)
        self.state_names = _AXES[:d] + tuple(f"v{a}" for a in _AXES[:d])
        self._d = d
        self._h = np.vstack([np.zeros((d, d)), np.eye(d)])
        self._a = np.block([[np.zeros((d, d)), np.eye(d)], [np.zeros((d, d)), np.zeros((d, d))]])

    def drift(self, x):
        return np.concatenate([x[self._d:], np.zeros(self._d)])

    def control_matrix(self, x):
        return self._h

    def dfdx(self, x, u):
        return self._a

    def control_gradient(self, states, costates):
        return costates[:, self._d:].copy()

    def step_control_gradient(self, states, controls, costates, dt):
        # dPhi/du = [dt^2/2 I; dt I]: the velocity costate plus half a step of the position's.
        d = self._d
        return costates[:, d:] + (0.5 * dt) * costates[:, :d]

    def step(self, x, u, dt):
        d = self._d
        out = np.empty(self.n_state)
        out[:d] = x[:d] + dt * x[d:] + (0.5 * dt * dt) * u
        out[d:] = x[d:] + dt * u
        return out

    def step_jacobian(self, x, u, dt):
        return np.eye(self.n_state) + dt * self._a

    def discrete_linear(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(A_d, B_d)`` of the exact step ``x' = A_d x + B_d u``:
        ``([[I, dt I], [0, I]], [dt^2/2 I; dt I])``."""
        eye = np.eye(self._d)
        return self.step_jacobian(None, None, dt), np.vstack([0.5 * dt * dt * eye, dt * eye])

    def compiled_form(self, dt):
        return ("linear", *self.discrete_linear(dt))

    def rollout(self, x0, controls, dt):
        return self.rollout_batch(x0, controls[None], dt)[0]

    def rollout_batch(self, x0, controls, dt):
        # v_{j+1} = v_j + dt u_j and p_{j+1} = p_j + dt (v_j + v_{j+1}) / 2 (exact).
        d = self._d
        states = np.empty((*controls.shape[:-2], controls.shape[-2] + 1, self.n_state))
        states[..., 0, :] = x0
        vel = states[..., 1:, d:]
        np.add.accumulate(controls, axis=-2, out=vel)
        vel *= dt
        vel += x0[d:]
        pos = states[..., 1:, :d]
        np.add(states[..., :-1, d:], vel, out=pos)
        np.add.accumulate(pos, axis=-2, out=pos)
        pos *= 0.5 * dt
        pos += x0[:d]
        return states

    def costate(self, states, controls, dt, forcing):
        # dPhi/dx^T = [[I, 0], [dt I, I]]: rho_p accumulates a_p, rho_v accumulates
        # a_v + dt rho_p(next).
        d = self._d
        rho = np.empty_like(forcing)
        rho[:, :d] = _reverse_cumsum(forcing[:, :d])
        vel_forcing = forcing[:, d:].copy()
        vel_forcing[:-1] += dt * rho[1:, :d]
        rho[:, d:] = _reverse_cumsum(vel_forcing)
        return rho

    def confine(self, x, lower, upper):
        d = self._d
        out = np.array(x, dtype=float)
        pos, vel = out[:d], out[d:]
        low = pos <= lower
        high = pos >= upper
        np.clip(pos, lower, upper, out=pos)
        vel[(low & (vel < 0)) | (high & (vel > 0))] = 0.0
        return out
