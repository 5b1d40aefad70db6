"""Benchmark of the ``ergoloc demo`` command: whole-process wall time and where it goes.

Measured:

- ``command_wall_s``: the command ``python -m ergoloc demo`` as a whole
  process (both stages of ``paper-2d``, 60 s each, seed 0, figures and
  animations included, the worker process the command line uses), after one
  warm-up run (compiled kernels cached): median, minimum and maximum of
  :data:`RUNS` runs, against the 6 s target;
- ``phases_s``: one fresh process that runs the same calls one after the
  other, figures drawn in place: importing the pipeline, stage 1, stage 2,
  stage 1's figures, stage 2's plots and its animation.  With the worker,
  stage 1's figures and stage 2's animation overlap the main process's work.

Run: ``python benchmarks/bench_demo.py`` (prints one JSON object).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RUNS = 5
TARGET_S = 6.0


def _command(out: Path) -> float:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ergoloc", "demo", "--out", str(out), "--overwrite"],
                   check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def phases() -> dict:
    """Time the demo's calls one by one in this (fresh) process, figures drawn in place."""
    t0 = time.perf_counter()
    from ergoloc.experiments.explore import explore, explore_figures
    from ergoloc.experiments.localize import localize, localize_animations, localize_plots
    from ergoloc.experiments.scenario import load_scenario

    out = {"import": time.perf_counter() - t0}
    scenario = load_scenario("paper-2d")
    results: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        steps = [("stage1", lambda: explore(scenario, seed=0)),
                 ("stage2", lambda: localize(scenario, results["stage1"].model, seed=0)),
                 ("stage1_figures", lambda: explore_figures(results["stage1"], Path(tmp))),
                 ("stage2_plots", lambda: localize_plots(results["stage2"], Path(tmp))),
                 ("stage2_animation", lambda: localize_animations(results["stage2"],
                                                                  Path(tmp)))]
        for name, step in steps:
            start = time.perf_counter()
            results[name] = step()
            out[name] = time.perf_counter() - start
    return {k: round(v, 3) for k, v in out.items()}


def main() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        _command(out)  # warm-up: compiled kernels cached, files in the page cache
        walls = [_command(out) for _ in range(RUNS)]
    child = subprocess.run([sys.executable, __file__, "--phases"], check=True,
                           capture_output=True, text=True,
                           env={**os.environ, "MPLBACKEND": "Agg"})
    return {
        "benchmark": "demo",
        "runs": RUNS,
        "command_wall_s": {"median": round(float(np.median(walls)), 2),
                           "min": round(min(walls), 2), "max": round(max(walls), 2)},
        "target_s": TARGET_S,
        "meets_target": bool(np.median(walls) <= TARGET_S),
        "phases_s": json.loads(child.stdout),
    }


if __name__ == "__main__":
    print(json.dumps(phases() if sys.argv[1:] == ["--phases"] else main()))
