"""Kinematic unicycle / differential-drive robot (paper Sec. VIII).

State ``x = (p_x, p_y, heading)``, input ``u = (speed, turn rate)``:

    x_dot = [cos(heading) u_1, sin(heading) u_1, u_2],

so ``g(x) = 0`` and ``h(x) = [[cos, 0], [sin, 0], [0, 1]]``.  A differential
drive with wheel speeds ``w_l, w_r`` and track ``b`` maps to it by
``u_1 = (w_l + w_r)/2``, ``u_2 = (w_r - w_l)/b``.  The explored coordinates
are the position ``(p_x, p_y)``; the heading is free.  Steps use RK4.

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

    # f and dfdx broadcast over leading axes of x (..., 3) and u (..., 2), so that
    # rollouts and step Jacobians run vectorized over batches.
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

    def step_jacobians(self, states, controls, dt):
        return self.step_jacobian(states, controls, dt)

    def rollout(self, x0, controls, dt):
        return self.rollout_batch(x0, controls[None], dt)[0]

    def rollout_batch(self, x0, controls, dt):
        states = np.empty((controls.shape[0], controls.shape[1] + 1, 3))
        states[:, 0] = x0
        for j in range(controls.shape[1]):
            states[:, j + 1] = self.step(states[:, j], controls[:, j], dt)
        return states

    def control_gradient(self, states, costates):
        heading = states[:, 2]
        along = np.cos(heading) * costates[:, 0] + np.sin(heading) * costates[:, 1]
        return np.stack([along, costates[:, 2]], axis=1)
