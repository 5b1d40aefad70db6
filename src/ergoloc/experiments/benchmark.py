"""Both stages measured on many generated layouts (``ergoloc benchmark``).

:func:`benchmark` generates layouts ``seed .. seed + n - 1``
(:mod:`ergoloc.experiments.generate`) and runs one trial on each with the
layout seed as the trial seed: stage 1, then stage 2 with the model just
learned.  With several controllers every controller explores in stage 1,
and in stage 2 every controller localizes with the model of the *ergodic*
stage 1 on that layout (as :mod:`ergoloc.experiments.compare` does), so
stage-2 differences come from stage 2 alone.

Every unsuccessful stage-2 run is classified (:func:`classify_failure`):
``search`` when the true pose explains the whole history better than the
estimate by more than :data:`SEARCH_MARGIN` nats (the filter missed a better
pose), ``model`` otherwise (the learned model prefers the wrong pose), and
``error`` for a run that raised.  Controllers are compared on the same
layouts with paired tests (:func:`~ergoloc.experiments.metrics.paired_tests`).

A trial depends only on its layout seed and the options, so serial, joblib
and Dask runs give the same tables.

Recommended import::

    from ergoloc.experiments.benchmark import benchmark, write_benchmark
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ergoloc.experiments.controllers import check_controllers
from ergoloc.experiments.executors import check_jobs, run_tasks
from ergoloc.experiments.generate import GenerateOptions, generate
from ergoloc.experiments.metrics import (
    SUCCESS_TOLERANCE,
    describe_paired,
    paired_tests,
    wilson_interval,
)
from ergoloc.experiments.robots import check_backend
from ergoloc.experiments.rundir import run_directory, write_json
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.trials import STAGES, run_trial
from ergoloc.validation import check_choice, check_integer
from ergoloc.viz import plot_error_vs_time, plot_layout_gallery, plot_localization_snapshots
from ergoloc.world.transform import apply

#: A failed run is a search failure when the truth beats the estimate by more than this (nats).
SEARCH_MARGIN = 3.0
#: Failure kinds of a run.
FAILURES = ("none", "search", "model", "error")
#: Columns of ``trials.csv``.
COLUMNS = ("layout", "controller", "seed", "tx", "ty", "phi", "tx_est", "ty_est", "phi_est",
           "translation_error", "rotation_error", "success", "failure", "auc", "brier",
           "objects_found", "objects_total", "contacts", "time_to_converge_s",
           "time_to_recover_s", "change_points", "history_ll_true", "history_ll_estimate",
           "history_ll_best", "mode_success", "mean_success",
           "explore_longest_stall_s", "localize_longest_stall_s", "escapes",
           "explore_wall_time_s", "wall_time_s", "error")
#: Localization figures are drawn for this many of the worst runs.
WORST_RUNS = 4


def classify_failure(success: bool | None, history_ll_true: float | None,
                     history_ll_estimate: float | None, error: str | None = None) -> str:
    """``"none"``, ``"search"``, ``"model"`` or ``"error"`` for one run.

    Parameters
    ----------
    success : bool or None
        Stage-2 success; None for a run without stage 2.
    history_ll_true, history_ll_estimate : float or None
        History log-likelihood of the true pose and of the estimate.
    error : str, optional
        The message of a run that raised.
    """
    if error:
        return "error"
    if success is None or success:
        return "none"
    if history_ll_true is None or history_ll_estimate is None:
        return "model"
    gap = history_ll_true - history_ll_estimate
    return "search" if gap > SEARCH_MARGIN else "model"


def benchmark_trial(scenario: Scenario, seed: int, stage: str,
                    controllers: tuple[str, ...]) -> dict:
    """One layout's trial (with the figure panels), tagged with the layout's name."""
    return {"layout": scenario.name, **run_trial(scenario, seed, stage, controllers,
                                                 panels=True)}


def _nan(value) -> float:
    return math.nan if value is None else float(value)


def _within_tolerance(errors) -> float:
    """1.0 if errors ``(translation, rotation)`` are within the success tolerance, 0.0 if
    not, nan without errors."""
    if errors is None:
        return math.nan
    return float(errors[0] <= SUCCESS_TOLERANCE[0] and errors[1] <= SUCCESS_TOLERANCE[1])


def _rows_of(trial: dict, scenario: Scenario, controllers) -> list[dict]:
    """One ``trials.csv`` row per controller of a layout's trial."""
    runs = {(r["stage"], r["controller"]): r for r in trial["rows"]}
    theta = scenario.localize.final_theta
    rows = []
    for name in controllers:
        e = runs.get(("explore", name), {})
        lo = runs.get(("localize", name), {})
        error = e.get("error") or lo.get("error") or ""
        est = lo.get("theta_est", [None] * 3)
        success = bool(lo["success"]) if "theta_est" in lo else None
        mode, mean = lo.get("mode_errors"), lo.get("mean_errors")
        rows.append({
            "layout": trial["layout"], "controller": name, "seed": trial["seed"],
            "tx": theta[0], "ty": theta[1], "phi": theta[2],
            "tx_est": _nan(est[0]), "ty_est": _nan(est[1]), "phi_est": _nan(est[2]),
            "translation_error": _nan(lo.get("translation_error")),
            "rotation_error": _nan(lo.get("rotation_error")),
            "success": math.nan if success is None else float(success),
            "failure": classify_failure(success, lo.get("history_ll_true"),
                                        lo.get("history_ll_estimate"), error),
            "auc": _nan(e.get("auc")), "brier": _nan(e.get("brier")),
            "objects_found": _nan(e.get("objects_found")),
            "objects_total": _nan(e.get("objects_total")),
            "contacts": _nan(lo.get("contacts", e.get("contacts"))),
            "time_to_converge_s": _nan(lo.get("time_to_converge_s")),
            "time_to_recover_s": _nan(lo.get("time_to_recover_s")),
            "change_points": _nan(len(lo["change_points"]) if "change_points" in lo else None),
            "history_ll_true": _nan(lo.get("history_ll_true")),
            "history_ll_estimate": _nan(lo.get("history_ll_estimate")),
            "history_ll_best": _nan(lo.get("history_ll_best")),
            "mode_success": _within_tolerance(mode),
            "mean_success": _within_tolerance(mean),
            "explore_longest_stall_s": _nan(e.get("longest_stall_s")),
            "localize_longest_stall_s": _nan(lo.get("longest_stall_s")),
            "escapes": _nan(None if not (e or lo) else
                            e.get("escapes", 0) + lo.get("escapes", 0)),
            "explore_wall_time_s": _nan(e.get("wall_time_s")),
            "wall_time_s": _nan(lo.get("wall_time_s")),
            "error": error,
        })
    return rows


