"""Sweeps: stage 2 over many true transforms drawn from the prior.

A single scenario fixes one true ``theta``; a method that is tuned on it may
fail elsewhere.  :func:`transform_sweep` draws transforms uniformly from the
scenario's prior, keeps those that leave every object inside the search
space W (rejection sampling), and localizes each with the same frozen model.
Run ``i`` uses trial seed ``seed + i``, so the sweep is reproducible and its
runs are independent of one another and of the executor.

Recommended import::

    from ergoloc.experiments.sweeps import draw_transforms, transform_sweep
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ergoloc.experiments.localize import localize
from ergoloc.experiments.metrics import wilson_interval
from ergoloc.experiments.rundir import run_directory, write_csv, write_json
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.streams import sweep_generator
from ergoloc.models import GridModel
from ergoloc.world.environment import MovedEnvironment

#: Most prior draws per accepted transform before giving up.
MAX_DRAWS_PER_TRANSFORM = 1000


def draw_transforms(scenario: Scenario, n: int, rng: np.random.Generator) -> np.ndarray:
    """Transforms from the uniform prior that keep every object inside W.

    Parameters
    ----------
    scenario : Scenario
        With a ``[localize]`` section.
    n : int >= 1
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (n, 3)

    Raises
    ------
    ValueError
        If the prior rarely keeps the objects inside W (fewer than one in
        :data:`MAX_DRAWS_PER_TRANSFORM` draws).
    """
    loc = scenario.localize
    if loc is None:
        raise ValueError(f"{scenario.source}: localize: the scenario has no [localize] section")
    if int(n) != n or n < 1:
        raise ValueError(f"n: must be an integer >= 1, got {n}")
    env = scenario.environment()
    centre = scenario.domain.centre
    lo, hi = np.asarray(loc.prior_lower), np.asarray(loc.prior_upper)
    w_lo, w_hi = np.asarray(loc.search_lower), np.asarray(loc.search_upper)
    out = []
    for _ in range(int(n) * MAX_DRAWS_PER_TRANSFORM):
        theta = lo + (hi - lo) * rng.random(3)
        b_lo, b_hi = MovedEnvironment(env, theta, centre).bounds()
        if np.all(b_lo >= w_lo) and np.all(b_hi <= w_hi):
            out.append(theta)
            if len(out) == n:
                return np.asarray(out)
    raise ValueError(f"{scenario.source}: localize.prior_lower: the prior keeps every object "
                     f"inside the search space in too few draws ({len(out)} of {n} found)")


def with_theta(scenario: Scenario, theta) -> Scenario:
    """A copy of the scenario whose true transform is ``theta``."""
    loc = scenario.localize.model_copy(update={"theta": [float(v) for v in theta]})
    return scenario.model_copy(update={"localize": loc})


def _one(scenario: Scenario, model: GridModel, theta, seed: int, duration, particles) -> dict:
    return localize(with_theta(scenario, theta), model, seed=seed, duration=duration,
                    particles=particles).metrics


def transform_sweep(scenario: Scenario, model: GridModel, *, n: int = 20, seed: int = 0,
                    duration: float | None = None, particles: int | None = None,
                    jobs: int = 1,
                    progress: Callable[[int, int], None] | None = None) -> dict:
    """Localize ``n`` transforms drawn from the prior with one model.

    Returns
    -------
    dict
        ``runs`` (the metrics of each run, with its ``theta_true``) and
        ``summary``: ``n``, ``successes``, ``success_rate``,
        ``success_interval`` (95 % Wilson), ``translation_error_median``,
        ``rotation_error_median``, ``time_to_converge_median_s`` (over the
        runs that converged) and ``converged``.
    """
    if int(jobs) != jobs or jobs < 1:
        raise ValueError(f"jobs: must be an integer >= 1, got {jobs}")
    thetas = draw_transforms(scenario, n, sweep_generator(seed))
    tasks = [(scenario, model, th, int(seed) + i, duration, particles)
             for i, th in enumerate(thetas)]
    if jobs == 1:
        runs = []
        for i, task in enumerate(tasks):
            runs.append(_one(*task))
            if progress is not None:
                progress(i + 1, len(tasks))
    else:
        from joblib import Parallel, delayed

        runs = []
        stream = Parallel(n_jobs=int(jobs), return_as="generator")(
            delayed(_one)(*task) for task in tasks)
        for i, metrics in enumerate(stream):
            runs.append(metrics)
            if progress is not None:
                progress(i + 1, len(tasks))
    k = sum(r["success"] for r in runs)
    converged = [r["time_to_converge_s"] for r in runs if r["time_to_converge_s"] is not None]
    summary = {
        "n": len(runs), "seed": int(seed), "successes": int(k), "success_rate": k / len(runs),
        "success_interval": list(wilson_interval(int(k), len(runs))),
        "translation_error_median": float(np.median([r["translation_error"] for r in runs])),
        "rotation_error_median": float(np.median([r["rotation_error"] for r in runs])),
        "time_to_converge_median_s": float(np.median(converged)) if converged else None,
        "converged": len(converged),
    }
    return {"summary": summary, "runs": runs}


def write_sweep(result: dict, out) -> Path:
    """Write ``summary.json`` (summary and every run's metrics) and ``runs.csv``."""
    runs = result["runs"]
    rows = [[r["seed"], *r["theta_true"], *r["theta_est"], r["translation_error"],
             r["rotation_error"], float(r["success"]),
             np.nan if r["time_to_converge_s"] is None else r["time_to_converge_s"]]
            for r in runs]
    with run_directory(out) as tmp:
        write_json(tmp / "summary.json", {"summary": result["summary"], "runs": runs})
        write_csv(tmp / "runs.csv",
                  ["seed", "tx", "ty", "phi", "tx_est", "ty_est", "phi_est",
                   "translation_error", "rotation_error", "success", "time_to_converge_s"],
                  rows)
    return Path(out)
