"""Side-by-side comparison of controllers (paper Sec. VII-C, Fig. 6).

``compare`` runs :func:`~ergoloc.experiments.trials.run_trial` for seeds
``0 .. n-1`` serially, in a local process pool (joblib) or on an existing
Dask cluster, and summarizes per controller:

- stage 1: ROC AUC (median and interquartile range), Brier score (median),
  objects found (mean, and the number of trials that found every object);
- stage 2: success rate (final error <= 0.05 and <= 0.1 rad; 0.15 rad of
  geodesic angle in 3-D) with its 95 % Wilson interval, median final
  translation and rotation errors, median time to converge over the trials
  that converged, median contacts;
- for every pair of controllers whether their success intervals overlap (an
  overlap means the data do not separate them) and, since the controllers
  run on the same seeds, the paired tests of
  :func:`~ergoloc.experiments.metrics.paired_tests` (exact McNemar on
  success, Wilcoxon signed-rank on time to converge).

Trial results depend only on seed and settings, so the three executors give
identical summaries.

Recommended import::

    from ergoloc.experiments.compare import compare, summarize, write_compare
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ergoloc.experiments.controllers import CONTROLLERS, check_controllers
from ergoloc.experiments.executors import check_jobs, run_tasks
from ergoloc.experiments.metrics import (
    describe_paired,
    intervals_overlap,
    paired_tests,
    success_tolerance,
    wilson_interval,
)
from ergoloc.experiments.robots import check_backend, check_simulated
from ergoloc.experiments.rundir import run_directory, write_json
from ergoloc.experiments.scenario import load_scenario
from ergoloc.experiments.trials import STAGES, run_trial
from ergoloc.validation import check_choice, check_integer
from ergoloc.viz import plot_comparison_fig6, plot_median_error_bands
from ergoloc.world.transform import apply

#: Columns of ``trials.csv``.
TRIAL_COLUMNS = ("scenario", "stage", "controller", "seed", "auc", "iou", "brier",
                 "objects_found", "objects_total", "contacts", "tx_est", "ty_est", "phi_est",
                 "translation_error", "rotation_error", "success", "time_to_converge_s",
                 "longest_stall_s", "escapes", "wall_time_s", "error")
#: The columns of the final estimate ``theta_est`` of a localization run.
ESTIMATE_COLUMNS = ("tx_est", "ty_est", "phi_est")


def compare(scenario, *, seeds: int, stage: str = "both",
            controllers: tuple[str, ...] = CONTROLLERS, jobs: int = 1,
            dask_scheduler: str | None = None, explore_duration: float | None = None,
            localize_duration: float | None = None, particles: int | None = None,
            progress: Callable[[int, int], None] | None = None) -> dict:
    """Run a comparison and return its summary and raw results.

    Parameters
    ----------
    scenario : str or path-like
        A bundled scenario name or the path of a scenario TOML file; it is
        read once, the overrides are applied to it, and every trial (also on
        a remote worker) receives the resulting scenario.
    seeds : int >= 1
        Seeds ``0 .. seeds-1``.
    stage : {"explore", "localize", "both"}
    controllers : tuple of str
    jobs : int >= 1
        Local worker processes (joblib); ignored with ``dask_scheduler``.
    dask_scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``tcp://127.0.0.1:8786``.
    explore_duration, localize_duration, particles : optional
        Overrides, see :meth:`~ergoloc.experiments.scenario.Scenario.with_overrides`.
    progress : callable, optional
        ``progress(done, total)`` as trials finish.

    Returns
    -------
    dict
        ``summary`` (see :func:`summarize`), ``trials`` (per-seed results).
    """
    check_integer("seeds", seeds, 1)
    check_choice("stage", stage, STAGES)
    controllers = check_controllers(controllers)
    check_jobs(jobs)
    loaded = load_scenario(scenario)
    if stage != "explore":
        loaded.require_localize()
    check_simulated(loaded, "compare")
    check_backend(loaded.robot.backend)
    if loaded.localize is not None:
        loaded = loaded.with_overrides(localize_duration=localize_duration, particles=particles)
    loaded = loaded.with_overrides(explore_duration=explore_duration)
    tasks = [dict(scenario=loaded, seed=s, stage=stage, controllers=tuple(controllers),
                  panels=(s == 0)) for s in range(int(seeds))]
    trials = run_tasks(run_trial, tasks, jobs=jobs, dask_scheduler=dask_scheduler,
                       progress=progress)
    return {"summary": summarize(trials, controllers, loaded.name, stage, loaded.dim),
            "trials": trials}


def _median(values) -> float | None:
    vals = [float(v) for v in values if v is not None]
    return float(np.median(vals)) if vals else None


def _quartiles(values) -> list[float] | None:
    vals = [float(v) for v in values if v is not None]
    return [float(q) for q in np.percentile(vals, [25, 75])] if vals else None


def summarize(trials: list[dict], controllers, scenario: str, stage: str, dim: int = 2) -> dict:
    """Per-controller statistics of a comparison (see the module docstring); ``dim`` is the
    scenario's dimension, which sets the success tolerances."""
    rows = [row for trial in trials for row in trial["rows"]]
    failures = [{k: row[k] for k in ("stage", "controller", "seed", "error")}
                for row in rows if "error" in row]
    out: dict = {"scenario": scenario, "stage": stage, "seeds": len(trials),
                 "controllers": list(controllers), "failures": failures,
                 "success_tolerance": list(success_tolerance(dim))}
    if stage in ("explore", "both"):
        explore_rows = {c: [r for r in rows if r["stage"] == "explore" and r["controller"] == c
                            and "error" not in r] for c in controllers}
        out["explore"] = {c: _explore_summary(rs) for c, rs in explore_rows.items()}
    if stage in ("localize", "both"):
        loc_rows = {c: [r for r in rows if r["stage"] == "localize" and r["controller"] == c
                        and "error" not in r] for c in controllers}
        summary = {c: _localize_summary(rs) for c, rs in loc_rows.items()}
        out["localize"] = summary
        out["localize_overlaps"] = [
            {"a": a, "b": b, "overlap": intervals_overlap(summary[a]["success_interval"],
                                                          summary[b]["success_interval"])}
            for a, b in itertools.combinations(controllers, 2)]
        out["localize_paired"] = [{"a": a, "b": b, **_paired(loc_rows[a], loc_rows[b])}
                                  for a, b in itertools.combinations(controllers, 2)]
    return out


