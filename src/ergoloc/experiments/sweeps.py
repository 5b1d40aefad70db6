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

from ergoloc.experiments.executors import check_jobs, run_tasks
from ergoloc.experiments.localize import localize
from ergoloc.experiments.metrics import wilson_interval
from ergoloc.experiments.robots import check_backend, check_simulated
from ergoloc.experiments.rundir import run_directory, write_csv, write_json
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.streams import sweep_generator
from ergoloc.models import GridModel
from ergoloc.validation import check_integer
from ergoloc.world.environment import draw_contained_pose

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
        If :data:`MAX_DRAWS_PER_TRANSFORM` draws from the prior give no
        transform that keeps the objects inside W.
    """
    loc = scenario.require_localize()
    check_integer("n", n, 1)
    env = scenario.environment()
    out = []
    for _ in range(int(n)):
        theta = draw_contained_pose(env, scenario.domain.centre, loc.prior_lower,
                                    loc.prior_upper, loc.search_lower, loc.search_upper, rng,
                                    MAX_DRAWS_PER_TRANSFORM)
        if theta is None:
            raise ValueError(f"{scenario.source}: localize.prior_lower: the prior keeps every "
                             f"object inside the search space in too few draws ({len(out)} of "
                             f"{n} found)")
        out.append(theta)
    return np.asarray(out)


def with_theta(scenario: Scenario, theta) -> Scenario:
    """A copy of the scenario whose true transform is ``theta``."""
    loc = scenario.localize.model_copy(update={"theta": [float(v) for v in theta]})
    return scenario.model_copy(update={"localize": loc})


def _one(scenario: Scenario, model: GridModel, theta, seed: int) -> dict:
    return localize(with_theta(scenario, theta), model, seed=seed).metrics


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
    check_jobs(jobs)
    check_simulated(scenario, "sweep")
    check_backend(scenario.robot.backend)
    scenario = scenario.with_overrides(localize_duration=duration, particles=particles)
    thetas = draw_transforms(scenario, n, sweep_generator(seed))
    tasks = [dict(scenario=scenario, model=model, theta=th, seed=int(seed) + i)
             for i, th in enumerate(thetas)]
    runs = run_tasks(_one, tasks, jobs=jobs, progress=progress)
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


def write_sweep(result: dict, out, *, overwrite: bool = False) -> Path:
    """Write ``summary.json`` (summary and every run's metrics) and ``runs.csv``.

    ``overwrite`` replaces an existing, non-empty ``out`` (see
    :mod:`~ergoloc.experiments.rundir`).
    """
    runs = result["runs"]
    rows = [[r["seed"], *r["theta_true"], *r["theta_est"], r["translation_error"],
             r["rotation_error"], float(r["success"]),
             np.nan if r["time_to_converge_s"] is None else r["time_to_converge_s"]]
            for r in runs]
    with run_directory(out, overwrite=overwrite) as tmp:
        write_json(tmp / "summary.json", {"summary": result["summary"], "runs": runs})
        write_csv(tmp / "runs.csv",
                  ["seed", "tx", "ty", "phi", "tx_est", "ty_est", "phi_est",
                   "translation_error", "rotation_error", "success", "time_to_converge_s"],
                  rows)
    return Path(out)
