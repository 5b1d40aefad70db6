"""Control-affine robot dynamics (paper Eq. 2).

A robot with state ``x`` (shape ``(n,)``) and input ``u`` (shape ``(m,)``)
evolves as

    x_dot = f(x, u) = g(x) + h(x) u,

with drift ``g`` and control matrix ``h``.  The explored coordinates (the
sensing point in the search space, paper ``x_v``) are ``x[explore_index]``.
Inputs are bounded component-wise, ``|u_i| <= u_max[i]``.

Besides the continuous model, :class:`ControlAffine` provides the discrete
maps a receding-horizon controller needs, all for a piecewise-constant input
held over steps of length ``dt``:

- ``step`` (classical RK4 by default), ``rollout`` (a sequence of steps);
- ``step_control_gradient``: the rate ``(1/dt) dPhi/du^T rho`` at which a
  cost changes with the control of one step;
- ``step_jacobian``: the exact Jacobian ``dPhi/dx`` of the discrete step map
  ``Phi`` (for RK4 by the chain rule through the four stages);
- ``costate``: the discrete adjoint ``rho_j = a_j + dPhi/dx(x_j, u_j)^T rho_{j+1}``,
  the discrete counterpart of ``rho_dot = -a - (df/dx)^T rho`` with
  ``rho(t_i + T) = 0`` (paper Sec. IV-B);
- ``confine``: hard walls of a box (clamp the position, stop the outward
  motion), used by simulated plants.

Subclasses implement ``drift``, ``control_matrix`` and ``dfdx``, and may
override ``step``, ``step_jacobian``, ``rollout``, ``costate`` and
``step_control_gradient`` with exact, vectorized versions.

Recommended import::

    from ergoloc.dynamics import ControlAffine
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_positive_array


def as_bound(u_max, n_control: int) -> np.ndarray:
    """Validate an input bound and broadcast it to shape ``(n_control,)``.

    Parameters
    ----------
    u_max : float or array_like, shape (n_control,)
        Positive bound on each input component.
    n_control : int
        Number of inputs ``m``.

    Raises
    ------
    ValueError
        If the bound is not finite and > 0, or has the wrong length.
    """
    bound = np.asarray(u_max, dtype=float)
    if bound.ndim == 0:
        bound = np.full(n_control, float(bound))
    return check_positive_array("u_max", bound, (n_control,))


class ControlAffine:
    """Base class of control-affine dynamics ``x_dot = g(x) + h(x) u`` (Eq. 2).

    Attributes
    ----------
    n_state : int
        State dimension ``n``.
    n_control : int
        Input dimension ``m``.
    explore_index : ndarray of int, shape (v,)
        Indices of the explored coordinates in the state.
    u_max : ndarray, shape (m,)
        Component-wise input bound.
    state_names : tuple of str, length n
        Column names of the state, explored coordinates first where possible.
    """

    n_state: int
    n_control: int
    explore_index: np.ndarray
    u_max: np.ndarray
    state_names: tuple[str, ...]

    @property
    def nominal_control(self) -> np.ndarray:
        """Input used where a plan has no action yet, shape ``(m,)``; zero here."""
        return np.zeros(self.n_control)

    @property
    def dim(self) -> int:
        """Number of explored coordinates ``v``."""
        return int(self.explore_index.size)

    # --- continuous model -------------------------------------------------------------------
    def drift(self, x: np.ndarray) -> np.ndarray:
        """Free response ``g(x)``, shape ``(n,)``."""
        raise NotImplementedError

    def control_matrix(self, x: np.ndarray) -> np.ndarray:
        """Input matrix ``h(x)``, shape ``(n, m)``."""
        raise NotImplementedError

    def dfdx(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Jacobian ``df/dx`` at ``(x, u)``, shape ``(n, n)``."""
        raise NotImplementedError

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivative ``g(x) + h(x) u``, shape ``(n,)``."""
        return self.drift(x) + self.control_matrix(x) @ u

    def control_gradient(self, states: np.ndarray, costates: np.ndarray) -> np.ndarray:
        """Rows ``h(x_j)^T rho_j`` for a batch of states and costates.

        Parameters
        ----------
        states, costates : ndarray, shape (N, n)

        Returns
        -------
        ndarray, shape (N, m)
        """
        return np.stack([self.control_matrix(x).T @ r for x, r in zip(states, costates,
                                                                       strict=True)])

    def step_control_gradient(self, states: np.ndarray, controls: np.ndarray,
                              costates: np.ndarray, dt: float) -> np.ndarray:
        """Sensitivity rate ``(1/dt) (dPhi/du)(x_j, u_j)^T rho_{j+1}`` of a cost to the
        control of each step.

        The discrete counterpart of ``h(x)^T rho``: ``dt`` times a row is the
        derivative of the cost with respect to ``u_j``.  Here the first-order
        value ``h(x_j)^T rho_{j+1}`` (:meth:`control_gradient`, exact as
        ``dt -> 0``); models with a closed-form step return the exact rows.

        Parameters
        ----------
        states : ndarray, shape (N, n)
            ``x_j``, the states at the start of the steps.
        controls : ndarray, shape (N, m)
        costates : ndarray, shape (N, n)
            ``rho_{j+1}``, the costates at the ends of the steps.
        dt : float

        Returns
        -------
        ndarray, shape (N, m)
        """
        return self.control_gradient(states, costates)

    # --- discrete maps ----------------------------------------------------------------------
    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        """State after holding ``u`` for ``dt`` seconds (classical RK4), shape ``(n,)``."""
        k1 = self.f(x, u)
        k2 = self.f(x + 0.5 * dt * k1, u)
        k3 = self.f(x + 0.5 * dt * k2, u)
        k4 = self.f(x + dt * k3, u)
        return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def step_jacobian(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        """Exact Jacobian of :meth:`step` with respect to ``x``, shape ``(n, n)``.

        For RK4 the stage Jacobians are chained: ``K1 = A(x)``,
        ``K2 = A(x + dt/2 k1) (I + dt/2 K1)``, ``K3 = A(x + dt/2 k2) (I + dt/2 K2)``,
        ``K4 = A(x + dt k3) (I + dt K3)``, and ``dPhi/dx = I + dt/6 (K1 + 2K2 + 2K3 + K4)``.
        The same code serves batches ``x (..., n)``, ``u (..., m)`` for models whose
        ``f`` and ``dfdx`` broadcast over leading axes.
        """
        eye = np.eye(self.n_state)
        k1 = self.f(x, u)
        j1 = self.dfdx(x, u)
        x2 = x + 0.5 * dt * k1
        k2 = self.f(x2, u)
        j2 = self.dfdx(x2, u) @ (eye + 0.5 * dt * j1)
        x3 = x + 0.5 * dt * k2
        k3 = self.f(x3, u)
        j3 = self.dfdx(x3, u) @ (eye + 0.5 * dt * j2)
        j4 = self.dfdx(x + dt * k3, u) @ (eye + dt * j3)
        return eye + (dt / 6.0) * (j1 + 2.0 * j2 + 2.0 * j3 + j4)

    def step_jacobians(self, states: np.ndarray, controls: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`step_jacobian` along a rollout: ``states (N, n)``, ``controls (N, m)``
        give shape ``(N, n, n)``."""
        return np.stack([self.step_jacobian(x, u, dt) for x, u in zip(states, controls,
                                                                       strict=True)])

    def rollout(self, x0: np.ndarray, controls: np.ndarray, dt: float) -> np.ndarray:
        """States visited under piecewise-constant controls.

        Parameters
        ----------
        x0 : ndarray, shape (n,)
            Initial state.
        controls : ndarray, shape (N, m)
            ``controls[j]`` is held over ``[j dt, (j+1) dt)``.
        dt : float
            Step length in seconds.

        Returns
        -------
        ndarray, shape (N + 1, n)
            ``states[0] = x0`` and ``states[j+1] = step(states[j], controls[j], dt)``.
        """
        states = np.empty((controls.shape[0] + 1, self.n_state))
        states[0] = x0
        for j, u in enumerate(controls):
            states[j + 1] = self.step(states[j], u, dt)
        return states

    def rollout_batch(self, x0: np.ndarray, controls: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`rollout` of several control sequences from the same state.

        Parameters
        ----------
        x0 : ndarray, shape (n,)
        controls : ndarray, shape (B, N, m)
        dt : float

        Returns
        -------
        ndarray, shape (B, N + 1, n)
        """
        return np.stack([self.rollout(x0, u, dt) for u in controls])

    def costate(self, states: np.ndarray, controls: np.ndarray, dt: float,
                forcing: np.ndarray) -> np.ndarray:
        """Discrete adjoint of a rollout (backward pass).

        Solves ``rho_N = a_N`` and ``rho_j = a_j + dPhi/dx(x_j, u_j)^T rho_{j+1}``,
        so that ``rho_j`` is the total derivative of a cost ``sum_j c_j(x_j)``
        with respect to ``x_j`` when ``a_j = dc_j/dx_j``.  This is the discrete
        form of ``rho_dot = -a - (df/dx)^T rho``, ``rho(t_i + T) = 0``.

        Parameters
        ----------
        states : ndarray, shape (N + 1, n)
            Output of :meth:`rollout`.
        controls : ndarray, shape (N, m)
        dt : float
        forcing : ndarray, shape (N + 1, n)
            Direct cost gradients ``a_j``.

        Returns
        -------
        ndarray, shape (N + 1, n)
        """
        jac = self.step_jacobians(states[:-1], controls, dt)
        rho = np.empty_like(forcing)
        rho[-1] = forcing[-1]
        for j in range(controls.shape[0] - 1, -1, -1):
            rho[j] = forcing[j] + rho[j + 1] @ jac[j]
        return rho

    def compiled_form(self, dt: float) -> tuple[str, np.ndarray, np.ndarray] | None:
        """The family of the exact step, for compiled controllers, or ``None``.

        ``("linear", A_d, B_d)`` for ``x' = A_d x + B_d u``, ``("unicycle", ., .)``
        for the arc step of :class:`~ergoloc.dynamics.Unicycle`; ``None`` here
        (a generic model is stepped in numpy).
        """
        return None

    # --- states and walls -------------------------------------------------------------------
    def initial_state(self, position) -> np.ndarray:
        """State at rest at ``position`` (shape ``(v,)``), shape ``(n,)``."""
        pos = np.asarray(position, dtype=float)
        if pos.shape != (self.dim,):
            raise ValueError(f"position: must have {self.dim} coordinates, got shape {pos.shape}")
        x = np.zeros(self.n_state)
        x[self.explore_index] = pos
        return x

    def confine(self, x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """Apply hard walls of the box ``[lower, upper]`` to a state.

        The explored coordinates are clamped to the box; subclasses with
        velocity states also zero the velocity components that point out of
        the box at a wall.  Returns a new array of shape ``(n,)``.
        """
        out = np.array(x, dtype=float)
        out[self.explore_index] = np.clip(out[self.explore_index], lower, upper)
        return out
