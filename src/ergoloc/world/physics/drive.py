"""From a double-integrator command to a Sphero-like drive (paper Sec. VIII).

The controller assumes nothing but double-integrator dynamics in the plane,
``x_ddot = u`` with ``|u_i| <= u_max`` (paper Sec. VIII: "the only assumption
... is that the robot moves subject to the double integrator dynamics").  A
Sphero, though, is commanded by a *heading* and a *speed*, which its
internal differential drive tracks.  Two pieces bridge the gap:

:class:`VelocityCommand` turns ``u`` applied for ``dt`` into a desired planar
velocity ``v_d``:

- ``mode="integrate"`` (default): ``v_d <- v_d + u dt``, the double
  integrator's own velocity, driven open loop.  Smooth commands; when the
  robot is blocked, ``v_d`` keeps its value until ``u`` turns it.
- ``mode="feedback"``: ``v_d = v_hat + u dt`` from the estimated velocity
  ``v_hat``; the command follows the measured robot, so a blocked robot is
  commanded from rest, at the price of passing estimation noise through.

In both modes ``|v_d|`` is then limited to ``max_speed`` by scaling (the
robot's top speed; a physical limit, not input clipping).
:func:`heading_speed` splits ``v_d`` into ``(heading, speed)`` with heading
``atan2(v_y, v_x)`` counter-clockwise from +x; at zero speed the previous
heading is kept, as the robot does not turn without a reason.

:class:`SpheroDrive` is the internal drive of the simulated robot: the
carriage yaw ``psi`` slews towards the commanded heading at ``yaw_rate``; the
speed set-point along the carriage is ``s cos(psi_cmd - psi)`` clipped at 0
(no push while turning around); the drive tracks the set-point velocity
``v_t = s_eff (cos psi, sin psi)`` with a first-order response
``a = (v_t - v) / response_time`` limited to ``|a| <= max_accel``.  The
simulation realizes ``a`` as a rolling torque on the shell (see
``mujoco_robot``).

All lengths in this module are in whatever unit the caller uses
consistently (domain units for :class:`VelocityCommand`, metres for
:class:`SpheroDrive`).

Recommended import::

    from ergoloc.world.physics.drive import SpheroDrive, VelocityCommand, heading_speed
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ergoloc.validation import check_bounded, check_choice, check_positive

COMMAND_MODES = ("integrate", "feedback")


def limit_norm(v: np.ndarray, max_norm: float) -> np.ndarray:
    """Scale ``v`` down to ``|v| <= max_norm``; shape preserved."""
    n = float(np.linalg.norm(v))
    return v * (max_norm / n) if n > max_norm else v


def heading_speed(v, previous_heading: float = 0.0) -> tuple[float, float]:
    """Split a planar velocity into heading and speed.

    Parameters
    ----------
    v : array_like, shape (2,)
        Velocity (any length unit per second).
    previous_heading : float
        Heading (rad) returned when ``v`` is zero.

    Returns
    -------
    heading : float
        ``atan2(v_y, v_x)`` in ``[-pi, pi]``, counter-clockwise from +x.
    speed : float
        ``|v| >= 0``.
    """
    vx, vy = float(v[0]), float(v[1])
    speed = math.hypot(vx, vy)
    if speed == 0.0:
        return float(previous_heading), 0.0
    return math.atan2(vy, vx), speed


class VelocityCommand:
    """Desired velocity from double-integrator accelerations.

    Parameters
    ----------
    max_speed : float
        Top speed ``|v_d|`` (length unit / s), > 0.
    u_max : float
        Bound on every component of ``u`` (length unit / s^2), > 0;
        :meth:`update` raises on larger commands.
    mode : {"integrate", "feedback"}
        See the module docstring.
    """

    def __init__(self, max_speed: float, u_max: float, mode: str = "integrate"):
        self.max_speed = check_positive("max_speed", max_speed)
        self.u_max = check_positive("u_max", u_max)
        self.mode = check_choice("command_mode", mode, COMMAND_MODES)
        self.velocity = np.zeros(2)

    def reset(self) -> None:
        """Start again from rest."""
        self.velocity = np.zeros(2)

    def check_control(self, u) -> np.ndarray:
        """Validate a control: shape (2,), finite, ``|u_i| <= u_max``."""
        return check_bounded("u", u, self.u_max, "u_max", (2,))

    def update(self, u, dt: float, v_hat=None) -> np.ndarray:
        """Advance the command by ``u`` applied for ``dt`` seconds.

        Parameters
        ----------
        u : array_like, shape (2,)
            Acceleration command.
        dt : float
            Duration (s), > 0.
        v_hat : array_like, shape (2,), optional
            Estimated velocity; required in ``"feedback"`` mode.

        Returns
        -------
        ndarray, shape (2,)
            The desired velocity ``v_d`` to hold over the next ``dt``.
        """
        u = self.check_control(u)
        dt = check_positive("duration", dt)
        if self.mode == "feedback":
            if v_hat is None:
                raise ValueError("v_hat: required in 'feedback' command mode")
            base = np.asarray(v_hat, dtype=float)
        else:
            base = self.velocity
        self.velocity = limit_norm(base + u * dt, self.max_speed)
        return self.velocity.copy()


@dataclass(frozen=True)
class SpheroDrive:
    """Internal drive of a simulated Sphero SPRK (SI units).

    Attributes
    ----------
    max_speed : float
        Top speed of the speed set-point (m/s).  A SPRK+ reaches about 2 m/s;
        the default keeps the robot at the pace of the paper's experiment.
    max_accel : float
        Largest acceleration the drive produces on a flat floor (m/s^2).
    response_time : float
        Time constant of the speed loop (s).
    yaw_rate : float
        Fastest turn of the internal carriage (rad/s).
    """

    max_speed: float = 0.5
    max_accel: float = 2.0
    response_time: float = 0.15
    yaw_rate: float = 2.0 * math.pi

    def __post_init__(self):
        for name in ("max_speed", "max_accel", "response_time", "yaw_rate"):
            check_positive(f"drive.{name}", getattr(self, name))

    def slew_heading(self, psi: float, psi_cmd: float, dt: float) -> float:
        """Carriage yaw after turning towards ``psi_cmd`` for ``dt`` seconds (rad)."""
        err = (psi_cmd - psi + math.pi) % (2.0 * math.pi) - math.pi
        step = self.yaw_rate * dt
        return psi + max(-step, min(step, err))

    def acceleration(
        self, psi: float, psi_cmd: float, speed_cmd: float, vx: float, vy: float
    ) -> tuple[float, float]:
        """Acceleration the drive asks for (see the module docstring).

        Scalar arithmetic: this runs once per physics step.

        Parameters
        ----------
        psi : float
            Current carriage yaw (rad).
        psi_cmd : float
            Commanded heading (rad).
        speed_cmd : float
            Commanded speed (m/s), ``0 <= speed_cmd``.
        vx, vy : float
            Current planar velocity of the shell centre (m/s).

        Returns
        -------
        (a_x, a_y) : tuple of float
            Planar acceleration (m/s^2) with norm ``<= max_accel``.
        """
        s_eff = min(speed_cmd, self.max_speed) * max(0.0, math.cos(psi_cmd - psi))
        ax = (s_eff * math.cos(psi) - vx) / self.response_time
        ay = (s_eff * math.sin(psi) - vy) / self.response_time
        norm = math.hypot(ax, ay)
        if norm > self.max_accel:
            ax, ay = ax * self.max_accel / norm, ay * self.max_accel / norm
        return ax, ay
