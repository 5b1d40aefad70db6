"""Kinematic unicycle / differential-drive robot (paper Sec. VIII).

State ``x = (p_x, p_y, heading)``, input ``u = (speed, turn rate)``:

    x_dot = [cos(heading) u_1, sin(heading) u_1, u_2],

so ``g(x) = 0`` and ``h(x) = [[cos, 0], [sin, 0], [0, 1]]``.  A differential
drive with wheel speeds ``w_l, w_r`` and track ``b`` maps to it by
``u_1 = (w_l + w_r)/2``, ``u_2 = (w_r - w_l)/b``.  The explored coordinates
are the position ``(p_x, p_y)``; the heading is free.

Exact steps.  With ``(v, w)`` held for ``dt`` the robot drives an arc, and
the step is integrated in closed form (no RK4):

    heading' = heading + w dt,
    p'       = p + v dt sinc(w dt / 2) [cos m, sin m],   m = heading + w dt / 2,

with ``sinc(z) = sin(z) / z`` (1 at 0, so a straight drive needs no special
case).  The heading of step ``j`` is a cumulative sum of the turn
increments and the position a cumulative sum of the chords, so rollouts,
their Jacobians and the discrete adjoint are vectorized over the horizon and
over batches of plans without a Python loop.

At zero speed the heading has no first-order effect on the path, so a
gradient-based planner cannot learn to turn; the model's nominal control is
therefore a slow forward creep ``(nominal_speed, 0)``.  The turn-rate bound
must allow turns well inside the search box (turn radius
``speed / turn rate``).

Recommended import::

    from ergoloc.dynamics import Unicycle
"""

from __future__ import annotations

import numpy as np

from ergoloc.dynamics.base import ControlAffine, as_bound

# Below this |z| the derivative of sinc is taken from its series (the quotient cancels).
_SERIES_BELOW = 1e-3


def _sinc(z: np.ndarray) -> np.ndarray:
    """``sin(z) / z`` (1 at 0)."""
    return np.sinc(z / np.pi)


def _dsinc(z: np.ndarray) -> np.ndarray:
    """``d sinc / dz = (cos z - sinc z) / z``; ``-z/3 + z^3/30`` near 0."""
    small = np.abs(z) < _SERIES_BELOW
    safe = np.where(small, 1.0, z)
    return np.where(small, z * (z * z / 30.0 - 1.0 / 3.0), (np.cos(safe) - _sinc(safe)) / safe)


def _reverse_cumsum(a: np.ndarray) -> np.ndarray:
    return np.add.accumulate(a[::-1], axis=0)[::-1]


