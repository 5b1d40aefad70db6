"""Ergodic Sequential Action Control (paper Sec. IV-B, Algorithm 1).

Receding-horizon ergodic exploration after Mavrommati et al. (T-RO 2017),
built on Sequential Action Control (Ansari and Murphey, T-RO 2016).  At each
sampling time ``t_i`` with state ``x_i``:

1. simulate ``x(t)`` over ``[t_i, t_i + T]`` under the default control
   ``u_def`` (the previously applied plan shifted on by one step, ending
   with the model's nominal control: zero for the integrators);
2. form ``c_k`` from the past (window ``Delta t_E``) plus the simulated future;
3. integrate the adjoint ``rho`` backward from ``rho(t_i + T) = 0`` with
   ``rho_dot = -(2q/T) sum_k Lambda_k (c_k - phi_k) dF_k/dx - (df/dx)^T rho``
   plus the gradient of a wall barrier;
4. ``u_*(t) = (Omega + R^T)^(-1) [Omega u_def + h(x)^T rho alpha_d]`` with
   ``Omega = h^T rho rho^T h`` and ``alpha_d = -alpha_gain J`` (the desired rate
   of change of the cost, proportional to the current cost);
5. ``tau = argmin`` over the window of the mode insertion gradient
   ``dJ/dlambda = rho^T (f(x, u_*) - f(x, u_def)) = rho^T h (u_* - u_def)``;
6. saturate ``u_*(tau)`` component-wise to ``|u_i| <= u_max``;
7. choose the application duration ``lambda`` by a line search: starting from
   ``lambda_0``, halve until the simulated cost passes the Armijo test
   ``J(lambda) <= J + armijo lambda dJ/dlambda``.

The action ``u_*(tau)`` replaces the plan on ``[tau - lambda/2, tau + lambda/2]``
for the longest ``lambda`` that passes the test (if none passes, the default
plan is kept).  Steps 1-7 then run again (``insertions`` passes in all, two
by default) with that plan as the default control, so that each sampling
time inserts up to two actions; the control returned for the next ``dt`` is
the first step of the final plan, and the plan becomes the next default
control.  :attr:`ErgodicSAC.last_insertions` reports ``tau``, ``lambda`` and
the action of each pass.

Staying inside.  The barrier is soft, and a quadratic penalty is weak for
small violations, so the line search also compares the largest predicted
distance outside the box: a candidate may not predict a larger excursion
than the default plan, and when the default plan leaves the box the candidate
with the smallest excursion is applied even if it fails the Armijo test.
Every applied plan is thus predicted inside the box whenever its default plan
was, up to the nominal step appended at the end of the horizon.

Discretization: the plan is piecewise constant on steps of ``dt`` (a step
partly covered by the action gets the time average of the two controls);
``c_k`` of the future are the states at the ends of the ``N = T/dt`` steps,
each weighted by ``dt``; the adjoint is the exact discrete adjoint of the
rollout (``rho_j = dJ/dx_j``).  In place of ``h(x)^T rho`` steps 4-5 use the
sensitivity of the cost to the control of step ``j``,
``g_j = (1/dt) dPhi/du(x_j, u_j)^T rho_{j+1}`` (``step_control_gradient`` of
the model), a rate per unit time, so ``R`` and ``alpha_gain`` do not depend
on ``dt``; it tends to ``h(x_j)^T rho_{j+1}`` as ``dt -> 0`` and makes
``g_j . (u_A - u_def_j)`` the exact derivative of the discrete cost with
respect to ``lambda`` for an action inside step ``j``
(:meth:`ErgodicSAC.mode_insertion_gradient`).  With ``Omega = g g^T`` step 4
reduces (Sherman-Morrison) to ``u_* = R^-1 g (g.u_def + alpha_d) / (1 + g^T R^-1 g)``.

Cost scaling.  With the ``1/T``-normalized metric of Eq. 3 the cost, and with
it ``rho`` and ``alpha_d``, shrinks as the history grows, so that ``R``
dominates and the control loses authority.  The default ``"elapsed"`` scaling
minimizes ``D^2 E`` instead (``D`` = past window + horizon), i.e. the squared
norm of ``sum dt F_k - D phi_k`` of Mathew and Mezic (2011), which has the
same minimizers at every step but keeps its size as the history grows.
``"normalized"`` reproduces Eq. 3 literally.  The full cost is

    J = q s sum_k Lambda_k S_k^2 + w_b D sqrt(s) sum_j dt b(x_j),
    S_k = sum_past dt F_k + sum_{j=1}^N dt F_k(x_j) - D phi_k,

with ``s = 1`` ("elapsed") or ``1/D^2`` ("normalized") and the barrier ``b`` of
:mod:`ergoloc.ergodic.barrier`.  The ergodic gradient is bounded by a
multiple of ``D sqrt(s)``, so the barrier is scaled alike and keeps the robot
inside however poor the coverage is.

Implementations.  Steps 1-7 run in numpy for any model, or as one compiled
kernel (:mod:`ergoloc.ergodic._compiled`, optional extra ``fast``) for the
models with a ``compiled_form``: the integrators (exact linear steps) and
the unicycle (exact arcs).  Both compute the same plans up to rounding; a
discrete choice (``tau``, the accepted ``lambda``) can still flip on a
near tie, so closed-loop runs may part after many steps, each path being
deterministic on its own.

The defaults were chosen by measurement on the coverage benchmark; the
numbers and the commands that reproduce them are in the design notes of the
documentation.

Recommended import::

    from ergoloc.ergodic import ErgodicSAC
"""

