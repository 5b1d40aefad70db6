"""Bounded random-walk baseline controller.

An uninformed explorer with the same robot and input limits as the other
controllers.  A velocity reference follows a smooth random process:

    z_{k+1} = a z_k + sqrt(1 - a^2) xi_k,   xi_k ~ N(0, I),  a = exp(-dt / tau),
    v_ref = v_max * tanh(z),

an Ornstein-Uhlenbeck process ``z`` (stationary ``N(0, I)``, correlation time
``tau``) squashed so that ``|v_ref_i| < v_max``.  **Walls reflect**: when the
sensing point is within ``margin`` of a wall and ``z_i`` points outward,
``z_i`` changes sign, so the robot steers back inward and then wanders on.

- Single integrator: ``u = v_ref`` (``v_max <= u_max``, ``v_max dt <=
  margin``, so the robot never leaves the box).
- Double integrator: ``u = sat(k_v (v_ref - v))`` (velocity tracking with gain
  ``k_v``, actuator saturation ``|u_i| <= u_max[i]``), followed by a braking
  guard per axis: if under this ``u`` the position during the step, or the
  point where the robot would stop braking at ``u_max`` from the end of the
  step, lies beyond a wall, the robot brakes at ``u_max`` now instead.  Full
  braking keeps the stopping point fixed (the discretisation is exact), so a
  robot that starts inside the box able to stop before the walls (e.g. at
  rest) never leaves it.  Default ``v_max``: half the smallest box side per
  second.

Recommended import::

    from ergoloc.baselines.random_walk import RandomWalkController
"""

from __future__ import annotations

import numpy as np

from ergoloc.baselines.plant import integrator_plant
from ergoloc.validation import check_box, check_generator, check_positive

DEFAULT_CORRELATION_TIME = 1.0
DEFAULT_VELOCITY_GAIN = 4.0
DEFAULT_MARGIN_FRACTION = 0.05
DEFAULT_SPEED_FRACTION = 0.5


class RandomWalkController:
    """Random-heading velocity process with reflecting walls.

    Parameters
    ----------
    dynamics : ergoloc.dynamics.ControlAffine
        Single or double integrator.
    lower, upper : array_like, shape (v,)
        The box the robot must stay in.
    dt : float
        Control period in seconds.
    rng : numpy.random.Generator
        Source of the process noise.
    max_speed : float, optional
        ``v_max`` in domain units per second.  Default: the speed limit
        ``min(u_max)`` for the single integrator; half the smallest box side
        per second for the double integrator.
    correlation_time : float
        ``tau`` of the OU process in seconds (default 1).
    velocity_gain : float
        ``k_v`` in 1/s of the double integrator's velocity loop, with
        ``k_v dt <= 1`` (default 4).
    margin : float, optional
        Distance from a wall at which the process reflects; default 5 % of the
        smallest box side.
    """

    def __init__(self, dynamics, lower, upper, dt: float, rng: np.random.Generator,
                 max_speed: float | None = None,
                 correlation_time: float = DEFAULT_CORRELATION_TIME,
                 velocity_gain: float = DEFAULT_VELOCITY_GAIN, margin: float | None = None):
        self.plant = integrator_plant(dynamics)
        self.lower, self.upper = check_box(lower, upper, names="bounds", dim=self.plant.dim)
        self.dt = check_positive("dt", dt)
        self.rng = check_generator("rng", rng)
        side = float(np.min(self.upper - self.lower))
        u_max = self.plant.u_max
        if max_speed is None:
            max_speed = u_max.min() if self.plant.order == 1 else DEFAULT_SPEED_FRACTION * side
        self.max_speed = check_positive("max_speed", max_speed)
        if self.plant.order == 1 and self.max_speed > u_max.min():
            raise ValueError(f"max_speed: must be <= the speed limit min(u_max) = "
                             f"{u_max.min()}, got {self.max_speed}")
        self.correlation_time = check_positive("correlation_time", correlation_time)
        self.velocity_gain = check_positive("velocity_gain", velocity_gain)
        if self.plant.order == 2 and self.velocity_gain * self.dt > 1.0:
            raise ValueError(f"velocity_gain: must satisfy velocity_gain * dt <= 1, got "
                             f"{self.velocity_gain} * {self.dt}")
        self.margin = check_positive("margin", DEFAULT_MARGIN_FRACTION * side if margin is None
                                     else margin)
        if self.margin >= side / 2:
            raise ValueError(f"margin: must be < half the smallest box side {side / 2}, "
                             f"got {self.margin}")
        if self.plant.order == 1 and self.max_speed * self.dt > self.margin:
            raise ValueError(f"margin: must be >= max_speed * dt = {self.max_speed * self.dt} "
                             f"so the robot cannot cross a wall in one step, got {self.margin}")
        self._decay = float(np.exp(-self.dt / self.correlation_time))
        self.t: float | None = None
        self.z: np.ndarray | None = None

    def reset(self, x0, t0: float = 0.0) -> None:
        """Start at state ``x0`` (shape ``(n,)``, position inside the box) and time ``t0``.

        The process restarts at ``z = 0`` (zero reference velocity).
        """
        x0 = self.plant.check_state(x0, "x0")
        p = self.plant.position(x0)
        if np.any(p < self.lower) or np.any(p > self.upper):
            raise ValueError(f"x0: position must lie inside the box, got {p.tolist()}")
        self.t = float(t0)
        self.z = np.zeros(self.plant.dim)

    def _brake_guard(self, p: np.ndarray, vel: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Replace ``u`` by full braking on axes where it would make a wall unavoidable."""
        u_max = self.plant.u_max
        dt = self.dt
        p_next = p + dt * vel + 0.5 * dt**2 * u
        v_next = vel + dt * u
        # Extremes over the step: the endpoints, the turning point if the velocity
        # changes sign, and the stopping point from the end state at full braking.
        turns = vel * v_next < 0
        turning = np.where(turns, p + vel * np.abs(vel) / (2.0 * np.abs(np.where(turns, u, 1.0))),
                           p_next)
        stop = p_next + v_next * np.abs(v_next) / (2.0 * u_max)
        reach_hi = np.maximum.reduce([p_next, turning, stop])
        reach_lo = np.minimum.reduce([p_next, turning, stop])
        out = u.copy()
        up = reach_hi > self.upper
        down = ~up & (reach_lo < self.lower)
        out[up] = -u_max[up]
        out[down] = u_max[down]
        return out

    def control(self, x) -> np.ndarray:
        """Control for the next ``dt``.

        Parameters
        ----------
        x : array_like, shape (n,)
            Current state.

        Returns
        -------
        u : ndarray, shape (m,)
            ``|u_i| <= u_max[i]``.
        """
        if self.t is None:
            raise RuntimeError("RandomWalkController: call reset(x0) before control(x)")
        x = self.plant.check_state(x)
        p = self.plant.position(x)
        a = self._decay
        self.z = a * self.z + np.sqrt(1.0 - a * a) * self.rng.standard_normal(self.plant.dim)
        outward = ((p - self.lower < self.margin) & (self.z < 0)) | (
            (self.upper - p < self.margin) & (self.z > 0))
        self.z[outward] = -self.z[outward]
        v_ref = self.max_speed * np.tanh(self.z)
        self.t += self.dt
        if self.plant.order == 1:
            return v_ref
        vel = self.plant.velocity(x)
        u = np.clip(self.velocity_gain * (v_ref - vel), -self.plant.u_max, self.plant.u_max)
        return self._brake_guard(p, vel, u)