class Unicycle(ControlAffine):
    """Planar unicycle with speed and turn-rate inputs.

    Parameters
    ----------
    u_max : float or array_like, shape (2,)
        Bounds on speed (length units per second) and turn rate (rad/s); a
        single number bounds both.  Default ``(1, 3)``.
    nominal_fraction : float
        Nominal forward speed as a fraction of the speed bound, in [0, 1].
        Default 0.3.
    """

    def __init__(self, u_max=(1.0, 3.0), nominal_fraction: float = 0.3):
        self.n_state = 3
        self.n_control = 2
        self.explore_index = np.arange(2)
        self.u_max = as_bound(u_max, 2)
        self.state_names = ("x", "y", "heading")
        if not 0 <= nominal_fraction <= 1:
            raise ValueError(f"nominal_fraction: must be in [0, 1], got {nominal_fraction}")
        self._nominal = np.array([nominal_fraction * self.u_max[0], 0.0])

    @property
    def nominal_control(self):
        return self._nominal.copy()

    def drift(self, x):
        return np.zeros(3)

    def control_matrix(self, x):
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])

    # f and dfdx broadcast over leading axes of x (..., 3) and u (..., 2).
    def f(self, x, u):
        out = np.empty(np.broadcast_shapes(x.shape[:-1], u.shape[:-1]) + (3,))
        out[..., 0] = np.cos(x[..., 2]) * u[..., 0]
        out[..., 1] = np.sin(x[..., 2]) * u[..., 0]
        out[..., 2] = u[..., 1]
        return out

    def dfdx(self, x, u):
        out = np.zeros(np.broadcast_shapes(x.shape[:-1], u.shape[:-1]) + (3, 3))
        out[..., 0, 2] = -np.sin(x[..., 2]) * u[..., 0]
        out[..., 1, 2] = np.cos(x[..., 2]) * u[..., 0]
        return out

    # --- exact discrete maps ----------------------------------------------------------------
    @staticmethod
    def _chord(heading, u, dt):
        """Mid-arc heading ``m``, ``sinc(w dt/2)`` and the chord ``v dt sinc``, shapes ``(...)``."""
        half = 0.5 * dt * u[..., 1]
        s = _sinc(half)
        return heading + half, s, dt * u[..., 0] * s

    def step(self, x, u, dt):
        """Exact step of the arc (module docstring); ``x (..., 3)``, ``u (..., 2)``."""
        mid, _, chord = self._chord(x[..., 2], u, dt)
        out = np.empty(np.broadcast_shapes(x.shape, u.shape[:-1] + (3,)))
        out[..., 0] = x[..., 0] + chord * np.cos(mid)
        out[..., 1] = x[..., 1] + chord * np.sin(mid)
        out[..., 2] = x[..., 2] + dt * u[..., 1]
        return out

    def step_jacobian(self, x, u, dt):
        """``dPhi/dx``: the identity plus the heading column ``chord (-sin m, cos m, 0)``."""
        mid, _, chord = self._chord(x[..., 2], u, dt)
        out = np.zeros(np.broadcast_shapes(x.shape[:-1], u.shape[:-1]) + (3, 3))
        out[..., 0, 0] = out[..., 1, 1] = out[..., 2, 2] = 1.0
        out[..., 0, 2] = -chord * np.sin(mid)
        out[..., 1, 2] = chord * np.cos(mid)
        return out

    def compiled_form(self, dt):
        return ("unicycle", np.zeros((3, 3)), np.zeros((3, 2)))

    def step_jacobians(self, states, controls, dt):
        return self.step_jacobian(states, controls, dt)

    def rollout(self, x0, controls, dt):
        return self.rollout_batch(x0, controls[None], dt)[0]

    def rollout_batch(self, x0, controls, dt):
        # The headings, then the positions, are running sums started at x0 (the same
        # additions in the same order as repeated calls of step).
        n_steps = controls.shape[-2]
        states = np.empty((*controls.shape[:-2], n_steps + 1, 3))
        states[..., 0, :] = x0
        states[..., 1:, 2] = dt * controls[..., 1]
        np.add.accumulate(states[..., 2], axis=-1, out=states[..., 2])
        mid, _, chord = self._chord(states[..., :-1, 2], controls, dt)
        states[..., 1:, 0] = chord * np.cos(mid)
        states[..., 1:, 1] = chord * np.sin(mid)
        np.add.accumulate(states[..., :2], axis=-2, out=states[..., :2])
        return states

    def costate(self, states, controls, dt, forcing):
        # rho_p accumulates a_p; rho_heading accumulates a_heading + (dp'/dheading) . rho_p'.
        mid, _, chord = self._chord(states[:-1, 2], controls, dt)
        rho = np.empty_like(forcing)
        rho[:, :2] = _reverse_cumsum(forcing[:, :2])
        turn = forcing[:, 2].copy()
        turn[:-1] += chord * (np.cos(mid) * rho[1:, 1] - np.sin(mid) * rho[1:, 0])
        rho[:, 2] = _reverse_cumsum(turn)
        return rho

    def control_gradient(self, states, costates):
        heading = states[:, 2]
        along = np.cos(heading) * costates[:, 0] + np.sin(heading) * costates[:, 1]
        return np.stack([along, costates[:, 2]], axis=1)

    def step_control_gradient(self, states, controls, costates, dt):
        """Exact ``(1/dt) (dPhi/du_j)^T rho_{j+1}`` of the arc step, shape ``(N, 2)``."""
        half = 0.5 * dt * controls[:, 1]
        mid, s, _ = self._chord(states[:, 2], controls, dt)
        cos, sin = np.cos(mid), np.sin(mid)
        along = cos * costates[:, 0] + sin * costates[:, 1]
        across = cos * costates[:, 1] - sin * costates[:, 0]
        ds = 0.5 * dt * _dsinc(half)
        turn = costates[:, 2] + controls[:, 0] * (ds * along + 0.5 * s * dt * across)
        return np.stack([s * along, turn], axis=1)
