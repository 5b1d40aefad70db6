"""Both stages under injected faults on generated layouts (``[faults]``, issue acceptance).

Generated layouts 1000-1019 (kinematic robot, overlap sensor) with the
sensor's false-positive rate 0.05 and false-negative rate 0.2, and
``[faults] dropout = 0.1`` (a tenth of the samples lost, in both stages):
stage 1 for 60 s (the layout's learner), then stage 2 for 60 s with the
layout's particle filter; each layout's seed is its trial seed.  A layout
is localized when the final estimate is within 0.05 and 0.1 rad of the
true pose.  Target: at least 90 % localized.

Run: ``python benchmarks/bench_faults.py [LAYOUTS]`` (prints one JSON object, and
each layout's record to stderr as it goes).
"""

from __future__ import annotations

import json
import sys
import time

from ergoloc.experiments.explore import explore
from ergoloc.experiments.generate import GenerateOptions, generate_layout
from ergoloc.experiments.localize import localize
from ergoloc.experiments.scenario import scenario_from_dict

FIRST_SEED = 1000
DURATION = 60.0
FAULTS = {"dropout": 0.1}
OPTIONS = GenerateOptions(false_positive=0.05, false_negative=0.2,
                          explore_duration=DURATION, localize_duration=DURATION)
TARGET = 0.9


def layout_run(seed: int) -> dict:
    """Both stages on layout ``seed`` with the faults; the stage-2 metrics that matter."""
    data = generate_layout(seed, OPTIONS)
    data["faults"] = dict(FAULTS)
    scenario = scenario_from_dict(data, f"layout-{seed}")
    model = explore(scenario, seed=seed).model
    m = localize(scenario, model, seed=seed).metrics
    return {"seed": seed, "success": m["success"], "translation_error": m["translation_error"],
            "rotation_error": m["rotation_error"], "samples": m["samples"],
            "time_to_converge_s": m["time_to_converge_s"]}


def main(layouts: int = 20) -> dict:
    start = time.perf_counter()
    runs = []
    for i in range(layouts):
        runs.append(layout_run(FIRST_SEED + i))
        print(json.dumps(runs[-1]), file=sys.stderr, flush=True)  # progress
    localized = sum(r["success"] for r in runs)
    return {"layouts": layouts, "faults": FAULTS, "false_positive": 0.05,
            "false_negative": 0.2, "duration_s": DURATION, "localized": localized,
            "localized_fraction": localized / layouts, "target_fraction": TARGET,
            "meets_target": localized / layouts >= TARGET,
            "failed_seeds": [r["seed"] for r in runs if not r["success"]],
            "wall_time_s": time.perf_counter() - start, "runs": runs}


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 20), indent=1))