def benchmark(*, layouts: int, seed: int = 1000, stage: str = "both",
              controllers: tuple[str, ...] = ("ergodic",), options: GenerateOptions | None = None,
              jobs: int = 1, dask_scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> dict:
    """Run the benchmark and return its rows, summary and raw trials.

    Parameters
    ----------
    layouts : int >= 1
        Number of layouts, seeds ``seed .. seed + layouts - 1``.
    seed : int >= 0
        First layout seed (tune below 1000, report from 1000 on).
    stage : {"explore", "localize", "both"}
    controllers : tuple of str
        The first is the one ``success_rate`` at the top of the summary refers to.
    options : GenerateOptions, optional
    jobs, dask_scheduler, progress
        As in :func:`~ergoloc.experiments.executors.run_tasks`.

    Returns
    -------
    dict
        ``rows`` (one dict per layout and controller, :data:`COLUMNS`),
        ``summary`` (see :func:`summarize`), ``trials`` and ``scenarios``
        (the generated scenarios, by layout name).
    """
    check_integer("layouts", layouts, 1)
    check_integer("seed", seed, 0)
    check_choice("stage", stage, STAGES)
    controllers = check_controllers(controllers)
    check_jobs(jobs)
    options = GenerateOptions() if options is None else options
    check_backend(options.backend)
    made = [generate(k, options) for k in range(int(seed), int(seed) + int(layouts))]
    scenarios = {sc.name: sc for sc, _ in made}
    tasks = [dict(scenario=sc, seed=int(seed) + i, stage=stage, controllers=tuple(controllers))
             for i, (sc, _) in enumerate(made)]
    trials = run_tasks(benchmark_trial, tasks, jobs=jobs, dask_scheduler=dask_scheduler,
                       progress=progress)
    rows = [row for t in trials for row in _rows_of(t, scenarios[t["layout"]], controllers)]
    summary = summarize(rows, controllers, stage, first_seed=int(seed), options=options,
                        durations={n: sc.localize.duration for n, sc in scenarios.items()})
    return {"rows": rows, "summary": summary, "trials": trials, "scenarios": scenarios,
            "texts": {sc.name: text for sc, text in made}}


def _median(values) -> float | None:
    vals = [v for v in values if not math.isnan(v)]
    return float(np.median(vals)) if vals else None


def _controller_summary(rows: list[dict], stage: str) -> dict:
    n = len(rows)
    kinds = {k: sum(r["failure"] == k for r in rows) for k in FAILURES[1:]}
    found = [r["objects_found"] for r in rows if not math.isnan(r["objects_found"])]
    out: dict = {"trials": n, "failures": kinds,
                 "auc_median": _median(r["auc"] for r in rows),
                 "objects_found_mean": float(np.mean(found)) if found else None,
                 "all_objects_found": sum(r["objects_found"] == r["objects_total"]
                                          for r in rows),
                 **_stall_summary(rows)}
    if stage == "explore":
        return out
    k = sum(r["success"] == 1.0 for r in rows)
    converged = [r["time_to_converge_s"] for r in rows if not math.isnan(r["time_to_converge_s"])]
    out.update({
        "successes": int(k), "success_rate": k / n if n else None,
        "success_interval": list(wilson_interval(int(k), n)),
        "translation_error_median": _median(r["translation_error"] for r in rows),
        "rotation_error_median": _median(r["rotation_error"] for r in rows),
        "time_to_converge_median_s": _median(converged), "converged": len(converged),
        "mode_successes": int(sum(r["mode_success"] == 1.0 for r in rows)),
        "mean_successes": int(sum(r["mean_success"] == 1.0 for r in rows)),
        **_recovery_summary(rows),
    })
    return out


def _recovery_summary(rows: list[dict]) -> dict:
    """After a moved world: runs that recovered, the median and longest time to recover."""
    recover = [r["time_to_recover_s"] for r in rows if not math.isnan(r["time_to_recover_s"])]
    return {"recovered": len(recover), "time_to_recover_median_s": _median(recover),
            "time_to_recover_max_s": max(recover) if recover else None}


def summarize(rows: list[dict], controllers, stage: str, *, first_seed: int,
              options: GenerateOptions, durations: dict[str, float]) -> dict:
    """Per-controller statistics, failures by kind and paired tests between controllers.

    Unsuccessful runs include those that raised.  Time to converge is the
    median over the runs that converged; for the paired Wilcoxon test a run
    that never converged counts at its run duration.
    """
    layouts = list(dict.fromkeys(r["layout"] for r in rows))
    per = {c: [r for r in rows if r["controller"] == c] for c in controllers}
    out: dict = {"layouts": len(layouts), "first_seed": first_seed,
                 "last_seed": first_seed + len(layouts) - 1, "stage": stage,
                 "controllers": list(controllers),
                 "generator": dataclasses.asdict(options),
                 "per_controller": {c: _controller_summary(rs, stage) for c, rs in per.items()}}
    first = out["per_controller"][controllers[0]]
    out["success_rate"] = first.get("success_rate")
    if stage != "explore":
        pairs = []
        for a, b in itertools.combinations(controllers, 2):
            ra, rb = per[a], per[b]

            def converge(r):
                t = r["time_to_converge_s"]
                return durations[r["layout"]] if math.isnan(t) else t

            tests = paired_tests([r["success"] == 1.0 for r in ra],
                                 [r["success"] == 1.0 for r in rb],
                                 [converge(r) for r in ra], [converge(r) for r in rb])
            pairs.append({"a": a, "b": b, **tests})
        out["paired"] = pairs
    out["failed_runs"] = [{k: r[k] for k in ("layout", "controller", "failure",
                                             "translation_error", "rotation_error",
                                             "history_ll_true", "history_ll_estimate", "error")}
                          for r in rows if r["failure"] != "none"]
    return out


def _fmt(value, spec: str = ".3f") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return format(value, spec)


def _stall_summary(rows: list[dict]) -> dict:
    """The longest stall of any run of either stage and how many runs stalled over 5 s."""
    stalls = [max((v for v in (r["explore_longest_stall_s"], r["localize_longest_stall_s"])
                   if not math.isnan(v)), default=math.nan) for r in rows]
    known = [v for v in stalls if not math.isnan(v)]
    return {"longest_stall_max_s": max(known) if known else None,
            "runs_stalled_over_5s": sum(v > 5.0 for v in known),
            "escapes_total": int(sum(r["escapes"] for r in rows if not math.isnan(r["escapes"])))}


def summary_markdown(summary: dict) -> str:
    """The benchmark summary as Markdown (the README pastes it)."""
    lines = [f"# Benchmark: layouts {summary['first_seed']}-{summary['last_seed']} "
             f"({summary['layouts']} layouts, stage {summary['stage']})", ""]
    per = summary["per_controller"]
    lines += ["| controller | success | 95 % Wilson | median errors (transl. / rot. rad) "
              "| time to converge (median s, n) | failures: search / model / error "
              "| stage-1 AUC (median) | all objects found |",
              "|---|---|---|---|---|---|---|---|"]
    for c, s in per.items():
        f = s["failures"]
        if "successes" in s:
            lo, hi = s["success_interval"]
            loc = (f"{s['successes']}/{s['trials']} | {lo:.2f}-{hi:.2f} | "
                   f"{_fmt(s['translation_error_median'], '.4f')} / "
                   f"{_fmt(s['rotation_error_median'], '.4f')} | "
                   f"{_fmt(s['time_to_converge_median_s'], '.1f')} ({s['converged']})")
        else:
            loc = "- | - | - | -"
        lines.append(f"| {c} | {loc} | {f['search']} / {f['model']} / {f['error']} | "
                     f"{_fmt(s['auc_median'])} | {s['all_objects_found']}/{s['trials']} |")
    lines.append("")
    lines += [f"- {c}: with the mean of the heaviest mode as estimate "
              f"{s['mode_successes']}/{s['trials']} succeed, with the weighted mean "
              f"{s['mean_successes']}/{s['trials']}"
              for c, s in per.items() if "mode_successes" in s]
    lines += [f"- {c}: {s['recovered']}/{s['trials']} recovered after the world's last move "
              f"(median {_fmt(s['time_to_recover_median_s'], '.1f')} s, longest "
              f"{_fmt(s['time_to_recover_max_s'], '.1f')} s)"
              for c, s in per.items() if "recovered" in s and summary["generator"]["move_times"]]
    lines += [f"- {c}: longest stall {_fmt(s['longest_stall_max_s'], '.1f')} s, "
              f"{s['runs_stalled_over_5s']} runs stalled over 5 s, {s['escapes_total']} escapes"
              for c, s in per.items() if s["longest_stall_max_s"] is not None]
    lines += [f"- {describe_paired(p['a'], p['b'], p)}" for p in summary.get("paired", [])]
    if summary["failed_runs"]:
        lines += ["", "Unsuccessful runs:", ""]
        for r in summary["failed_runs"]:
            gap = r["history_ll_true"] - r["history_ll_estimate"]
            lines.append(f"- {r['layout']} / {r['controller']}: {r['failure']}, errors "
                         f"{_fmt(r['translation_error'], '.3f')} / "
                         f"{_fmt(r['rotation_error'], '.3f')} rad, "
                         f"truth - estimate {_fmt(gap, '.1f')} nats"
                         + (f" ({r['error']})" if r["error"] else ""))
    lines.append("")
    return "\n".join(lines)


def _cell(value) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def write_benchmark(result: dict, out, *, figures: bool = True, overwrite: bool = False) -> Path:
    """Write ``layouts/``, ``trials.csv``, ``summary.json``, ``summary.md`` and the figures.

    ``overwrite`` replaces an existing, non-empty ``out`` (see
    :mod:`~ergoloc.experiments.rundir`).
    """
    rows, summary = result["rows"], result["summary"]
    with run_directory(out, overwrite=overwrite) as tmp:
        (tmp / "layouts").mkdir()
        for name, text in result["texts"].items():
            (tmp / "layouts" / f"{name}.toml").write_text(text)
        with open(tmp / "trials.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(COLUMNS)
            writer.writerows([_cell(r[c]) for c in COLUMNS] for r in rows)
        write_json(tmp / "summary.json", _json_safe(summary))
        (tmp / "summary.md").write_text(summary_markdown(summary))
        if figures and summary["stage"] != "explore":
            _gallery(result, tmp / "gallery.png")
            _worst_figures(result, tmp / "worst")
    return Path(out)


def _json_safe(value):
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def _estimate_outlines(scenario, row: dict) -> list:
    if math.isnan(row["tx_est"]):
        return []
    theta = [row["tx_est"], row["ty_est"], row["phi_est"]]
    return [apply(theta, o, scenario.domain.centre) for o in scenario.environment().outlines()]


def _final_outlines(scenario) -> list:
    """The true objects at the end of stage 2 (after the world's last move)."""
    return scenario.moved_environment(scenario.localize.final_theta).outlines()


def _gallery(result: dict, path: Path) -> None:
    first = result["summary"]["controllers"][0]
    panels = []
    for row in (r for r in result["rows"] if r["controller"] == first):
        scenario = result["scenarios"][row["layout"]]
        panels.append({"label": row["layout"],
                       "true_outlines": _final_outlines(scenario),
                       "estimate_outlines": _estimate_outlines(scenario, row),
                       "success": row["success"] == 1.0})
    s = result["summary"]
    loc = next(iter(result["scenarios"].values())).localize
    plot_layout_gallery(path, panels, loc.search_lower, loc.search_upper,
                        title=f"{first}: final estimates on layouts {s['first_seed']}-"
                              f"{s['last_seed']}")


def _badness(row: dict) -> float:
    if row["failure"] == "error":
        return math.inf
    return max(row["translation_error"] / SUCCESS_TOLERANCE[0],
               row["rotation_error"] / SUCCESS_TOLERANCE[1])


def _worst_figures(result: dict, folder: Path) -> None:
    rows = [r for r in result["rows"] if r["failure"] != "error"]
    if not rows:
        return
    folder.mkdir()
    trials = {t["layout"]: t for t in result["trials"]}
    for row in sorted(rows, key=_badness, reverse=True)[:WORST_RUNS]:
        scenario = result["scenarios"][row["layout"]]
        trial, name = trials[row["layout"]], row["controller"]
        panel = trial["panels"]["localize"][name]
        series = trial["series"][name]
        centre, outlines = scenario.domain.centre, scenario.environment().outlines()
        belief = [] if panel["particles"] is None else [
            [apply(th, o, centre) for o in outlines] for th in panel["particles"]]
        stem = f"{row['layout']}-{name}"
        plot_localization_snapshots(
            folder / f"{stem}-localization.png",
            [{"t": float(series["t"][-1]), "eid": panel["eid"], "belief_outlines": belief}],
            scenario.localize.search_lower, scenario.localize.search_upper,
            _final_outlines(scenario), panel["trajectory"], series["t"],
            title=f"{stem}: {row['failure']} failure" if row["failure"] != "none" else stem)
        plot_error_vs_time(folder / f"{stem}-errors.png", series["t"],
                           series["translation_error"], series["rotation_error"],
                           thresholds=SUCCESS_TOLERANCE,
                           moves=[m.at for m in scenario.localize.moves],
                           change_points=series["change_points"], title=f"{stem}: pose error")
