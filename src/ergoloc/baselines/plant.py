"""Recognise the integrator robots the baseline controllers can drive.

The baselines of paper Sec. VII-C are written for the double integrator
``x = [p, v]``, ``x_dot = [v, u]`` (``p, v, u`` of length ``v``), and, where it
makes sense, for the single integrator ``x = p``, ``x_dot = u``.  Rather than
trusting class names, :func:`integrator_plant` checks the control-affine
structure ``f(x, u) = g(x) + h(x) u`` of any ``ergoloc.dynamics`` object at a
few fixed probe states:

- single integrator: ``n_state = n_control = v``, ``g(x) = 0``, ``h(x) = I``;
- double integrator: ``n_state = 2 v``, ``n_control = v``,
  ``g(x) = [x[v:], 0]``, ``h(x) = [[0], [I]]``;

with the explored coordinates ``explore_index = [0, ..., v-1]`` (positions
first) in both cases.  Anything else (e.g. a unicycle) raises ``ValueError``.

Recommended import::

    from ergoloc.baselines.plant import IntegratorPlant, integrator_plant
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ergoloc.validation import check_array, check_positive_array


@dataclass(frozen=True)
class IntegratorPlant:
    """An integrator robot as seen by a baseline controller.

    Attributes
    ----------
    order : int
        1 for the single integrator (``u`` is the velocity), 2 for the double
        integrator (``u`` is the acceleration).
    dim : int
        Number of explored coordinates ``v``.
    u_max : ndarray, shape (v,)
        Actuator limits ``|u_i| <= u_max[i]`` (velocity or acceleration units).
    """

    order: int
    dim: int
    u_max: np.ndarray

    @property
    def n_state(self) -> int:
        """Length of the state vector, ``order * dim``."""
        return self.order * self.dim

    def position(self, x: np.ndarray) -> np.ndarray:
        """Explored coordinates ``x[:v]`` of a state ``x`` (shape ``(n,)``)."""
        return x[: self.dim]

    def velocity(self, x: np.ndarray) -> np.ndarray:
        """Velocity ``x[v:]`` of a double-integrator state (zeros for order 1)."""
        if self.order == 1:
            return np.zeros(self.dim)
        return x[self.dim :]

    def check_state(self, x, name: str = "x") -> np.ndarray:
        """Return ``x`` as a finite float array of shape ``(n,)`` or raise ``ValueError``."""
        return check_array(name, x, (self.n_state,))


def _probe_states(n: int) -> list[np.ndarray]:
    base = 0.1 * (1.0 + np.arange(n, dtype=float))
    return [np.zeros(n), base, -2.0 * base[::-1]]


def integrator_plant(dynamics) -> IntegratorPlant:
    """Classify ``dynamics`` as a single or double integrator.

    Parameters
    ----------
    dynamics : ergoloc.dynamics.ControlAffine
        Needs ``n_state``, ``n_control``, ``explore_index``, ``u_max (m,)``,
        ``drift(x) -> (n,)`` and ``control_matrix(x) -> (n, m)``.

    Returns
    -------
    IntegratorPlant

    Raises
    ------
    ValueError
        If the dynamics is neither integrator, explores other coordinates than
        the first ``v`` state entries, or has non-positive ``u_max``.
    """
    name = type(dynamics).__name__
    n = int(dynamics.n_state)
    m = int(dynamics.n_control)
    explore = np.asarray(dynamics.explore_index, dtype=int).reshape(-1)
    v = explore.size
    u_max = check_positive_array("u_max", np.asarray(dynamics.u_max, dtype=float).reshape(-1),
                                 (m,))
    if v == 0 or not np.array_equal(explore, np.arange(v)) or m != v:
        raise ValueError(f"dynamics: baselines drive single or double integrators with "
                         f"positions first, got {name}")
    if n == v:
        order = 1
    elif n == 2 * v:
        order = 2
    else:
        raise ValueError(f"dynamics: baselines drive single or double integrators only, "
                         f"got {name} with n_state={n}, n_control={m}")
    h_expected = np.eye(v) if order == 1 else np.vstack([np.zeros((v, v)), np.eye(v)])
    for x in _probe_states(n):
        g_expected = np.zeros(n) if order == 1 else np.concatenate([x[v:], np.zeros(v)])
        g = np.asarray(dynamics.drift(x), dtype=float)
        h = np.asarray(dynamics.control_matrix(x), dtype=float)
        if (g.shape != (n,) or h.shape != (n, m) or not np.allclose(g, g_expected)
                or not np.allclose(h, h_expected)):
            raise ValueError(f"dynamics: baselines drive single or double integrators only, "
                             f"got {name} whose drift/control matrix differ")
    return IntegratorPlant(order=order, dim=v, u_max=u_max)
