"""Point trackers shared by the waypoint baselines (EER, lawnmower).

A tracker turns ``(state, target point)`` into the control for the next
``dt``.  The double integrator uses :class:`~ergoloc.baselines.lqr.LQRTracker`.
The single integrator ``p_dot = u`` uses a proportional controller

    u = s * k_p (p* - p),    s = min(1, min_i u_max[i] / |k_p (p* - p)_i|),

i.e. the P command scaled down as a whole when it exceeds the speed limit, so
the robot moves on the straight line to the target at full speed and slows
down exponentially (rate ``k_p``) in the last ``u_max / k_p``.  Over one period
the exact update is ``e_{k+1} = (1 - s k_p dt) e_k``; ``0 < k_p dt <= 1`` keeps
it monotone (no overshoot), so larger gains are rejected.

Recommended import::

    from ergoloc.baselines.tracking import ProportionalTracker, make_tracker
"""

from __future__ import annotations

import numpy as np

from ergoloc.baselines.lqr import LQRTracker
from ergoloc.baselines.plant import IntegratorPlant
from ergoloc.validation import check_positive, check_positive_array

DEFAULT_GAIN = 5.0


class ProportionalTracker:
    """Speed-limited P controller for the single integrator.

    Parameters
    ----------
    dt : float
        Control period in seconds.
    dim : int
        Number of position coordinates ``v``.
    u_max : array_like, shape (dim,)
        Speed limit per axis (``|u_i| <= u_max[i]``).
    gain : float
        Proportional gain ``k_p`` in 1/s, with ``0 < gain * dt <= 1``.
    """

    def __init__(self, dt: float, dim: int, u_max, gain: float = DEFAULT_GAIN):
        self.dt = check_positive("dt", dt)
        self.gain = check_positive("gain", gain)
        if self.gain * self.dt > 1.0:
            raise ValueError(f"gain: must satisfy gain * dt <= 1 (no overshoot), got "
                             f"{self.gain} * {self.dt}")
        self.dim = int(dim)
        self.u_max = check_positive_array(
            "u_max", np.broadcast_to(np.asarray(u_max, dtype=float), (self.dim,)).copy())

    def control(self, x, target_position) -> np.ndarray:
        """Velocity command towards ``target_position``.

        Parameters
        ----------
        x : array_like, shape (dim,)
            Current position.
        target_position : array_like, shape (dim,)

        Returns
        -------
        u : ndarray, shape (dim,)
            ``|u_i| <= u_max[i]``.
        """
        x = np.asarray(x, dtype=float)
        target = np.asarray(target_position, dtype=float)
        if x.shape != (self.dim,) or target.shape != (self.dim,):
            raise ValueError(f"x: x and target_position must have shape ({self.dim},), got "
                             f"{x.shape} and {target.shape}")
        u = self.gain * (target - x)
        ratio = np.max(np.abs(u) / self.u_max)
        return u / ratio if ratio > 1.0 else u


def make_tracker(plant: IntegratorPlant, dt: float, Q=None, R=None,
                 gain: float | None = None) -> LQRTracker | ProportionalTracker:
    """The point tracker for ``plant``: LQR (double) or P controller (single).

    Parameters
    ----------
    plant : IntegratorPlant
    dt : float
        Control period in seconds.
    Q, R : array_like, optional
        LQR weights (double integrator only), see :class:`LQRTracker`.
    gain : float, optional
        P gain in 1/s (single integrator only), default 5.

    Raises
    ------
    ValueError
        If weights are given for the other kind of integrator.
    """
    if plant.order == 2:
        if gain is not None:
            raise ValueError("gain: applies to the single integrator only; use Q and R")
        return LQRTracker(dt, Q=Q, R=R, dim=plant.dim, u_max=plant.u_max)
    if Q is not None or R is not None:
        raise ValueError("Q: LQR weights apply to the double integrator only; use gain")
    return ProportionalTracker(dt, plant.dim, plant.u_max,
                               gain=DEFAULT_GAIN if gain is None else gain)
