"""A one-hour simulated stage-2 run: memory, numerical health and time per step over time.

paper-2d (kinematic robot, 20 Hz overlap sensor, 1000 particles, ergodic
controller) localizes for ``DURATION`` simulated seconds with a model from a
60 s stage-1 run (SVM, seed 0); the run is stepped by hand so that every
simulated minute records:

- ``rss_mb``: the process's resident memory (``/proc/self/statm``);
- ``step_ms_median``: the median CPU time (``time.process_time``, all
  threads) of the minute's control steps, which, unlike wall time, does not
  depend on what else the machine runs; ``step_ms_mean`` its mean (which
  includes the periodic global searches and information densities);
  ``step_wall_ms_median`` the wall time;
- ``history_size``: distinct readings in the filter's compact history;
- ``finite``: whether the estimate, covariance and weights are all finite.

Summary: ``rss_growth_mb`` (last minute less the first), ``step_ms_ratio``
(median step time of the last ten minutes over that of minutes 2-11, the
first minute excluded as the filter converges), ``step_ms_mean_ratio`` (the
same of the means), ``nan_free`` and the final errors.  Flat means ratios
near 1 and a memory growth no larger than the run's own per-step records
(estimates and samples, kept for its output files: about 0.6 MB a minute at
20 Hz).

Run: ``OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/bench_long_run.py
[SECONDS]`` (default 3600; prints one JSON object, and each minute's record to
stderr as it goes).  On one thread the CPU time of a step is not inflated by
threads that wait for a busy machine.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
from _steps import rss_mb, timed_steps

from ergoloc.experiments.explore import explore
from ergoloc.experiments.localize_stepper import LocalizeStepper
from ergoloc.experiments.metrics import pose_errors
from ergoloc.experiments.scenario import load_scenario

DURATION = 3600.0
MINUTE = 60.0


def finite(stepper: LocalizeStepper) -> bool:
    """Whether the filter's estimate, covariance and weights are finite."""
    return bool(np.all(np.isfinite(stepper.estimate)) and np.all(np.isfinite(stepper.covariance))
                and np.all(np.isfinite(stepper.pf.weights)))


def long_run(duration: float) -> dict:
    scenario = load_scenario("paper-2d")
    model = explore(scenario, seed=0, duration=60.0).model
    stepper = LocalizeStepper(scenario, model, seed=0, duration=duration)
    minutes, step_times, step_walls = [], [], []
    start = time.perf_counter()
    for cpu, wall in timed_steps(stepper):
        step_times.append(cpu)
        step_walls.append(wall)
        if stepper.obs.t >= MINUTE * (len(minutes) + 1) - 1e-9 or stepper.done:
            trans, rot = pose_errors(stepper.estimate, scenario.localize.theta)
            minutes.append({"t": round(stepper.obs.t, 6), "rss_mb": rss_mb(),
                            "step_ms_median": 1e3 * float(np.median(step_times)),
                            "step_ms_mean": 1e3 * float(np.mean(step_times)),
                            "step_wall_ms_median": 1e3 * float(np.median(step_walls)),
                            "history_size": len(stepper.pf.history), "finite": finite(stepper),
                            "translation_error": float(trans), "rotation_error": float(rot)})
            print(json.dumps(minutes[-1]), file=sys.stderr, flush=True)  # progress
            step_times, step_walls = [], []
    stepper.close()
    return summary(minutes, time.perf_counter() - start)


def _early_late(minutes: list[dict], key: str) -> tuple[float, float]:
    values = [m[key] for m in minutes]
    return float(np.median(values[1:11] or values)), float(np.median(values[-10:]))


def summary(minutes: list[dict], wall: float) -> dict:
    early, late = _early_late(minutes, "step_ms_median")
    early_mean, late_mean = _early_late(minutes, "step_ms_mean")
    last = minutes[-1]
    return {"scenario": "paper-2d", "duration_s": last["t"], "wall_time_s": wall,
            "rss_growth_mb": last["rss_mb"] - minutes[0]["rss_mb"],
            "step_ms_early": early, "step_ms_late": late, "step_ms_ratio": late / early,
            "step_ms_mean_early": early_mean, "step_ms_mean_late": late_mean,
            "step_ms_mean_ratio": late_mean / early_mean,
            "nan_free": all(m["finite"] for m in minutes),
            "final_translation_error": last["translation_error"],
            "final_rotation_error": last["rotation_error"], "minutes": minutes}


def main(duration: float = DURATION) -> dict:
    return long_run(duration)


if __name__ == "__main__":
    print(json.dumps(main(float(sys.argv[1]) if len(sys.argv) > 1 else DURATION), indent=1))