def _paired(rows_a: list[dict], rows_b: list[dict]) -> dict:
    """Paired tests over the seeds both controllers completed (see ``paired_tests``)."""
    by_a, by_b = {r["seed"]: r for r in rows_a}, {r["seed"]: r for r in rows_b}
    seeds = sorted(set(by_a) & set(by_b))

    def converge(r: dict) -> float:
        t = r["time_to_converge_s"]
        return r["sim_time_s"] if t is None else t

    return paired_tests([by_a[s]["success"] for s in seeds], [by_b[s]["success"] for s in seeds],
                        [converge(by_a[s]) for s in seeds], [converge(by_b[s]) for s in seeds])


def _explore_summary(rows: list[dict]) -> dict:
    found = [r["objects_found"] for r in rows]
    return {
        "trials": len(rows),
        "auc_median": _median(r["auc"] for r in rows),
        "auc_iqr": _quartiles(r["auc"] for r in rows),
        "brier_median": _median(r["brier"] for r in rows),
        "objects_found_mean": float(np.mean(found)) if found else None,
        "all_objects_found": sum(r["objects_found"] == r["objects_total"] for r in rows),
        "contacts_median": _median(r["contacts"] for r in rows),
    }


def _localize_summary(rows: list[dict]) -> dict:
    k = sum(bool(r["success"]) for r in rows)
    converged = [r["time_to_converge_s"] for r in rows if r["time_to_converge_s"] is not None]
    return {
        "trials": len(rows),
        "successes": k,
        "success_rate": k / len(rows) if rows else None,
        "success_interval": list(wilson_interval(k, len(rows))),
        "translation_error_median": _median(r["translation_error"] for r in rows),
        "rotation_error_median": _median(r["rotation_error"] for r in rows),
        "time_to_converge_median_s": _median(converged),
        "converged": len(converged),
        "contacts_median": _median(r["contacts"] for r in rows),
    }


def _fmt(value, spec: str = ".3f") -> str:
    return "-" if value is None else format(value, spec)


