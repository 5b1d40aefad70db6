"""A robot that never stays stuck: stall detection and escape for collision sensing.

A robot that senses collisions cannot enter an object, but the controllers
of both stages plan with free-space dynamics (paper Sec. VIII: the rolling
robot is controlled "as if it were a double integrator").  When the ergodic
gradient points through an object, the controller keeps asking for motion
into it and the robot stays pressed against the object, typically in a
concave pocket, for the rest of the run.

:class:`EscapingRobot` wraps any :class:`ergoloc.world.robot.Robot` and
watches what the robot actually does against what it is asked to do:

- **Stall.**  Over the last ``window`` seconds the tracked position stayed
  within ``radius`` of where it was at the window's start, while the
  commanded controls asked for motion (their mean magnitude is at least
  ``min_effort`` of the bound).  A robot jostling between the walls of a
  pocket barely wider than itself moves more than ``radius`` within every
  short window and goes nowhere, so a second, slower test asks the same
  over ``slow_window`` seconds with ``slow_radius``.
- **Contact normal.**  The robot was pushing into the obstacle, so the
  obstacle lies along the mean commanded control of the window; the
  estimated outward normal ``n`` is its opposite.
- **Escape.**  The wrapper drives to two waypoints at full authority along
  its own PD law (``u`` along ``k_p (w - p) - k_d v``, scaled to the
  bound): first it backs away by ``backoff`` the way it came (towards the
  latest tracked position of the last ``2 slow_window`` seconds that far
  away, a path known to be free, which leads out of a pocket where ``n``
  may point at a wall), or along ``n`` if it has not come that far; then it
  slides along the tangent by ``slide``, so that the controller resumes from
  another point of the obstacle's boundary.  The slide keeps its side from
  one escape to the next, following the boundary as a bug algorithm does,
  and changes side when a slide is blocked.  Each leg ends when the
  waypoint is within ``radius`` or after ``leg_timeout`` seconds; a leg
  that comes no closer to its waypoint is blocked by a second obstacle (a
  wedge, the inside of a pocket) and tries other headings instead: the
  backing away first along ``n`` (when it set off the way it came), then
  at right angles to its own heading; the slide first back the way it
  came.  Turning does not restart a leg's clock, so an escape lasts at
  most two ``leg_timeout``.  The
  controller's controls are ignored meanwhile; its statistics still see the
  robot's real motion.

The wrapper changes only the controls; observations pass through, with
``info["escapes"]`` (escapes started since reset) and ``info["escaping"]``
added, and the description and run record are the wrapped robot's.  It
works on any backend whose state starts with the position and, for a
double integrator, continues with the velocity.

:func:`longest_stall` is the measure of the result: the longest time the
robot's centre stayed within a distance of where it was.

Recommended import::

    from ergoloc.world.escape import EscapeSettings, EscapingRobot, longest_stall
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ergoloc.validation import (
    InvalidValue,
    check_array,
    check_interval,
    check_positive,
    check_positive_array,
)
from ergoloc.world.robot import Observation, RobotWrapper

TURNS = tuple(np.radians([90, -90, 45, -45, 135, -135, 180]))
"""Headings a blocked backing-away leg tries in turn, relative to its own (rad)."""
SLIDE_TURNS = (math.pi, *TURNS[:-1])
"""Headings a blocked slide tries in turn: first back the way it came, which is free."""


def _turned(direction: np.ndarray, angle: float) -> np.ndarray:
    """``direction`` turned by ``angle`` in the plane (zero in other dimensions)."""
    if direction.size != 2:
        return np.zeros_like(direction)
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1]])


@dataclass(frozen=True)
class EscapeSettings:
    """When a robot counts as stalled and how it escapes (lengths in domain units).

    Parameters
    ----------
    window : float
        Seconds without progress before an escape starts.
    radius : float
        "Without progress": the position stays within this distance of the
        window's first position.  Also the tolerance of a waypoint.
    slow_window, slow_radius : float
        The slower test: no progress beyond ``slow_radius`` over
        ``slow_window`` seconds (at least ``window`` and ``radius``).  With
        the defaults no stall measured by :func:`longest_stall` with 3 cm
        reached 5 s on the generated layouts of the README's measurements.
    min_effort : float in (0, 1]
        Mean control magnitude over the window, as a fraction of the bound,
        that counts as asking for motion (a robot told to stay is not stalled).
    backoff : float
        Distance backed away along the estimated contact normal.
    slide : float
        Distance then travelled along the obstacle's tangent.
    leg_timeout : float
        Seconds at most per leg of an escape.
    blocked_time : float
        Progress towards the waypoint is watched from this many seconds
        into a leg; a leg that then comes less than half of ``radius``
        closer within ``blocked_time`` (so at the earliest twice this long
        into the leg) is blocked by a second obstacle and tries the
        headings of ``TURNS`` (``SLIDE_TURNS`` for the slide) in turn,
        within the leg's ``leg_timeout``.
    gains : tuple of float
        ``(k_p, k_d)`` of the waypoint law, 1/s^2 and 1/s (only their ratio
        and sign matter at full authority).
    """

    window: float = 1.0
    radius: float = 0.02
    slow_window: float = 3.0
    slow_radius: float = 0.03
    min_effort: float = 0.3
    backoff: float = 0.08
    slide: float = 0.15
    leg_timeout: float = 2.0
    blocked_time: float = 0.6
    gains: tuple[float, float] = (6.0, 4.0)

    def __post_init__(self):
        for name in ("window", "radius", "backoff", "slide", "leg_timeout", "blocked_time"):
            check_positive(f"escape.{name}", getattr(self, name))
        for slow, fast in (("slow_window", "window"), ("slow_radius", "radius")):
            value = check_positive(f"escape.{slow}", getattr(self, slow))
            least = getattr(self, fast)
            if value < least:
                raise InvalidValue(f"escape.{slow}", f"must be >= escape.{fast} = {least:g}, "
                                   f"got {value!r}")
        check_interval("escape.min_effort", self.min_effort, 0.0, 1.0, closed="right")
        check_positive_array("escape.gains", self.gains, (2,))


class EscapingRobot(RobotWrapper):
    """A robot that backs away and slides along an obstacle when it stops making progress.

    Parameters
    ----------
    robot : Robot
        Any backend; its state is ``[position]`` (an integrator commanded by
        velocity) or ``[position, velocity]`` (commanded by acceleration).
    u_max : float
        Bound on each control component; escape controls stay within it.
    settings : EscapeSettings, optional

    Attributes
    ----------
    escapes : int
        Escapes started since reset.
    """

    def __init__(self, robot, u_max: float, settings: EscapeSettings | None = None):
        super().__init__(robot)
        self.u_max = check_positive("u_max", u_max)
        self.settings = settings or EscapeSettings()
        self.escapes = 0
        #: (t, tracked position, controller's control or None) of the last 2 slow_window s.
        self._trail: list[tuple[float, np.ndarray, np.ndarray | None]] = []
        self._watch_from = 0.0
        self._legs: list[tuple[np.ndarray, float, tuple[float, ...]]] = []
        self._leg_start = 0.0
        self._leg_from = self._waypoint = np.zeros(0)
        self._turn = 0
        self._side = 1.0
        self._obs: Observation | None = None

    def reset(self, seed: int | None = None) -> Observation:
        """Reset the wrapped robot and forget every stall."""
        self._obs = super().reset(seed)
        self.escapes = 0
        self._legs = []
        self._trail = [(self._obs.t, np.asarray(self._obs.position, dtype=float), None)]
        self._watch_from = self._obs.t
        self._side = 1.0
        return self._annotated(self._obs)

    def step(self, u, duration: float) -> Observation:
        """Step the wrapped robot with ``u``, or with the escape control while escaping."""
        self._lifecycle.check_step()
        u = check_array("u", u, (self.description.n_control,))
        applied = self._escape_control(u) if self._legs else u
        self._obs = self.robot.step(applied, duration)
        self._remember_trail(u)
        if self._legs:
            self._advance_legs()
            if not self._legs:
                self._watch_from = self._obs.t
        else:
            self._watch()
        return self._annotated(self._obs)

    # ------------------------------------------------------------ internals
    def _annotated(self, obs: Observation) -> Observation:
        info = {**obs.info, "escapes": self.escapes, "escaping": bool(self._legs)}
        return dataclasses.replace(obs, info=info)

    def _watch(self) -> None:
        """Start an escape if either test shows a stall over the steps watched (those after
        the reset or the last escape)."""
        s = self.settings
        watched = [h for h in self._trail if h[0] > self._watch_from]
        for window, radius in ((s.window, s.radius), (s.slow_window, s.slow_radius)):
            push = self._stalled_push(watched, window, radius)
            if push is not None:
                self._start_escape(watched[-1][1], push / np.linalg.norm(push))
                return

    def _stalled_push(self, watched: list, window: float, radius: float) -> np.ndarray | None:
        """The mean control of the last ``window`` seconds of the ``watched`` steps if the
        robot stayed within ``radius`` meanwhile while asked to move, else None."""
        t = self._obs.t
        recent = [h for h in watched if h[0] >= t - window - 1e-9]
        if t - recent[0][0] < window - 1e-6:
            return None
        positions = np.array([p for _, p, _ in recent])
        if np.max(np.linalg.norm(positions - positions[0], axis=1)) > radius:
            return None
        push = np.mean([c for _, _, c in recent], axis=0)
        effort = np.mean([np.linalg.norm(c, ord=np.inf) for _, _, c in recent])
        if effort < self.settings.min_effort * self.u_max or not np.linalg.norm(push) > 0:
            return None
        return push

    def _remember_trail(self, u: np.ndarray) -> None:
        """Keep the positions and controls of the last ``2 slow_window`` seconds."""
        t = self._obs.t
        self._trail.append((t, np.asarray(self._obs.position, dtype=float), u))
        while self._trail[0][0] < t - 2.0 * self.settings.slow_window - 1e-9:
            self._trail.pop(0)

    def _came_from(self, position: np.ndarray) -> np.ndarray | None:
        """Unit vector towards the latest remembered position at least ``backoff`` away
        (the way the robot came, free), or None."""
        for _, p, _ in reversed(self._trail):
            d = p - position
            if np.linalg.norm(d) >= self.settings.backoff:
                return d / np.linalg.norm(d)
        return None

    def _start_escape(self, position: np.ndarray, inward: np.ndarray) -> None:
        s = self.settings
        away, turns = -inward, TURNS
        back = self._came_from(position)
        if back is not None and back.size == 2:
            # Back the way it came; blocked, first along the normal, then the usual turns.
            turns = (math.atan2(back[0] * away[1] - back[1] * away[0], back @ away), *TURNS)
            away = back
        tangent = _turned(inward, self._side * math.pi / 2)
        self._legs = [(away, s.backoff, turns), (tangent, s.slide, SLIDE_TURNS)]
        self._begin_leg(position)
        self.escapes += 1
        self._watch_from = math.inf

    def _begin_leg(self, position: np.ndarray, turn: int = 0) -> None:
        heading, distance, turns = self._legs[0]
        if turn:
            heading = _turned(heading, turns[turn - 1])
        else:
            self._leg_start = self._obs.t
        self._turn = turn
        self._leg_from = np.asarray(position, dtype=float)
        self._waypoint = self._leg_from + distance * heading
        self._progress: list[tuple[float, float]] = []

    def _advance_legs(self) -> None:
        """End the current leg when reached or timed out; turn it when blocked."""
        obs, s = self._obs, self.settings
        position = np.asarray(obs.position, dtype=float)
        elapsed = obs.t - self._leg_start
        if np.linalg.norm(position - self._waypoint) <= s.radius or elapsed >= s.leg_timeout:
            self._legs.pop(0)
            if self._legs:
                self._begin_leg(position)
        elif (elapsed >= s.blocked_time and self._turn < len(self._legs[0][2])
              and self._blocked(position)):
            if len(self._legs) == 1:
                self._side = -self._side
            self._begin_leg(position, self._turn + 1)

    def _blocked(self, position: np.ndarray) -> bool:
        """Whether the last ``blocked_time`` of the watched progress brought the robot
        no closer to the waypoint."""
        self._progress.append((self._obs.t, float(np.linalg.norm(position - self._waypoint))))
        then = [d for t, d in self._progress if t <= self._obs.t - self.settings.blocked_time]
        return bool(then) and then[-1] - self._progress[-1][1] < 0.5 * self.settings.radius

    def _escape_control(self, u: np.ndarray) -> np.ndarray:
        """Full-authority control along the PD law towards the current waypoint.

        ``c = k_p (w - p) - k_d v`` (``k_p (w - p)`` for a velocity-commanded
        robot) scaled so that its largest component is the bound: a backend
        that integrates the controls into a velocity set-point (the rolling
        robot's ``integrate`` mode) has kept pushing into the obstacle, and
        only the full bound unwinds that set-point within a leg.
        """
        obs = self._obs
        v = np.asarray(obs.position).size
        state = np.asarray(obs.state, dtype=float)
        k_p, k_d = self.settings.gains
        command = k_p * (self._waypoint - state[:v])
        if state.size >= 2 * v:
            command = command - k_d * state[v:2 * v]
        peak = float(np.max(np.abs(command)))
        if peak > 0:
            command = command * (self.u_max / peak)
        return command.reshape(u.shape)


def longest_stall(t, positions, radius: float, t_end: float | None = None) -> float:
    """The longest time the robot stayed within ``radius`` of where it was.

    For each sample ``i`` the stall lasts until the first later sample more
    than ``radius`` away (or ``t_end`` if there is none): a long gap between
    two samples counts in full, as a robot that reports readings by distance
    travelled reports nothing while it stands still.

    Parameters
    ----------
    t : array_like, shape (k,)
        Sample times, s, increasing.
    positions : array_like, shape (k, v)
        The robot's centre at those times.
    radius : float
        Distance, domain units.
    t_end : float, optional
        End of the run, s; default the last sample time.

    Returns
    -------
    float
        Seconds; 0 without samples.
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return 0.0
    p = np.asarray(positions, dtype=float).reshape(t.size, -1)
    end = float(t[-1] if t_end is None else t_end)
    best = 0.0
    for i in range(t.size):
        far = _first_far(p, i, radius)
        until = end if far is None else t[far]
        best = max(best, float(until - t[i]))
    return best


def _first_far(p: np.ndarray, i: int, radius: float) -> int | None:
    """Index of the first sample after ``i`` more than ``radius`` from sample ``i``.

    Scans forward in blocks that double in length, so that a run costs time
    in proportion to its samples times the stalls' lengths, not to its
    samples squared (a moving robot leaves within a few samples).
    """
    start, block = i + 1, 16
    while start < p.shape[0]:
        stop = min(start + block, p.shape[0])
        far = np.flatnonzero(np.linalg.norm(p[start:stop] - p[i], axis=1) > radius)
        if far.size:
            return start + int(far[0])
        start, block = stop, 2 * block
    return None
