"""Benchmark of the two pipeline stages on the paper's scenario.

Measured on the bundled ``paper-2d`` scenario (seed 0, default settings):

- ``explore_wall_s``: wall time of stage 1 (60 s simulated) for each learner,
  with the scores it reached;
- ``stage2_iteration_ms``: one stage 2 iteration at 1000 particles
  (filter update with one reading, the filter's estimate, EID on the
  scenario's grid over W, phi_k by quadrature, one ergodic control step),
  median and p95 over the iterations of a 20 s run in which the EID is
  recomputed every step, and ``estimate_ms`` the estimate's own share
  (median and p95);
- ``demo_wall_s``: wall time of the demo pipeline (stage 1 then stage 2,
  60 s each, without writing figures).

Run: ``python benchmarks/bench_stages.py`` (prints one JSON object).
"""

from __future__ import annotations

import json
import time

import numpy as np

from ergoloc.ergodic import CosineBasis, ErgodicSAC
from ergoloc.experiments.explore import explore
from ergoloc.experiments.localize import localize
from ergoloc.experiments.scenario import load_scenario
from ergoloc.localization import ContactLikelihood, ParticleFilter, expected_information_grid

SCENARIO = "paper-2d"


def _explore_walls(scenario) -> dict:
    out = {}
    for learner in ("svm", "kernel", "gp"):
        result = explore(scenario, seed=0, learner=learner)
        m = result.metrics
        out[learner] = {"wall_s": round(m["wall_time_s"], 3), "auc": m["auc"],
                        "brier": m["brier"], "objects_found": m["objects_found"]}
    return out


def _stage2_iteration(scenario, model, seconds: float = 20.0) -> dict:
    loc = scenario.localize
    rng = np.random.default_rng(0)
    likelihood = ContactLikelihood(model)
    lower, upper = np.asarray(loc.search_lower), np.asarray(loc.search_upper)
    pf = ParticleFilter(likelihood, loc.prior_lower, loc.prior_upper, 1000, rng=rng,
                        search_box=(lower, upper))
    basis = CosineBasis(lower, upper, 10)
    dyn = scenario.dynamics()
    dt = scenario.robot.dt
    ctrl = ErgodicSAC(dyn, basis, dt)
    robot = scenario.kinematic_robot("localize", rng=np.random.default_rng(1))
    obs = robot.reset()
    ctrl.reset(obs.state)
    ctrl.set_target(basis.uniform_coefficients())
    shape = (loc.eid_grid, loc.eid_grid)
    times, estimate_times = [], []
    for _ in range(int(seconds / dt)):
        start = time.perf_counter()
        u = ctrl.control(obs.state)
        obs = robot.step(u, dt)
        pf.update(obs.sample_positions, obs.sample_readings)
        before = time.perf_counter()
        pf.estimate()
        estimate_times.append(time.perf_counter() - before)
        eid = expected_information_grid(likelihood, pf.particles, pf.weights, lower, upper,
                                        shape, rng=rng)
        ctrl.set_target(basis.coefficients_from_grid(eid))
        times.append(time.perf_counter() - start)
    ms, est = 1e3 * np.asarray(times), 1e3 * np.asarray(estimate_times)
    return {"median": round(float(np.median(ms)), 3), "p95": round(float(np.percentile(ms, 95)), 3),
            "estimate_ms": {"median": round(float(np.median(est)), 3),
                            "p95": round(float(np.percentile(est, 95)), 3)},
            "iterations": len(times), "eid_grid": list(shape)}


def main() -> dict:
    scenario = load_scenario(SCENARIO)
    walls = _explore_walls(scenario)
    start = time.perf_counter()
    stage1 = explore(scenario, seed=0)
    stage2 = localize(scenario, stage1.model, seed=0)
    demo = time.perf_counter() - start
    return {
        "scenario": scenario.name,
        "explore_wall_s": walls,
        "stage2_iteration_ms": _stage2_iteration(scenario, stage1.model),
        "demo_wall_s": round(demo, 3),
        "demo_stage_wall_s": {"explore": round(stage1.metrics["wall_time_s"], 3),
                              "localize": round(stage2.metrics["wall_time_s"], 3)},
        "demo_final_error": [stage2.metrics["translation_error"],
                             stage2.metrics["rotation_error"]],
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