def summary_markdown(summary: dict) -> str:
    """The summary as a Markdown report."""
    lines = [f"# Comparison on {summary['scenario']} ({summary['seeds']} seeds, "
             f"stage {summary['stage']})", ""]
    if "explore" in summary:
        lines += ["## Stage 1: model construction", "",
                  "| controller | AUC median | AUC IQR | Brier median | objects found (mean) "
                  "| all found | contacts (median) |", "|---|---|---|---|---|---|---|"]
        for c, s in summary["explore"].items():
            iqr = s["auc_iqr"]
            lines.append(f"| {c} | {_fmt(s['auc_median'])} | "
                         f"{'-' if iqr is None else f'{iqr[0]:.3f}-{iqr[1]:.3f}'} | "
                         f"{_fmt(s['brier_median'], '.4f')} | "
                         f"{_fmt(s['objects_found_mean'], '.2f')} | "
                         f"{s['all_objects_found']}/{s['trials']} | "
                         f"{_fmt(s['contacts_median'], '.0f')} |")
        lines.append("")
    if "localize" in summary:
        trans, rot = summary["success_tolerance"]
        lines += [f"## Stage 2: localization (success: error <= {trans:g} and <= {rot:g} rad at "
                  "the end)",
                  "", "| controller | success | 95 % Wilson interval | translation error (median) "
                  "| rotation error (median, rad) | time to converge (median s, n) "
                  "| contacts (median) |", "|---|---|---|---|---|---|---|"]
        for c, s in summary["localize"].items():
            lo, hi = s["success_interval"]
            lines.append(f"| {c} | {s['successes']}/{s['trials']} | {lo:.2f}-{hi:.2f} | "
                         f"{_fmt(s['translation_error_median'], '.4f')} | "
                         f"{_fmt(s['rotation_error_median'], '.4f')} | "
                         f"{_fmt(s['time_to_converge_median_s'], '.1f')} ({s['converged']}) | "
                         f"{_fmt(s['contacts_median'], '.0f')} |")
        lines.append("")
        for pair in summary["localize_overlaps"]:
            verdict = ("overlap: the data do not separate them" if pair["overlap"]
                       else "do not overlap")
            lines.append(f"- {pair['a']} vs {pair['b']}: success intervals {verdict}.")
        lines += [f"- {describe_paired(p['a'], p['b'], p)}"
                  for p in summary.get("localize_paired", [])]
        lines.append("")
    if summary["failures"]:
        lines += ["## Failed runs", ""]
        lines += [f"- {f['stage']} / {f['controller']} / seed {f['seed']}: {f['error']}"
                  for f in summary["failures"]]
        lines.append("")
    return "\n".join(lines)


def _cell(row: dict, column: str):
    """One ``trials.csv`` cell of a run's row: ``theta_est`` is spread over three columns."""
    if column in ESTIMATE_COLUMNS:
        estimate = row.get("theta_est")
        value = None if estimate is None else estimate[ESTIMATE_COLUMNS.index(column)]
    else:
        value = row.get(column)
    return "" if value is None else value


def _trial_table(trials: list[dict]) -> list[list]:
    return [[_cell(row, c) for c in TRIAL_COLUMNS] for trial in trials for row in trial["rows"]]


def write_compare(result: dict, out, scenario, *, figures: bool = True,
                  overwrite: bool = False) -> Path:
    """Write ``summary.json``, ``summary.md``, ``trials.csv`` and the figures.

    ``scenario`` is the reference the comparison ran (a bundled name or a
    path); ``overwrite`` replaces an existing, non-empty ``out`` (see
    :mod:`~ergoloc.experiments.rundir`).
    """
    summary, trials = result["summary"], result["trials"]
    with run_directory(out, overwrite=overwrite) as tmp:
        write_json(tmp / "summary.json", summary)
        (tmp / "summary.md").write_text(summary_markdown(summary))
        with open(tmp / "trials.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(TRIAL_COLUMNS)
            writer.writerows(_trial_table(trials))
        if figures:
            _compare_figures(trials, load_scenario(scenario), tmp)
    return Path(out)


def _compare_figures(trials: list[dict], scenario, tmp: Path) -> None:
    panels = next((t["panels"] for t in trials if "panels" in t), None)
    loc = scenario.localize
    if panels is not None and panels["explore"] and panels["localize"] and scenario.dim == 2:
        names = [c for c in panels["explore"] if c in panels["localize"]]
        outlines = scenario.environment().outlines()
        true_outlines = scenario.moved_environment(loc.final_theta).outlines()
        centre = scenario.domain.centre
        model_panels = {c: {**panels["explore"][c], "outlines": outlines} for c in names}
        loc_panels = {}
        for c in names:
            p = panels["localize"][c]
            belief = [] if p["particles"] is None else [
                [apply(th, o, centre) for o in outlines] for th in p["particles"]]
            loc_panels[c] = {"belief_outlines": belief, "true_outlines": true_outlines,
                             "trajectory": p["trajectory"], "eid": p["eid"]}
        plot_comparison_fig6(tmp / "fig6_comparison.png", model_panels, loc_panels,
                             scenario.domain.lower, scenario.domain.upper, loc.search_lower,
                             loc.search_upper, title=f"{scenario.name}: seed 0")
    series = [t["series"] for t in trials if t["series"]]
    if series:
        names = [c for c in series[0] if all(c in s for s in series)]
        if names:
            t = series[0][names[0]]["t"]
            metrics = {label: {c: np.stack([s[c][key] for s in series]) for c in names}
                       for label, key in (("translation error", "translation_error"),
                                          ("rotation error (rad)", "rotation_error"))}
            plot_median_error_bands(tmp / "error_bands.png", t, metrics,
                                    thresholds={"translation error": 0.05,
                                                "rotation error (rad)": 0.1},
                                    title=f"{scenario.name}: median error, IQR bands "
                                          f"({len(series)} seeds)")
