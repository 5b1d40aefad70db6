"""The end-to-end demo: stage 1 then stage 2 on the paper's scenario.

Stage 1 explores a scenario, by default the bundled ``paper-2d`` (a circle,
a square and an oval, paper Sec. VII), and freezes the learned model; stage 2
localizes the moved environment with that model.  Outputs go to
``<out>/explore`` and ``<out>/localize`` plus ``<out>/summary.json``.  The
default directory is replaced when it holds a previous demo (nothing but
those three entries), only once the new one is complete; any other
existing, non-empty directory is refused unless ``overwrite`` is given.
With ``workers``, worker processes
(:mod:`~ergoloc.experiments.figure_workers`) draw stage 1's figures while
stage 2 runs and stage 2's animation while this process draws its plots.

Recommended import::

    from ergoloc.experiments.demo import run_demo
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ergoloc.experiments.choices import DEMO_OUT, DEMO_SCENARIO
from ergoloc.experiments.explore import explore, explore_figures, write_explore
from ergoloc.experiments.figure_workers import FigureWorkers
from ergoloc.experiments.localize import (
    localize,
    localize_animations,
    localize_plots,
    write_localize,
)
from ergoloc.experiments.robots import check_simulated
from ergoloc.experiments.rundir import check_target, run_directory, write_json
from ergoloc.experiments.scenario import load_scenario

#: What a demo directory holds; only such a directory is replaced without ``overwrite``.
DEMO_ENTRIES = frozenset({"explore", "localize", "summary.json"})


def _is_demo_directory(path: Path) -> bool:
    return path.is_dir() and {p.name for p in path.iterdir()} <= DEMO_ENTRIES


def run_demo(out=None, *, scenario=DEMO_SCENARIO, seed: int = 0, overwrite: bool = False,
             progress: Callable[[str, int, int], None] | None = None,
             workers: int = 0) -> dict:
    """Run both stages and write the demo directory.

    Parameters
    ----------
    out : path-like, optional
        Demo directory.  Default :data:`~ergoloc.experiments.choices.DEMO_OUT`,
        which is replaced when it holds a previous demo; any other existing,
        non-empty directory is refused unless ``overwrite``.  Missing parent
        directories are created.
    scenario : str or path-like
        A bundled scenario name or the path of a scenario TOML file.
    seed : int
    overwrite : bool
        Replace an existing, non-empty ``out``.
    progress : callable, optional
        ``progress(stage, step, steps)``.
    workers : int
        Processes that draw figures while this one goes on (>= 0; 0 draws
        everything here).  The command line passes
        :func:`~ergoloc.experiments.figure_workers.default_workers`; a script
        that passes more than 0 runs under ``if __name__ == "__main__":``
        (the workers import the main module again).

    Returns
    -------
    dict
        The summary written to ``summary.json``: the stage metrics.
    """
    loaded = load_scenario(scenario)
    check_simulated(loaded, "the demo")
    target = {"overwrite": overwrite,
              "replaceable": _is_demo_directory if out is None else None}
    out = Path(DEMO_OUT if out is None else out)
    check_target(out, **target)

    def stage_progress(stage: str):
        return None if progress is None else (lambda i, n: progress(stage, i, n))

    with run_directory(out, **target) as tmp, FigureWorkers(workers) as jobs:
        stage1 = explore(loaded, seed=seed, progress=stage_progress("explore"))
        write_explore(stage1, tmp / "explore", figures=False)
        jobs.submit(explore_figures, stage1, tmp / "explore")
        stage2 = localize(loaded, stage1.model, seed=seed, progress=stage_progress("localize"))
        write_localize(stage2, tmp / "localize", figures=False)
        jobs.submit(localize_animations, stage2, tmp / "localize")
        localize_plots(stage2, tmp / "localize")
        summary = {"scenario": loaded.name, "seed": int(seed), "explore": stage1.metrics,
                   "localize": stage2.metrics}
        write_json(tmp / "summary.json", summary)
        jobs.wait()
    return summary
