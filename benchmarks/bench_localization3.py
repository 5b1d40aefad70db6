"""Benchmark of stage 2 in 3-D: a 120 s SE(3) localization of paper-3d at 2000 particles.

Stage 1 (the scenario's own, seed 0, 120 s) learns the model first, untimed;
then stage 2 runs the scenario's ``[localize]`` section (120 s, 2000
particles, EID grid 24 per side) with the ergodic controller, seed 0.

Measured:

- ``wall_s``: wall time of the 120 s localization (one thread);
- ``eid_grid_24_ms``: one EID on the 24^3 grid over W (100 particle samples,
  mode mixture) under the final belief (median of 5);
- the final errors (translation, geodesic rotation angle), the time to
  converge and the filter's counts.

Run: ``python benchmarks/bench_localization3.py`` (prints one JSON object).
"""

from __future__ import annotations

import json
import time

import numpy as np

from ergoloc.experiments.explore import explore
from ergoloc.experiments.localize_stepper import LocalizeStepper
from ergoloc.experiments.metrics import pose_errors, success_tolerance, time_to_converge
from ergoloc.experiments.scenario import load_scenario
from ergoloc.experiments.threads import one_thread
from ergoloc.localization import expected_information_grid


@one_thread
def main() -> dict:
    scenario = load_scenario("paper-3d")
    model = explore(scenario, seed=0).model
    stepper = LocalizeStepper(scenario, model, seed=0)
    start = time.perf_counter()
    try:
        stepper.run()
    finally:
        stepper.close()
    wall = time.perf_counter() - start
    loc, pf = scenario.localize, stepper.pf
    rng = np.random.default_rng(0)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        expected_information_grid(stepper.likelihood, pf.particles, pf.weights,
                                  loc.search_lower, loc.search_upper, (loc.eid_grid,) * 3,
                                  rng=rng, mode_window=pf.settings.estimate_window)
        times.append(time.perf_counter() - t0)
    trans, rot = pose_errors(np.asarray(stepper.estimates), loc.theta)
    diag = pf.diagnostics()
    return {
        "benchmark": "localization3",
        "n_particles": pf.n_particles,
        "sim_s": stepper.duration,
        "wall_s": round(wall, 2),
        "eid_grid_24_ms": round(1e3 * float(np.median(times)), 1),
        "translation_error": round(float(trans[-1]), 4),
        "rotation_error": round(float(rot[-1]), 4),
        "time_to_converge_s": time_to_converge(np.asarray(stepper.times), trans, rot,
                                               *success_tolerance(3)),
        "contacts": int(stepper.readings.sum()),
        "history_size": diag["history_size"],
        "resamples": diag["resamples"],
        "collapse_recoveries": diag["collapse_recoveries"],
        "mh_acceptance": round(diag["mh_acceptance"], 3),
    }


if __name__ == "__main__":
    print(json.dumps(main()))
