"""Compiled (numba) form of one ergodic SAC step; imported only by
:mod:`ergoloc.ergodic.sac` when the extra ``fast`` is installed.

:func:`sac_plan` is the loop form of steps 1-7 of
:meth:`ergoloc.ergodic.sac.ErgodicSAC.control` (numpy reference) for two
families of models:

- ``LINEAR``: exact linear steps ``x' = A_d x + B_d u`` (the integrators),
  whose Jacobians are ``A_d`` and ``B_d``;
- ``UNICYCLE``: the exact arc step of :class:`ergoloc.dynamics.Unicycle`.

:func:`basis_values` is :meth:`ergoloc.ergodic.CosineBasis.evaluate` at one
point.

The cosine tables ``cos(k theta)``, ``sin(k theta)`` of each point are built
by the angle-addition recurrence from one ``cos`` and one ``sin`` per axis;
on a plane the basis sums are ``K x K`` products of the two axes' tables,
in any dimension products over the C-ordered index.  The two paths differ
by rounding and the order of sums only (plans tested equal to ``1e-10``).
Compiled code is cached on disk, so only the first run after an install
pays the compile time.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)

#: Model families of :func:`sac_plan`.
LINEAR, UNICYCLE = 0, 1
# Rows of the ``box`` argument.
_LOWER, _SCALE, _INNER_LO, _INNER_HI, _BOX_LO, _BOX_HI = range(6)
# Entries of the ``params`` argument.
_DT, _WEIGHT, _BARRIER, _ALPHA, _ARMIJO = range(5)


@_jit
def _tables(point, box, n_coeffs, cos, sin):
    """``cos(k theta_d)`` and ``sin(k theta_d)``, ``theta_d = pi (x_d - l_d) / L_d``,
    into ``cos``, ``sin`` of shape ``(v, K)``."""
    for d in range(point.size):
        theta = (point[d] - box[_LOWER, d]) * box[_SCALE, d]
        c1, s1 = math.cos(theta), math.sin(theta)
        c, s = 1.0, 0.0
        for k in range(n_coeffs):
            cos[d, k], sin[d, k] = c, s
            c, s = c * c1 - s * s1, s * c1 + c * s1


@_jit
def _outer(cos, swap, dtab, buf):
    """``buf_k = prod_d T_d[k_d]`` in C order over ``(k_1, ..., k_v)``, with ``T_d = cos[d]``
    except ``T_swap = dtab`` (``swap = -1``: none); built in place, last axis fastest."""
    v, n_coeffs = cos.shape
    first = dtab if swap == 0 else cos[0]
    for a in range(n_coeffs):
        buf[a] = first[a]
    size = n_coeffs
    for d in range(1, v):
        table = dtab if swap == d else cos[d]
        for i in range(size - 1, -1, -1):
            head = buf[i]
            for b in range(n_coeffs):
                buf[i * n_coeffs + b] = head * table[b]
        size *= n_coeffs


@_jit
def _add_values(weight, cos, inv_hk, total):
    """``total_k += weight sum_j F_k(x_j)`` from the tables ``cos (J, v, K)`` of the points
    (for ``v = 2`` one ``K x K`` product of the two axes' tables)."""
    n_points, v, n_coeffs = cos.shape
    if v == 2:
        acc = np.zeros(total.size)
        for j in range(n_points):
            for a in range(n_coeffs):
                head, row = cos[j, 0, a], a * n_coeffs
                for b in range(n_coeffs):
                    acc[row + b] += head * cos[j, 1, b]
        for i in range(total.size):
            total[i] += weight * (acc[i] * inv_hk[i])
        return
    buf = np.empty(total.size)
    for j in range(n_points):
        _outer(cos[j], -1, cos[j, 0], buf)
        for i in range(total.size):
            total[i] += weight * (buf[i] * inv_hk[i])


@_jit
def basis_values(point, box, inv_hk, n_coeffs):
    """``F_k`` at one point ``(v,)``, shape ``(n,)`` (:meth:`CosineBasis.evaluate`)."""
    cos, sin = np.empty((1, point.size, n_coeffs)), np.empty((1, point.size, n_coeffs))
    _tables(point, box, n_coeffs, cos[0], sin[0])
    out = np.zeros(inv_hk.size)
    _add_values(1.0, cos, inv_hk, out)
    return out


@_jit
def _series_gradients(coeffs, cos, sin, box, out):
    """``out_jd = sum_k coeffs_k dF_k/dx_d`` at each point (tables ``(J, v, K)``), with
    ``coeffs`` already divided by ``h_k``."""
    n_points, v, n_coeffs = cos.shape
    dtab = np.empty((v, n_coeffs))
    buf = np.empty(coeffs.size)
    grid = coeffs.reshape(n_coeffs, -1)
    for j in range(n_points):
        for d in range(v):
            for k in range(n_coeffs):
                dtab[d, k] = -(k * box[_SCALE, d]) * sin[j, d, k]
        if v == 2:
            gx = 0.0
            col = np.zeros(n_coeffs)
            for a in range(n_coeffs):
                row, head = 0.0, cos[j, 0, a]
                for b in range(n_coeffs):
                    row += grid[a, b] * cos[j, 1, b]
                    col[b] += grid[a, b] * head
                gx += dtab[0, a] * row
            gy = 0.0
            for b in range(n_coeffs):
                gy += dtab[1, b] * col[b]
            out[j, 0], out[j, 1] = gx, gy
            continue
        for d in range(v):
            _outer(cos[j], d, dtab[d], buf)
            acc = 0.0
            for i in range(coeffs.size):
                acc += coeffs[i] * buf[i]
            out[j, d] = acc


@_jit
def _rollout(kind, a_mat, b_mat, x0, controls, dt, states):
    """States under piecewise-constant controls into ``states (N + 1, n)``."""
    n_state = x0.size
    states[0] = x0
    for j in range(controls.shape[0]):
        if kind == LINEAR:
            for r in range(n_state):
                acc = 0.0
                for c in range(n_state):
                    acc += a_mat[r, c] * states[j, c]
                for c in range(controls.shape[1]):
                    acc += b_mat[r, c] * controls[j, c]
                states[j + 1, r] = acc
        else:
            half = 0.5 * dt * controls[j, 1]
            mid = states[j, 2] + half
            chord = dt * controls[j, 0] * (math.sin(half) / half if half != 0.0 else 1.0)
            states[j + 1, 0] = states[j, 0] + chord * math.cos(mid)
            states[j + 1, 1] = states[j, 1] + chord * math.sin(mid)
            states[j + 1, 2] = states[j, 2] + dt * controls[j, 1]


@_jit
def _cost(states, explore, box, inv_hk, lam, offset, params, ints, forcing):
    """Cost of ``states[1:]``; with ``forcing`` of shape ``(N + 1, n)`` also its direct
    gradients (``forcing.shape[0] == 0`` skips them).  ``ints[2]``: barrier on,
    ``ints[3]``: ``K``."""
    barrier_on, v, n_coeffs = ints[2], explore.size, ints[3]
    n_points, dt = states.shape[0] - 1, params[_DT]
    cos, sin = np.empty((n_points, v, n_coeffs)), np.empty((n_points, v, n_coeffs))
    excess = np.empty((n_points, v))
    penalty = 0.0
    pos = np.empty(v)
    for j in range(n_points):
        for d in range(v):
            pos[d] = states[j + 1, explore[d]]
            excess[j, d] = max(pos[d] - box[_INNER_HI, d], 0.0) + min(pos[d] - box[_INNER_LO, d],
                                                                      0.0)
            penalty += excess[j, d] * excess[j, d]
        _tables(pos, box, n_coeffs, cos[j], sin[j])
    total = offset.copy()
    _add_values(dt, cos, inv_hk, total)
    cost = 0.0
    for i in range(total.size):
        cost += lam[i] * total[i] * total[i]
    cost *= params[_WEIGHT]
    if barrier_on:
        cost += params[_BARRIER] * penalty
    if forcing.shape[0] == 0:
        return cost
    grad = np.empty((n_points, v))
    _series_gradients((2.0 * params[_WEIGHT] * dt) * lam * total * inv_hk, cos, sin, box, grad)
    for j in range(n_points):
        for d in range(v):
            if barrier_on:
                grad[j, d] += params[_BARRIER] * (2.0 * excess[j, d])
            forcing[j + 1, explore[d]] = grad[j, d]
    return cost


@_jit
def _excursion(states, explore, box):
    """Largest distance of ``states[1:]`` outside the box (0 inside)."""
    out = 0.0
    for j in range(1, states.shape[0]):
        for d in range(explore.size):
            p = states[j, explore[d]]
            out = max(out, box[_BOX_LO, d] - p, p - box[_BOX_HI, d])
    return out


@_jit
def _costate(kind, a_mat, states, controls, dt, forcing):
    """Discrete adjoint ``rho_j = a_j + dPhi/dx_j^T rho_{j+1}``, shape ``(N + 1, n)``."""
    rho = forcing.copy()
    for j in range(controls.shape[0] - 1, -1, -1):
        if kind == LINEAR:
            for c in range(rho.shape[1]):
                acc = 0.0
                for r in range(rho.shape[1]):
                    acc += a_mat[r, c] * rho[j + 1, r]
                rho[j, c] += acc
        else:
            half = 0.5 * dt * controls[j, 1]
            mid = states[j, 2] + half
            chord = dt * controls[j, 0] * (math.sin(half) / half if half != 0.0 else 1.0)
            rho[j, 0] += rho[j + 1, 0]
            rho[j, 1] += rho[j + 1, 1]
            rho[j, 2] += rho[j + 1, 2] + chord * (math.cos(mid) * rho[j + 1, 1]
                                                  - math.sin(mid) * rho[j + 1, 0])
    return rho


@_jit
def _control_gradient(kind, b_mat, states, controls, rho, dt):
    """``g_j = (1/dt) dPhi/du_j^T rho_{j+1}``, shape ``(N, m)``."""
    n_steps, m = controls.shape
    g = np.zeros((n_steps, m))
    for j in range(n_steps):
        if kind == LINEAR:
            for c in range(m):
                for r in range(rho.shape[1]):
                    g[j, c] += b_mat[r, c] * rho[j + 1, r]
                g[j, c] /= dt
        else:
            half = 0.5 * dt * controls[j, 1]
            mid = states[j, 2] + half
            if abs(half) < 1e-3:
                s, ds = (math.sin(half) / half if half != 0.0 else 1.0), \
                    half * (half * half / 30.0 - 1.0 / 3.0)
            else:
                s = math.sin(half) / half
                ds = (math.cos(half) - s) / half
            along = math.cos(mid) * rho[j + 1, 0] + math.sin(mid) * rho[j + 1, 1]
            across = math.cos(mid) * rho[j + 1, 1] - math.sin(mid) * rho[j + 1, 0]
            g[j, 0] = s * along
            g[j, 1] = rho[j + 1, 2] + controls[j, 0] * (0.5 * dt * ds * along
                                                        + 0.5 * s * dt * across)
    return g


@_jit
def _best_action(g, u_def, r_inv, alpha_d, u_max, tau_lo, tau_hi):
    """Steps 4-6: the step ``j`` of ``tau``, the saturated action and its slope."""
    n_steps, m = u_def.shape
    best, j_best = np.inf, tau_lo
    u_star = np.empty((n_steps, m))
    w = np.empty(m)
    for j in range(n_steps):
        gu, gw = alpha_d, 1.0
        for c in range(m):
            w[c] = 0.0
            for r in range(m):
                w[c] += g[j, r] * r_inv[r, c]
            gu += g[j, c] * u_def[j, c]
            gw += g[j, c] * w[c]
        dj = 0.0
        for c in range(m):
            u_star[j, c] = w[c] * (gu / gw)
            dj += g[j, c] * (u_star[j, c] - u_def[j, c])
        if tau_lo <= j < tau_hi and dj < best:
            best, j_best = dj, j
    action = np.minimum(np.maximum(u_star[j_best], -u_max), u_max)
    slope = 0.0
    for c in range(m):
        slope += g[j_best, c] * (action[c] - u_def[j_best, c])
    return j_best, action, slope


@_jit
def _insert(kind, a_mat, b_mat, x, u_def, explore, box, inv_hk, lam, offset, params,
            r_inv, u_max, fractions, durations, ints):
    """Steps 1-7 of Algorithm 1: the plan ``(N, m)``, its predicted states ``(N + 1, n)``,
    the step ``j`` of ``tau``, the index of the applied duration (-1: the default
    control is kept) and the saturated action ``(m,)``."""
    dt = params[_DT]
    n_steps, n_state = u_def.shape[0], x.size
    states = np.empty((n_steps + 1, n_state))
    _rollout(kind, a_mat, b_mat, x, u_def, dt, states)
    forcing = np.zeros((n_steps + 1, n_state))
    cost0 = _cost(states, explore, box, inv_hk, lam, offset, params, ints, forcing)
    rho = _costate(kind, a_mat, states, u_def, dt, forcing)
    g = _control_gradient(kind, b_mat, states, u_def, rho, dt)
    j, action, slope = _best_action(g, u_def, r_inv, -params[_ALPHA] * cost0, u_max,
                                    ints[0], ints[1])
    if not slope < 0:
        return u_def, states, j, -1, action
    excursion = _excursion(states, explore, box)
    trial = np.empty_like(u_def)
    trial_states = np.empty_like(states)
    no_forcing = np.empty((0, n_state))
    fallback, fallback_excursion = -1, excursion
    for ell in range(fractions.shape[1]):
        for i in range(n_steps):
            trial[i] = u_def[i] + fractions[j, ell, i] * (action - u_def[i])
        _rollout(kind, a_mat, b_mat, x, trial, dt, trial_states)
        cost = _cost(trial_states, explore, box, inv_hk, lam, offset, params, ints,
                     no_forcing)
        trial_excursion = _excursion(trial_states, explore, box)
        if (cost <= cost0 + (params[_ARMIJO] * slope) * durations[j, ell]
                and trial_excursion <= excursion):
            return trial, trial_states, j, ell, action
        if trial_excursion < fallback_excursion:
            fallback, fallback_excursion = ell, trial_excursion
    if fallback < 0:
        return u_def, states, j, -1, action
    for i in range(n_steps):
        trial[i] = u_def[i] + fractions[j, fallback, i] * (action - u_def[i])
    _rollout(kind, a_mat, b_mat, x, trial, dt, trial_states)
    return trial, trial_states, j, fallback, action


@_jit
def sac_plan(kind, a_mat, b_mat, x, u_def, explore, box, inv_hk, lam, offset, params,
             r_inv, u_max, fractions, durations, ints):
    """``ints[4]`` passes of :func:`_insert`, each from the plan of the one before.

    ``ints = (tau_lo, tau_hi, barrier_on, K, passes)``; the other arguments are
    the controller's arrays (see :meth:`ergoloc.ergodic.sac.ErgodicSAC._kernel_arrays`).
    Returns the plan, its predicted states, and per pass the step of ``tau``,
    the index of the duration (-1: none applied) and the action, shape
    ``(passes, m)``.
    """
    passes = ints[4]
    steps, durations_index = np.empty(passes, np.int64), np.empty(passes, np.int64)
    actions = np.empty((passes, u_def.shape[1]))
    plan, states = u_def, np.empty((0, x.size))
    for k in range(passes):
        plan, states, steps[k], durations_index[k], actions[k] = _insert(
            kind, a_mat, b_mat, x, plan, explore, box, inv_hk, lam, offset, params, r_inv,
            u_max, fractions, durations, ints)
    return plan, states, steps, durations_index, actions
