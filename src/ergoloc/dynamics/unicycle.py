"""Kinematic unicycle / differential-drive robot (paper Sec. VIII).

State ``x = (p_x, p_y, heading)``, input ``u = (speed, turn rate)``:

    x_dot = [cos(heading) u_1, sin(heading) u_1, u_2],

so ``g(x) = 0`` and ``h(x) = [[cos, 0], [sin, 0], [0, 1]]``.  A differential
drive with wheel speeds ``w_l, w_r`` and track ``b`` maps to it by
``u_1 = (w_l + w_r)/2``, ``u_2 = (w_r - w_l)/b``.  The explored coordinates
are the position ``(p_x, p_y)``; the heading is free.  Steps use RK4.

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
        Bounds on speed (length units per second) and turn rate (rad/s).
    """

    def __init__(self, u_max=1.0):
        self.n_state = 3
        self.n_control = 2
        self.explore_index = np.arange(2)
        self.u_max = as_bound(u_max, 2)
        self.state_names = ("x", "y", "heading")

    def drift(self, x):
        return np.zeros(3)

    def control_matrix(self, x):
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])

    def dfdx(self, x, u):
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.array([[0.0, 0.0, -s * u[0]], [0.0, 0.0, c * u[0]], [0.0, 0.0, 0.0]])

    def f(self, x, u):
        return np.array([np.cos(x[2]) * u[0], np.sin(x[2]) * u[0], u[1]])

    def control_gradient(self, states, costates):
        heading = states[:, 2]
        along = np.cos(heading) * costates[:, 0] + np.sin(heading) * costates[:, 1]
        return np.stack([along, costates[:, 2]], axis=1)
