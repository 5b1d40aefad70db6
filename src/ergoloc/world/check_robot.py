"""Does a robot keep the :class:`~ergoloc.world.robot.Robot` contract?  (A conformance check.)

:func:`check_robot` is to a robot backend what gymnasium's environment
checker is to an environment: it drives a freshly built robot through a
short run with a fixed control and checks what every caller of the
interface relies on:

- the interface: a :class:`~ergoloc.world.robot.RobotDescription` and a
  :class:`~ergoloc.world.robot.RunRecord` (its ``log`` a dict of arrays);
- every :class:`~ergoloc.world.robot.Observation`: ``t`` a float, ``state``
  a finite float array ``(n,)`` and ``position`` one ``(v,)``, with ``n``
  and ``v`` the same throughout; ``sample_t`` ``(k,)``, ``sample_positions``
  ``(k, v)`` and ``sample_readings`` ``(k,)`` of integers in {0, 1}; the
  sample times increasing, after the previous observation and not after
  this one (a reset may report samples at ``t = 0``); ``info`` a dict;
- time: a reset starts at ``t = 0`` and a step advances ``t`` by its
  duration (within ``time_tolerance``);
- repeatability: for a simulated robot (not ``description.hardware``), a
  second run after ``reset(seed)`` repeats the first bit for bit, its run
  record's log included;
- misuse: a step before the first reset raises
  :class:`~ergoloc.world.robot.RobotUsageError` ``"reset: ..."``; a control
  of the wrong shape or not finite raises ``ValueError`` ``"u: ..."``, a
  duration <= 0 one ``"duration: ..."``, and the robot steps on afterwards;
  ``close()`` may be called twice; ``reset`` and ``step`` after it raise
  ``RobotUsageError`` ``"close: ..."``.

Every broken rule is listed in one ``AssertionError``, one line each.

Recommended import::

    from ergoloc.world.check_robot import check_robot
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ergoloc.validation import check_integer, check_non_negative, check_positive
from ergoloc.world.robot import Observation, RobotDescription, RobotUsageError, RunRecord

_ARRAYS = ("state", "position", "sample_t", "sample_positions", "sample_readings")


def check_robot(robot, *, seed: int = 0, steps: int = 3, duration: float = 0.05,
                control=None, time_tolerance: float = 1e-6) -> None:
    """Check that a robot keeps the interface contract (see the module docstring).

    Parameters
    ----------
    robot : Robot
        Freshly built, never reset; it is closed at the end.
    seed : int
        Seed of both resets.
    steps : int
        Steps of each run, >= 1.
    duration : float
        Seconds of each step, > 0 (a multiple of the MuJoCo robot's physics
        step).
    control : array_like, shape (m,), optional
        The control of every step, within the robot's bounds; zeros by
        default.
    time_tolerance : float
        Allowed difference (s, >= 0) between a step's duration and the time
        it advanced ``t`` by (a real robot's clock overruns a little).

    Raises
    ------
    AssertionError
        ``"check_robot: <Class> breaks <n> rule(s):"`` and one line per
        broken rule.
    """
    steps = check_integer("steps", steps, 1)
    duration = check_positive("duration", duration)
    tolerance = check_non_negative("time_tolerance", time_tolerance)
    problems: list[str] = []
    try:
        description = robot.description
    except AttributeError:
        description = None
    if not isinstance(description, RobotDescription):
        problems.append(f"description: must be a RobotDescription, got "
                        f"{type(description).__name__}")
        _report(robot, problems)
    m = description.n_control
    u = np.zeros(m) if control is None else np.asarray(control, dtype=float)
    _expect(problems, "step before reset()", RobotUsageError, "reset:",
            lambda: robot.step(u, duration))
    run = _Run(robot, u, duration, tolerance, problems)
    first = run.trace(seed, steps)
    if first is not None and not description.hardware:
        second = run.trace(seed, steps)
        if second is not None and not _same(first, second):
            problems.append(f"reset(seed={seed}): a second run differs from the first "
                            "(a simulated robot must repeat bit for bit)")
    if first is not None:
        _check_misuse(robot, u, duration, problems)
    _check_close(robot, u, duration, problems)
    _report(robot, problems)


def _report(robot, problems: list[str]) -> None:
    if problems:
        lines = "\n".join(f"- {p}" for p in problems)
        raise AssertionError(f"check_robot: {type(robot).__name__} breaks {len(problems)} "
                             f"rule(s):\n{lines}")


def _expect(problems: list[str], what: str, error: type, prefix: str,
            call: Callable[[], object]) -> bool:
    """Whether ``call`` raised ``error`` with a one-line message starting with ``prefix``."""
    try:
        call()
    except error as err:
        message = str(err)
        if message.startswith(prefix) and "\n" not in message:
            return True
        problems.append(f"{what}: message must be one line starting {prefix!r}, got "
                        f"{message!r}")
        return False
    except Exception as err:
        problems.append(f"{what}: must raise {error.__name__} {prefix!r}, raised "
                        f"{type(err).__name__}: {err}")
        return False
    problems.append(f"{what}: must raise {error.__name__} {prefix!r}, raised nothing")
    return False


class _Run:
    """Runs of one robot: reset with a seed, then steps, checking every observation."""

    def __init__(self, robot, u: np.ndarray, duration: float, tolerance: float,
                 problems: list[str]):
        self.robot, self.u, self.duration = robot, u, duration
        self.tolerance = tolerance
        self.problems = problems
        self.sizes: tuple[int, int] | None = None

    def trace(self, seed: int, steps: int) -> list | None:
        """The observations and the run record's log of one run; None if it broke off."""
        obs = self._call(f"reset(seed={seed})", lambda: self.robot.reset(seed=seed))
        if obs is None or not self._check(obs, f"reset(seed={seed})", 0.0, 0.0):
            return None
        trace = [obs]
        for i in range(1, steps + 1):
            t_before = obs.t
            obs = self._call(f"step {i}", lambda: self.robot.step(self.u, self.duration))
            if obs is None or not self._check(obs, f"step {i}", t_before,
                                              t_before + self.duration):
                return None
            trace.append(obs)
        record = self._call("run_record()", self.robot.run_record)
        if not isinstance(record, RunRecord) or not _is_log(record.log):
            self.problems.append(f"run_record(): must be a RunRecord with a dict of arrays as "
                                 f"its log, got {type(record).__name__}")
            return None
        return trace + [record.log]

    def _call(self, what: str, call: Callable[[], object]):
        try:
            return call()
        except Exception as err:
            self.problems.append(f"{what}: raised {type(err).__name__}: {err}")
            return None

    def _check(self, obs, what: str, t_before: float, t_after: float) -> bool:
        """Append what is wrong with ``obs``; whether the run can go on."""
        if not isinstance(obs, Observation):
            self.problems.append(f"{what}: must return an Observation, got {type(obs).__name__}")
            return False
        found = _observation_problems(obs, self.sizes)
        if not found:
            self.sizes = (obs.state.size, obs.position.size)
            found = _time_problems(obs, t_before, t_after, self.tolerance)
        self.problems.extend(f"{what}: {p}" for p in found)
        return not found


def _observation_problems(obs: Observation, sizes: tuple[int, int] | None) -> list[str]:
    """Types and shapes of an observation, against the sizes ``(n, v)`` seen before."""
    if not isinstance(obs.t, float):
        return [f"t: must be a float, got {type(obs.t).__name__}"]
    if not isinstance(obs.info, dict):
        return [f"info: must be a dict, got {type(obs.info).__name__}"]
    arrays = {name: getattr(obs, name) for name in _ARRAYS}
    wrong = [name for name, value in arrays.items() if not isinstance(value, np.ndarray)]
    if wrong:
        return [f"{name}: must be a numpy array, got {type(arrays[name]).__name__}"
                for name in wrong]
    state, position = arrays["state"], arrays["position"]
    if state.ndim != 1 or position.ndim != 1:
        return [f"state, position: must have shapes (n,) and (v,), got {state.shape} and "
                f"{position.shape}"]
    n, v = sizes or (state.size, position.size)
    k = arrays["sample_t"].shape[0] if arrays["sample_t"].ndim == 1 else -1
    expected = {"state": (n,), "position": (v,), "sample_t": (k,),
                "sample_positions": (k, v), "sample_readings": (k,)}
    found = [f"{name}: must have shape {shape}, got {arrays[name].shape}"
             for name, shape in expected.items() if arrays[name].shape != shape]
    for name in ("state", "position", "sample_t", "sample_positions"):
        value = arrays[name]
        if not (np.issubdtype(value.dtype, np.floating) and np.all(np.isfinite(value))):
            found.append(f"{name}: must be finite floats, got dtype {value.dtype}")
    readings = arrays["sample_readings"]
    if not (np.issubdtype(readings.dtype, np.integer) and np.all(np.isin(readings, (0, 1)))):
        found.append(f"sample_readings: must be integers in {{0, 1}}, got {readings.tolist()}")
    return found


def _time_problems(obs: Observation, t_before: float, t_after: float,
                   tolerance: float) -> list[str]:
    """``t`` at the expected time; the sample times increasing within ``(t_before, t]``."""
    found = []
    if abs(obs.t - t_after) > tolerance:
        found.append(f"t: must be {t_after:g} (the previous t plus the duration), got {obs.t!r}")
    times = obs.sample_t
    first = -tolerance if t_after == 0.0 else t_before
    if times.size and (np.any(np.diff(times) <= 0) or times[0] <= first
                       or times[-1] > obs.t + tolerance):
        found.append(f"sample_t: must increase within ({t_before:g}, {obs.t:g}], got "
                     f"{times.tolist()}")
    return found


def _is_log(log) -> bool:
    return isinstance(log, dict) and all(isinstance(v, np.ndarray) for v in log.values())


def _same(first: list, second: list) -> bool:
    """Whether two traces (observations, then the log) are equal bit for bit."""
    *obs_a, log_a = first
    *obs_b, log_b = second
    if len(obs_a) != len(obs_b) or log_a.keys() != log_b.keys():
        return False
    same_obs = all(a.t == b.t and a.info == b.info
                   and all(np.array_equal(getattr(a, f), getattr(b, f)) for f in _ARRAYS)
                   for a, b in zip(obs_a, obs_b, strict=True))
    return same_obs and all(np.array_equal(log_a[key], log_b[key]) for key in log_a)


def _check_misuse(robot, u: np.ndarray, duration: float, problems: list[str]) -> None:
    """Bad controls and durations raise one-line errors naming the field; the robot goes on."""
    bad = [("a control of the wrong shape", np.zeros(u.size + 1), duration, "u:"),
           ("a non-finite control", np.full(u.size, np.nan), duration, "u:"),
           ("a zero duration", u, 0.0, "duration:"),
           ("a negative duration", u, -duration, "duration:")]
    for what, control, seconds, prefix in bad:
        _expect(problems, f"step with {what}", ValueError, prefix,
                lambda c=control, s=seconds: robot.step(c, s))
    try:
        robot.step(u, duration)
    except Exception as err:
        problems.append(f"step after a refused call: must go on, raised {type(err).__name__}: "
                        f"{err}")


def _check_close(robot, u: np.ndarray, duration: float, problems: list[str]) -> None:
    """``close`` twice, then ``reset`` and ``step`` refused; the run record still there."""
    for i in (1, 2):
        try:
            robot.close()
        except Exception as err:
            problems.append(f"close() #{i}: raised {type(err).__name__}: {err}")
    _expect(problems, "step after close()", RobotUsageError, "close:",
            lambda: robot.step(u, duration))
    _expect(problems, "reset after close()", RobotUsageError, "close:", robot.reset)
    try:
        record = robot.run_record()
    except Exception as err:
        problems.append(f"run_record() after close(): raised {type(err).__name__}: {err}")
        return
    if not isinstance(record, RunRecord):
        problems.append(f"run_record() after close(): must be a RunRecord, got "
                        f"{type(record).__name__}")