from __future__ import annotations

import importlib
import importlib.util

import numpy as np

from ergoloc.ergodic.barrier import box_barrier
from ergoloc.ergodic.metric import ergodic_metric
from ergoloc.ergodic.statistics import TrajectoryStatistics
from ergoloc.validation import (
    check_array,
    check_choice,
    check_integer,
    check_interval,
    check_non_negative,
    check_number,
    check_positive,
)

COST_SCALINGS = ("elapsed", "normalized")
DEFAULT_CONTROLS = ("shift", "nominal")
#: Implementations of one control step: compiled when available, numpy, compiled.
BACKENDS = ("auto", "numpy", "numba")
#: Whether the compiled step is available (the optional extra "fast" installs numba).
HAVE_NUMBA = importlib.util.find_spec("numba") is not None


def _kernel_model(backend: str, dynamics, dt: float):
    """``(step, values, kind, A_d, B_d)`` of the compiled step for ``dynamics``, or ``None`` for
    the numpy step.  ``dynamics.compiled_form(dt)``, where defined, names the model family
    and its matrices (see :mod:`ergoloc.ergodic._compiled`)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: must be 'auto', 'numpy' or 'numba', got {backend!r}")
    if backend == "numba" and not HAVE_NUMBA:
        raise ValueError("backend: 'numba' needs the optional extra 'ergoloc[fast]'")
    form = dynamics.compiled_form(dt) if hasattr(dynamics, "compiled_form") else None
    if backend == "numba" and form is None:
        raise ValueError(f"backend: no compiled step for {type(dynamics).__name__}")
    if backend == "numpy" or form is None or not HAVE_NUMBA:
        return None
    kernels = importlib.import_module("ergoloc.ergodic._compiled")
    kind, a_mat, b_mat = form
    family = {"linear": kernels.LINEAR, "unicycle": kernels.UNICYCLE}[kind]
    return (kernels.sac_plan, kernels.basis_values, family,
            np.ascontiguousarray(a_mat, dtype=float), np.ascontiguousarray(b_mat, dtype=float))


def _input_weight(R, m: int) -> np.ndarray:
    """Validate ``R`` (number, diagonal or matrix) and return ``R^-1`` of shape ``(m, m)``."""
    mat = np.asarray(R, dtype=float)
    if mat.ndim == 0:
        mat = np.full(m, float(mat))
    if mat.shape == (m,):
        mat = np.diag(mat)
    if mat.shape != (m, m) or not np.all(np.isfinite(mat)):
        raise ValueError(f"R: must be a number, {m} numbers or a {m}x{m} matrix, got shape "
                         f"{np.shape(R)}")
    if not np.allclose(mat, mat.T) or np.any(np.linalg.eigvalsh(mat) <= 0):
        raise ValueError("R: must be symmetric positive definite")
    return np.linalg.inv(mat)


class ErgodicSAC:
    """Receding-horizon ergodic controller (paper Algorithm 1).

    Parameters
    ----------
    dynamics : ControlAffine
        Robot model; its explored coordinates must match the basis dimension.
    basis : CosineBasis
        Basis on the search box; the target is given as coefficients on it.
    dt : float
        Sampling time in seconds: :meth:`control` is called every ``dt`` and
        its output is held for ``dt``.
    horizon : float
        Prediction horizon ``T`` in seconds (rounded to a whole number
        ``N >= 1`` of steps).  Default 0.7.
    q : float
        Metric weight.  Default 1.
    R : float, array_like (m,) or (m, m)
        Input weight of step 4 (symmetric positive definite).  Default 10.
    alpha_gain : float
        ``alpha_d = -alpha_gain J``.  Default 15 (per second).
    window : float, optional
        Past window ``Delta t_E`` in seconds for ``c_k``; ``None`` (default)
        keeps the whole history.
    barrier_weight : float
        Weight ``w_b`` of the wall barrier.  Default 100.
    barrier_margin : float
        Distance inside the walls where the barrier starts, as a fraction of
        each side length.  Default 0.05.
    lambda0 : float
        First application duration of the line search, seconds.  Default 0.3.
    line_search_steps : int
        Number of halvings of ``lambda`` after the first try.  Default 4.
    armijo : float
        Sufficient-decrease fraction of the line search, in (0, 1).  Default 0.1.
    tau_window : (float, float), optional
        Range ``[start, stop]`` of ``tau - t_i`` in seconds searched in step 5;
        default the whole horizon.
    default_control : {"shift", "nominal"}
        ``u_def``: the previous plan shifted on by one step, its new last step
        set to the model's ``nominal_control``; or the nominal control on the
        whole horizon.  Default ``"shift"``.
    cost_scaling : {"elapsed", "normalized"}
        See the module docstring.  Default ``"elapsed"``.
    insertions : int
        Actions inserted per call: steps 1-7 run this many times, each pass
        with the plan of the one before as its default control.  Default 2.
    backend : {"auto", "numpy", "numba"}
        Implementation of steps 1-7: the compiled kernel (extra ``fast``,
        for models with a ``compiled_form``: the integrators and the
        unicycle), numpy, or compiled when available (default).  The two
        agree to rounding; a closed-loop run is deterministic on each.

    Attributes
    ----------
    backend : str
        The implementation in use, ``"numpy"`` or ``"numba"``.
    """

    def __init__(self, dynamics, basis, dt: float, *, horizon: float = 0.7, q: float = 1.0,
                 R=10.0, alpha_gain: float = 15.0, window: float | None = None,
                 barrier_weight: float = 100.0, barrier_margin: float = 0.05,
                 lambda0: float = 0.3, line_search_steps: int = 4, armijo: float = 0.1,
                 tau_window: tuple[float, float] | None = None,
                 default_control: str = "shift", cost_scaling: str = "elapsed",
                 insertions: int = 2, backend: str = "auto"):
        if dynamics.dim != basis.dim:
            raise ValueError(f"dynamics: explores {dynamics.dim} coordinates but the basis is "
                             f"{basis.dim}-D")
        self.dynamics = dynamics
        self.basis = basis
        self.dt = check_positive("dt", dt)
        self.horizon_steps = max(1, int(round(check_positive("horizon", horizon) / self.dt)))
        self.horizon = self.horizon_steps * self.dt
        self.q = check_positive("q", q)
        self._r_inv = _input_weight(R, dynamics.n_control)
        self.alpha_gain = check_positive("alpha_gain", alpha_gain)
        self.window = window
        self.barrier_weight = check_non_negative("barrier_weight", barrier_weight)
        barrier_margin = check_interval("barrier_margin", barrier_margin, 0.0, 0.5)
        side = basis.upper - basis.lower
        self._inner_lower = basis.lower + barrier_margin * side
        self._inner_upper = basis.upper - barrier_margin * side
        self.lambda0 = check_positive("lambda0", lambda0)
        steps = check_integer("line_search_steps", line_search_steps, 0)
        self._lambdas = self.lambda0 * 0.5 ** np.arange(steps + 1)
        self.armijo = check_interval("armijo", armijo, 0.0, 1.0, closed="neither")
        start, stop = (0.0, self.horizon) if tau_window is None else map(float, tau_window)
        if not 0 <= start < stop:
            raise ValueError(f"tau_window: must satisfy 0 <= start < stop, got "
                             f"({start}, {stop})")
        self._tau_lo = min(int(np.floor(start / self.dt)), self.horizon_steps - 1)
        self._tau_hi = max(self._tau_lo + 1,
                           min(int(np.ceil(stop / self.dt)), self.horizon_steps))
        self.default_control = check_choice("default_control", default_control,
                                            DEFAULT_CONTROLS)
        self.cost_scaling = check_choice("cost_scaling", cost_scaling, COST_SCALINGS)
        self._stats = TrajectoryStatistics(basis, window)
        # A slice when the explored coordinates are contiguous (cheaper than an index array).
        idx = np.asarray(dynamics.explore_index)
        contiguous = np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size))
        self._explore = slice(int(idx[0]), int(idx[0]) + idx.size) if contiguous else idx
        self._step_weights = np.full(self.horizon_steps, self.dt)
        self._barrier_scale = self.barrier_weight * self.dt
        self._fractions, self._durations = self._insertion_fractions()
        self._phik: np.ndarray | None = None
        self._nominal = np.asarray(dynamics.nominal_control, dtype=float)
        if np.any(np.abs(self._nominal) > dynamics.u_max):
            raise ValueError("dynamics: nominal_control must lie within the input bounds u_max")
        if isinstance(insertions, bool) or int(insertions) != insertions or insertions < 1:
            raise ValueError(f"insertions: must be an integer >= 1, got {insertions!r}")
        self.insertions = int(insertions)
        self._kernel = _kernel_model(backend, dynamics, self.dt)
        self.backend = "numpy" if self._kernel is None else "numba"
        if self._kernel is not None:
            self._kernel_values = self._kernel[1]
            self._kernel_arrays()
        self._clear(0.0)

    def _insertion_fractions(self) -> tuple[np.ndarray, np.ndarray]:
        """Fraction of each step covered by an action centred on step ``j`` of duration
        ``lambda``: shape ``(N, L, N)``, and the covered durations ``(N, L)``."""
        edges = self.dt * np.arange(self.horizon_steps + 1)
        centre = edges[:-1, None, None] + 0.5 * self.dt
        half = 0.5 * self._lambdas[None, :, None]
        overlap = (np.minimum(edges[None, None, 1:], centre + half)
                   - np.maximum(edges[None, None, :-1], centre - half))
        frac = np.clip(overlap / self.dt, 0.0, 1.0)
        return frac, self.dt * frac.sum(axis=2)

    # --- state ------------------------------------------------------------------------------
    def _clear(self, t0: float) -> None:
        self._stats.reset()
        self._t = float(t0)
        self._plan = np.zeros((self.horizon_steps, self.dynamics.n_control))
        self._predicted: np.ndarray | None = None
        self._insertions: tuple[float, list] = (self._t, [])

    def reset(self, x0, t0: float = 0.0) -> None:
        """Start a new run at state ``x0`` (shape ``(n,)``) and time ``t0`` seconds.

        Clears the history and the plan; the target is kept.

        Raises
        ------
        ValueError
            If ``x0`` has the wrong shape, is not finite, or its explored
            coordinates lie outside the box.
        """
        x = self._check_state(x0, "x0")
        pos = x[self.dynamics.explore_index]
        if np.any(pos < self.basis.lower) or np.any(pos > self.basis.upper):
            raise ValueError(f"x0: position {pos.tolist()} is outside the box "
                             f"[{self.basis.lower.tolist()}, {self.basis.upper.tolist()}]")
        self._clear(check_number("t0", t0))

    def set_target(self, phik) -> None:
        """Set the target coefficients ``phi_k`` (shape ``(n,)``); the history is kept."""
        self._phik = check_array("phik", phik, (self.basis.size,)).copy()

    @property
    def t(self) -> float:
        """Time of the next control call, seconds."""
        return self._t

    @property
    def statistics(self) -> TrajectoryStatistics:
        """The recorded history (window ``Delta t_E``)."""
        return self._stats

    @property
    def plan(self) -> np.ndarray:
        """Planned controls over the horizon after the last call, shape ``(N, m)``."""
        return self._plan.copy()

    @property
    def predicted_states(self) -> np.ndarray | None:
        """States predicted under :attr:`plan` at the last call, shape ``(N + 1, n)``."""
        return None if self._predicted is None else self._predicted.copy()

    @property
    def metric(self) -> float:
        """Ergodic metric (Eq. 3) of the recorded history against the current target.

        Raises
        ------
        RuntimeError
            Before a target is set or before the first call of :meth:`control`.
        """
        return ergodic_metric(self._stats.ck, self._target(), self.basis.lambda_k, self.q)

    def _target(self) -> np.ndarray:
        if self._phik is None:
            raise RuntimeError("phik: call set_target() before using the controller")
        return self._phik

    def _check_state(self, x, name: str = "x") -> np.ndarray:
        return check_array(name, x, (self.dynamics.n_state,))

    # --- cost and adjoint -------------------------------------------------------------------
    def _offset(self, phik: np.ndarray) -> tuple[np.ndarray, float, float]:
        """``sum_past dt F_k - D phi_k``, the weight ``q s`` of the ergodic term and the
        weight ``w_b D sqrt(s) dt`` of the barrier samples."""
        total = self._stats.duration + self.horizon
        root = 1.0 if self.cost_scaling == "elapsed" else 1.0 / total
        return (self._stats.integral - total * phik, self.q * root * root,
                self._barrier_scale * total * root)

    def _cost(self, offset: np.ndarray, weight: float, barrier: float,
              pos: np.ndarray) -> np.ndarray:
        """Cost of future positions ``pos`` of shape ``(..., N, v)``, shape ``(...)``."""
        s = offset + self.basis.weighted_sum(pos, self._step_weights)
        cost = weight * ((s * s) @ self.basis.lambda_k)
        if self.barrier_weight > 0:
            excess = pos - np.minimum(np.maximum(pos, self._inner_lower), self._inner_upper)
            cost += barrier * (excess * excess).sum(axis=(-1, -2))
        return cost

    def _excursion(self, pos: np.ndarray) -> np.ndarray:
        """Largest distance outside the box over positions ``(..., N, v)``, shape ``(...)``."""
        outside = np.maximum(self.basis.lower - pos, pos - self.basis.upper)
        return np.maximum(outside.max(axis=(-1, -2)), 0.0)

    def _cost_and_forcing(self, offset, weight, barrier, states) -> tuple[float, np.ndarray]:
        """Cost of ``states[1:]`` and its direct gradients ``a_j`` (shape ``(N + 1, n)``)."""
        pos = states[1:, self._explore]
        s = offset + self.basis.weighted_sum(pos, self._step_weights)
        ls = self.basis.lambda_k * s
        cost = weight * (ls @ s)
        grad = self.basis.series_gradient((2.0 * weight * self.dt) * ls, pos)
        if self.barrier_weight > 0:
            b, db = box_barrier(pos, self._inner_lower, self._inner_upper)
            cost += barrier * b.sum()
            grad += barrier * db
        forcing = np.zeros_like(states)
        forcing[1:, self._explore] = grad
        return float(cost), forcing

    def trajectory_cost(self, states) -> float:
        """Cost ``J`` of a predicted trajectory after the recorded history.

        Parameters
        ----------
        states : array_like, shape (N + 1, n)
            ``states[0]`` is the current state (already part of the history
            during :meth:`control`, so it does not enter the cost);
            ``states[1:]`` are the predicted states at the ends of the steps.
        """
        xs = self._check_trajectory(states)
        offset, weight, barrier = self._offset(self._target())
        return float(self._cost(offset, weight, barrier, xs[1:, self._explore]))

    def costate(self, states, controls) -> np.ndarray:
        """Adjoint ``rho_j = dJ/dx_j`` along a predicted trajectory, shape ``(N + 1, n)``.

        Parameters
        ----------
        states : array_like, shape (N + 1, n)
            Rollout of ``controls`` from the current state.
        controls : array_like, shape (N, m)
        """
        xs, us = self._check_trajectory(states), self._check_controls(controls)
        offset, weight, barrier = self._offset(self._target())
        _, forcing = self._cost_and_forcing(offset, weight, barrier, xs)
        return self.dynamics.costate(xs, us, self.dt, forcing)

    def _check_trajectory(self, states) -> np.ndarray:
        xs = np.asarray(states, dtype=float)
        shape = (self.horizon_steps + 1, self.dynamics.n_state)
        if xs.shape != shape:
            raise ValueError(f"states: must have shape {shape}, got {xs.shape}")
        return xs

    # --- Algorithm 1 ------------------------------------------------------------------------
    def _default_plan(self) -> np.ndarray:
        if self.default_control == "nominal":
            return np.zeros_like(self._plan) + self._nominal
        u_def = np.empty_like(self._plan)
        u_def[:-1] = self._plan[1:]
        u_def[-1] = self._nominal
        return u_def

    def control(self, x) -> np.ndarray:
        """Control to hold over the next ``dt`` from state ``x`` (Algorithm 1).

        Records ``x`` in the history for ``dt`` seconds, plans over the
        horizon (``insertions`` passes of steps 1-7, each with the plan of the
        one before as default control) and advances the controller's clock by
        ``dt``.

        Parameters
        ----------
        x : array_like, shape (n,)

        Returns
        -------
        ndarray, shape (m,)
            Within ``|u_i| <= u_max[i]``.
        """
        phik = self._target()
        x = self._check_state(x)
        if self._kernel is None:
            self._stats.add(x[self._explore], self.dt)
            offset, weight, barrier = self._offset(phik)
            plan, predicted, insertions = self._default_plan(), None, []
            for _ in range(self.insertions):
                plan, predicted, j, ell, action = self._insert(x, plan, predicted, offset, weight,
                                                               barrier)
                insertions.append((j, ell, action))
        else:
            _, box, inv_hk, _ = self._kernel_basis
            self._stats.add_evaluated(self._kernel_values(x[self._explore], box, inv_hk,
                                                          self.basis.n_coeffs), self.dt)
            offset, weight, barrier = self._offset(phik)
            plan, predicted, *insertions = self._insert_compiled(x, self._default_plan(), offset,
                                                                 weight, barrier)
            insertions = list(zip(*insertions, strict=True))
        self._plan = plan
        self._predicted = predicted
        self._insertions = (self._t, insertions)
        self._t += self.dt
        return plan[0].copy()

    @property
    def last_insertions(self) -> list[dict]:
        """The actions inserted by the last :meth:`control` call, one dict per pass.

        ``tau`` is the application time (seconds, the centre of the chosen
        step), ``duration`` the applied duration ``lambda`` (0 when the line
        search kept the default control) and ``action`` the saturated
        ``u_*(tau)``, shape ``(m,)``.
        """
        t0, insertions = self._insertions
        return [{"tau": t0 + (int(j) + 0.5) * self.dt,
                 "duration": 0.0 if ell < 0 else float(self._durations[j, ell]),
                 "action": np.array(action, dtype=float)} for j, ell, action in insertions]

    def optimal_controls(self, states, controls) -> np.ndarray:
        """``u_*(t)`` of step 4 along a predicted trajectory, one row per step, shape ``(N, m)``.

        ``u_* = (Omega + R^T)^-1 [Omega u_def + h^T rho alpha_d]`` with the
        step sensitivities ``g_j`` in place of ``h^T rho``, evaluated with
        Sherman-Morrison (module docstring).

        Parameters
        ----------
        states : array_like, shape (N + 1, n)
            Rollout of ``controls`` from the current state.
        controls : array_like, shape (N, m)
            The default control ``u_def``.
        """
        xs, us = self._check_trajectory(states), self._check_controls(controls)
        offset, weight, barrier = self._offset(self._target())
        cost0, forcing = self._cost_and_forcing(offset, weight, barrier, xs)
        g = self._sensitivity(xs, us, forcing)
        return self._u_star(g, us, cost0)

    def mode_insertion_gradient(self, states, controls, actions) -> np.ndarray:
        """``dJ/dlambda`` of inserting ``actions[j]`` at step ``j``, shape ``(N,)``.

        The discrete form of ``rho^T (f(x, u_A) - f(x, u_def))``: the
        derivative, at ``lambda = 0``, of the cost of the plan whose step
        ``j`` holds ``u_def + (lambda / dt) (u_A - u_def)``, i.e.
        ``g_j . (u_A - u_def_j)``.

        Parameters
        ----------
        states : array_like, shape (N + 1, n)
            Rollout of ``controls`` from the current state.
        controls : array_like, shape (N, m)
        actions : array_like, shape (N, m)
        """
        xs, us = self._check_trajectory(states), self._check_controls(controls)
        acts = np.asarray(actions, dtype=float)
        if acts.shape != us.shape:
            raise ValueError(f"actions: must have shape {us.shape}, got {acts.shape}")
        offset, weight, barrier = self._offset(self._target())
        _, forcing = self._cost_and_forcing(offset, weight, barrier, xs)
        return (self._sensitivity(xs, us, forcing) * (acts - us)).sum(axis=1)

    def _check_controls(self, controls) -> np.ndarray:
        us = np.asarray(controls, dtype=float)
        if us.shape != self._plan.shape:
            raise ValueError(f"controls: must have shape {self._plan.shape}, got {us.shape}")
        return us

    def _sensitivity(self, states, controls, forcing) -> np.ndarray:
        """``g_j = (1/dt) dPhi/du_j^T rho_{j+1}`` along a rollout, shape ``(N, m)``."""
        rho = self.dynamics.costate(states, controls, self.dt, forcing)
        return self.dynamics.step_control_gradient(states[:-1], controls, rho[1:], self.dt)

    def _u_star(self, g: np.ndarray, u_def: np.ndarray, cost0: float) -> np.ndarray:
        """Step 4 by Sherman-Morrison: ``R^-1 g (g.u_def + alpha_d) / (1 + g^T R^-1 g)``."""
        w = g @ self._r_inv
        alpha_d = -self.alpha_gain * cost0
        return w * (((g * u_def).sum(axis=1) + alpha_d) / (1.0 + (g * w).sum(axis=1)))[:, None]

    def _insert(self, x, u_def, states, offset, weight, barrier):
        """Steps 1-7 in numpy: ``(plan, predicted, j, ell, action)``, ``ell = -1`` when the
        default control is kept.  ``states``: the rollout of ``u_def`` if known (the
        prediction of the pass before), else ``None``."""
        dyn, dt = self.dynamics, self.dt
        # 1-3: default rollout, c_k of past and future, adjoint; 4: u_*.
        if states is None:
            states = dyn.rollout(x, u_def, dt)
        cost0, forcing = self._cost_and_forcing(offset, weight, barrier, states)
        g = self._sensitivity(states, u_def, forcing)
        u_star = self._u_star(g, u_def, cost0)
        # 5: tau = argmin of the mode insertion gradient; 6: saturate.
        dj_dlambda = (g * (u_star - u_def)).sum(axis=1)
        j = self._tau_lo + int(np.argmin(dj_dlambda[self._tau_lo:self._tau_hi]))
        action = np.minimum(np.maximum(u_star[j], -dyn.u_max), dyn.u_max)
        slope = float(g[j] @ (action - u_def[j]))
        if not slope < 0:
            return u_def, states, j, -1, action
        # 7: line search on the application duration, all candidates in one batch; a
        # candidate may not predict a larger excursion out of the box than u_def.
        trials = u_def + self._fractions[j][:, :, None] * (action - u_def)
        trial_states = dyn.rollout_batch(x, trials, dt)
        trial_pos = trial_states[:, 1:, self._explore]
        trial_cost = self._cost(offset, weight, barrier, trial_pos)
        excursion = self._excursion(states[1:, self._explore])
        trial_excursion = self._excursion(trial_pos)
        bound = cost0 + (self.armijo * slope) * self._durations[j]
        passed = np.flatnonzero((trial_cost <= bound) & (trial_excursion <= excursion))
        if passed.size:
            ell = int(passed[0])
        elif trial_excursion.min() < excursion:
            ell = int(np.argmin(trial_excursion))
        else:
            return u_def, states, j, -1, action
        return trials[ell], trial_states[ell], j, ell, action

    def _insert_compiled(self, x, u_def, offset, weight, barrier):
        """All passes of steps 1-7 by the compiled kernel: the plan, its prediction, and per
        pass the step of ``tau``, the duration index and the action."""
        kernel, _, kind, a_mat, b_mat = self._kernel
        # The settings are read on every call, as the numpy step does.
        self._kernel_params[1:] = weight, barrier, self.alpha_gain, self.armijo
        self._kernel_search[-1][4] = self.insertions
        return kernel(kind, a_mat, b_mat, x, np.ascontiguousarray(u_def), *self._kernel_basis,
                      np.ascontiguousarray(offset), self._kernel_params, *self._kernel_search)

    def _kernel_arrays(self) -> None:
        """The arrays the compiled step reads (``_compiled.sac_plan``), built once."""
        basis, side = self.basis, self.basis.upper - self.basis.lower
        box = np.stack([basis.lower, np.pi / side, self._inner_lower, self._inner_upper,
                        basis.lower, basis.upper])
        self._kernel_basis = (np.asarray(self.dynamics.explore_index, dtype=np.int64), box,
                              1.0 / basis.hk, np.ascontiguousarray(basis.lambda_k))
        self._kernel_params = np.array([self.dt, 0.0, 0.0, 0.0, 0.0])
        ints = np.array([self._tau_lo, self._tau_hi, self.barrier_weight > 0, basis.n_coeffs,
                         self.insertions], dtype=np.int64)
        self._kernel_search = (np.ascontiguousarray(self._r_inv), self.dynamics.u_max,
                               self._fractions, self._durations, ints)
