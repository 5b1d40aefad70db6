"""One comparison trial: every controller on one seed, in one or both stages.

A trial is a pure function of its arguments (scenario file, seed, stage,
controllers, settings), so it gives the same result serially, in a process
pool or on a Dask worker.  For stage 2 every controller localizes with the
model that *ergodic* stage 1 learned on the same seed, so the controllers are
compared on equal models (paper Sec. VII-C compares localization "with the
known environment measurement model").

A failing run is caught and reported as a row with its seed and error; the
other runs of the trial go on.

Recommended import::

    from ergoloc.experiments.trials import run_trial
"""

from __future__ import annotations

import traceback

from ergoloc.experiments.choices import STAGES
from ergoloc.experiments.explore import evaluation_likelihood, explore
from ergoloc.experiments.localize import localize
from ergoloc.experiments.scenario import Scenario, load_scenario
from ergoloc.validation import check_choice

#: Particles drawn as transparent objects in the Fig. 6 panels.
PANEL_PARTICLES = 12


def _error_row(scenario: str, stage: str, controller: str, seed: int, err: Exception) -> dict:
    return {"scenario": scenario, "stage": stage, "controller": controller, "seed": seed,
            "error": f"{type(err).__name__}: {err}",
            "traceback": traceback.format_exc(limit=3)}


def _model_panel(result) -> dict:
    likelihood, _ = evaluation_likelihood(result)
    return {"likelihood": likelihood, "trajectory": result.sample_positions,
            "contacts": result.sample_positions[result.readings == 1]}


def _localization_panel(result) -> dict:
    last = result.frames[-1] if result.frames else None
    return {"trajectory": result.positions,
            "particles": None if last is None else last["particles"][:PANEL_PARTICLES],
            "eid": None if last is None else last["eid"]}


def run_trial(scenario: Scenario | str, seed: int, stage: str, controllers: tuple[str, ...],
              panels: bool = False) -> dict:
    """Run every controller on one seed.

    Parameters
    ----------
    scenario : Scenario or str
        A validated scenario (with any overrides applied, see
        :meth:`~ergoloc.experiments.scenario.Scenario.with_overrides`), or a
        bundled scenario name or scenario TOML file (read in the worker).
    seed : int
    stage : {"explore", "localize", "both"}
    controllers : tuple of str
        Names from :data:`ergoloc.experiments.controllers.CONTROLLERS`.
    panels : bool
        Also return the arrays of the Fig. 6 panels.

    Returns
    -------
    dict
        ``rows``: one metrics dict per (stage, controller) run (with
        ``error`` for a failed run); ``series``: per controller the
        localization error time series ``t``, ``translation_error``,
        ``rotation_error`` (against the final pose) and the filter's
        ``change_points`` (s); ``panels`` (when asked): per stage and controller
        the figure arrays.
    """
    check_choice("stage", stage, STAGES)
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    rows, series = [], {}
    figure = {"explore": {}, "localize": {}}
    ergodic_model = None
    if stage in ("explore", "both"):
        for name in controllers:
            try:
                result = explore(scenario, seed=seed, controller=name)
            except Exception as err:  # noqa: BLE001 - a failed run must not sink the others
                rows.append(_error_row(scenario.name, "explore", name, seed, err))
                continue
            rows.append(result.metrics)
            if name == "ergodic":
                ergodic_model = result.model
            if panels and scenario.dim == 2:
                figure["explore"][name] = _model_panel(result)
    if stage in ("localize", "both"):
        if ergodic_model is None:
            try:
                ergodic_model = explore(scenario, seed=seed).model
            except Exception as err:  # noqa: BLE001
                rows.extend(_error_row(scenario.name, "localize", name, seed, err)
                            for name in controllers)
                controllers = ()
        for name in controllers:
            try:
                result = localize(scenario, ergodic_model, seed=seed, controller=name)
            except Exception as err:  # noqa: BLE001
                rows.append(_error_row(scenario.name, "localize", name, seed, err))
                continue
            rows.append(result.metrics)
            trans, rot = result.errors
            series[name] = {"t": result.t, "translation_error": trans, "rotation_error": rot,
                            "change_points": result.metrics["change_points"]}
            if panels:
                figure["localize"][name] = _localization_panel(result)
    out = {"seed": int(seed), "rows": rows, "series": series}
    if panels:
        out["panels"] = figure
    return out
