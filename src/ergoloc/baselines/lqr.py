"""Discrete-time LQR set-point tracking for the double integrator (paper Sec. VII-C).

The EER baseline of the paper steers the double integrator
``x = [p, v]``, ``x_dot = [v, u]`` to its chosen point with an LQR
controller.  Over one control period ``dt`` with the input held constant
(zero-order hold) the exact discretisation is

    x_{k+1} = A x_k + B u_k,
    A = [[I, dt I], [0, I]],   B = [[dt^2 / 2 I], [dt I]].

The infinite-horizon gain minimises ``sum_k e_k^T Q e_k + u_k^T R u_k`` with
``e_k = x_k - [p*, 0]``: ``P`` solves the discrete algebraic Riccati equation
(``scipy.linalg.solve_discrete_are``)

    P = A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q,
    K = (R + B^T P B)^{-1} B^T P A,

and the control is ``u = sat(-K e)``.  ``sat`` is the actuator limit
``|u_i| <= u_max[i]``, applied componentwise: the robot cannot accelerate
harder, so the commanded input is what the actuator delivers.  With the
default weights (block-diagonal, so the axes decouple) the saturated loop is
globally asymptotically stable for every axis.

Default weights ``Q = diag(I, 0.1 I)``, ``R = 0.01 I`` (``diag(1, 1, 0.1,
0.1)`` and ``0.01 I`` in 2-D): a 1.2 move from rest takes about 2 s with
little overshoot at ``u_max = 1``.

Recommended import::

    from ergoloc.baselines.lqr import LQRTracker, double_integrator_zoh
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_discrete_are

from ergoloc.validation import check_array, check_integer, check_positive

DEFAULT_POSITION_WEIGHT = 1.0
DEFAULT_VELOCITY_WEIGHT = 0.1
DEFAULT_CONTROL_WEIGHT = 0.01


def double_integrator_zoh(dt: float, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of the ``dim``-D double integrator.

    Returns
    -------
    A : ndarray, shape (2 dim, 2 dim)
    B : ndarray, shape (2 dim, dim)
    """
    dt = check_positive("dt", dt)
    eye = np.eye(dim)
    zero = np.zeros((dim, dim))
    a = np.block([[eye, dt * eye], [zero, eye]])
    b = np.vstack([0.5 * dt**2 * eye, dt * eye])
    return a, b


def _check_weight(mat, size: int, name: str, definite: bool) -> np.ndarray:
    arr = np.asarray(mat, dtype=float)
    if arr.shape != (size, size) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be a finite ({size}, {size}) matrix, got shape {arr.shape}")
    if not np.allclose(arr, arr.T):
        raise ValueError(f"{name}: must be symmetric")
    low = float(np.linalg.eigvalsh(arr).min())
    if (definite and low <= 0) or (not definite and low < -1e-12):
        kind = "positive definite" if definite else "positive semi-definite"
        raise ValueError(f"{name}: must be {kind}, smallest eigenvalue {low:.3g}")
    return arr


def _check_limit(u_max, dim: int) -> np.ndarray:
    if u_max is None:
        return np.full(dim, np.inf)
    arr = np.broadcast_to(np.asarray(u_max, dtype=float), (dim,)).copy()
    for i, bound in enumerate(arr):
        check_positive(f"u_max[{i}]", float(bound), allow_inf=True)
    return arr


class LQRTracker:
    """Infinite-horizon discrete LQR that drives a double integrator to a point.

    Parameters
    ----------
    dt : float
        Control period in seconds (input held over each period).
    Q : array_like, shape (2 dim, 2 dim), optional
        State-error weight, symmetric positive semi-definite; default
        ``diag(1 I, 0.1 I)``.
    R : array_like, shape (dim, dim), optional
        Control weight, symmetric positive definite; default ``0.01 I``.
    dim : int
        Number of position coordinates ``v``.
    u_max : float or array_like, shape (dim,), optional
        Actuator limit per axis (acceleration units); ``None`` means
        unsaturated.

    Attributes
    ----------
    A, B : ndarray
        ZOH discretisation, shapes ``(2 dim, 2 dim)`` and ``(2 dim, dim)``.
    P : ndarray, shape (2 dim, 2 dim)
        Solution of the discrete algebraic Riccati equation.
    K : ndarray, shape (dim, 2 dim)
        Feedback gain, ``u = -K (x - [p*, 0])`` before saturation.
    """

    def __init__(self, dt: float, Q=None, R=None, dim: int = 2, u_max=None):
        dim = check_integer("dim", dim, 1)
        self.dt = check_positive("dt", dt)
        self.dim = dim
        if Q is None:
            Q = np.diag(np.r_[np.full(dim, DEFAULT_POSITION_WEIGHT),
                              np.full(dim, DEFAULT_VELOCITY_WEIGHT)])
        if R is None:
            R = DEFAULT_CONTROL_WEIGHT * np.eye(dim)
        self.Q = _check_weight(Q, 2 * dim, "Q", definite=False)
        self.R = _check_weight(R, dim, "R", definite=True)
        self.u_max = _check_limit(u_max, dim)
        self.A, self.B = double_integrator_zoh(self.dt, dim)
        self.P = solve_discrete_are(self.A, self.B, self.Q, self.R)
        gram = self.R + self.B.T @ self.P @ self.B
        self.K = np.linalg.solve(gram, self.B.T @ self.P @ self.A)

    @property
    def closed_loop(self) -> np.ndarray:
        """Unsaturated closed-loop matrix ``A - B K``, shape ``(2 dim, 2 dim)``."""
        return self.A - self.B @ self.K

    def control(self, x, target_position) -> np.ndarray:
        """Saturated LQR control towards ``target_position`` at rest.

        Parameters
        ----------
        x : array_like, shape (2 dim,)
            Current state ``[p, v]``.
        target_position : array_like, shape (dim,)
            Set point ``p*`` (target velocity is zero).

        Returns
        -------
        u : ndarray, shape (dim,)
            Acceleration for the next ``dt``, ``|u_i| <= u_max[i]``.
        """
        x = check_array("x", x, (2 * self.dim,))
        target = check_array("target_position", target_position, (self.dim,))
        error = x - np.concatenate([target, np.zeros(self.dim)])
        return np.clip(-self.K @ error, -self.u_max, self.u_max)
