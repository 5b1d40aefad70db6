"""Stage 2: active localization with the data-driven model (paper Algorithm 3).

The environment learned in stage 1 has been moved by an unknown
``g(theta)``.  The robot explores the search space W; every reading updates
the particle filter over theta (Eq. 9) through the frozen model, and every
``localize.eid_period`` seconds the expected information density of
Lemma 1 (Eq. 5) under the current belief becomes the ergodic controller's
target (its phi_k by quadrature on a grid over W).  EER instead scores
candidate points by the mutual information between the reading and theta.

A 3-D scenario runs the same loop over SE(3) poses ``(t, r)`` (the 3-D
model, the 3-D double integrator, the EID on a 3-D grid).

The result holds the estimate over time, the pose errors against the true
``localize.theta`` (known only to the simulated world; in a world that moves,
``[[localize.moves]]``, the pose after the last move), the time to converge
(first time after which the error stays within 0.05 and 0.1 rad, in 3-D
0.05 and 0.15 rad of geodesic angle) and, after a move, the time to recover
(from the last move until the error stays within them), the change points
the filter declared, filter diagnostics that tell a search failure (true
pose far more likely than the estimate) from a model error, and snapshots
for the paper's Fig. 5.

Recommended import::

    from ergoloc.experiments.localize import localize, write_localize
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ergoloc.experiments.localize_stepper import LocalizeStepper
from ergoloc.experiments.metrics import (
    pose_errors,
    success_tolerance,
    time_to_converge,
)
from ergoloc.experiments.robots import closing_metrics, write_physics_animation
from ergoloc.experiments.rundir import run_directory, write_csv, write_json
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.threads import one_thread
from ergoloc.localization import ParticleFilter
from ergoloc.localization.estimate import mode_estimate
from ergoloc.localization.history import MeasurementHistory
from ergoloc.models import GridModel
from ergoloc.world.transform import apply

#: Times (s) at which errors are reported in the metrics, when within the run.
CHECKPOINTS = (10.0, 20.0, 30.0, 60.0, 90.0, 120.0)
#: Panels of the snapshot figure.
N_SNAPSHOTS = 6
#: Cells per axis of the true occupancy outlined in the 3-D figures.
OCCUPANCY_GRID_3D = 60


@dataclass
class LocalizeResult:
    """Everything a stage 2 run produced.

    Attributes
    ----------
    scenario : Scenario
    controller : str
    seed : int
    theta_true : ndarray, shape (q,)
        The true pose at the end of the run (after the last move): q = 3 in 2-D, 6 (``t``,
        rotation vector) in 3-D.
    t : ndarray, shape (S,)
        Times of the control steps, s.
    estimates : ndarray, shape (S, q)
        Filter estimate after each step.
    ess : ndarray, shape (S,)
    positions : ndarray, shape (S, v)
        Robot position after each step.
    sample_t, sample_positions, readings : ndarray
        Every sensor sample, shapes (k,), (k, v), (k,).
    frames : list of dict
        ``t``, ``eid`` grid and ``particles`` (drawn belief) for figures.
    physics : dict or None
        The physics record of a MuJoCo run (for its animation).
    conditions : dict
        How the run ran, for its metrics (see
        :func:`~ergoloc.experiments.robots.run_conditions`).
    metrics : dict
    """

    scenario: Scenario
    controller: str
    seed: int
    theta_true: np.ndarray
    t: np.ndarray
    estimates: np.ndarray
    ess: np.ndarray
    positions: np.ndarray
    sample_t: np.ndarray
    sample_positions: np.ndarray
    readings: np.ndarray
    frames: list = field(default_factory=list)
    physics: dict | None = None
    conditions: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)

    @property
    def errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Translation and rotation error after each step against :attr:`theta_true`,
        shapes (S,), (S,)."""
        return pose_errors(self.estimates, self.theta_true)

    @property
    def move_times(self) -> list[float]:
        """Times (s) at which the world moved (``[[localize.moves]]``)."""
        return [m.at for m in self.scenario.localize.moves]


@one_thread
def localize(scenario: Scenario, model: GridModel, *, seed: int = 0,
             duration: float | None = None, particles: int | None = None,
             controller: str = "ergodic",
             progress: Callable[[int, int], None] | None = None,
             dry_run: bool = False) -> LocalizeResult:
    """Run stage 2 (Algorithm 3) on a scenario with a frozen model.

    Parameters
    ----------
    scenario, model, seed, duration, particles, controller, dry_run
        As in :class:`~ergoloc.experiments.localize_stepper.LocalizeStepper`,
        which runs the loop.
    progress : callable, optional
        ``progress(step, steps)`` after each control step.
    """
    stepper = LocalizeStepper(scenario, model, seed=seed, duration=duration,
                              particles=particles, controller=controller, dry_run=dry_run)
    wall_start = time.perf_counter()
    try:
        stepper.run(progress)
        physics, conditions, motion = stepper.record(scenario, scenario.moved_environment(),
                                                     dry_run)
    finally:
        stepper.close()
    wall = time.perf_counter() - wall_start

    theta_true = np.asarray(scenario.localize.final_theta, dtype=float)
    result = LocalizeResult(
        scenario=scenario, controller=controller, seed=int(seed), theta_true=theta_true,
        t=np.asarray(stepper.times),
        estimates=np.asarray(stepper.estimates).reshape(-1, theta_true.size),
        ess=np.asarray(stepper.ess),
        positions=np.asarray(stepper.positions).reshape(-1, scenario.dim),
        sample_t=stepper.sample_t, sample_positions=stepper.sample_positions,
        readings=stepper.readings, frames=stepper.frames, physics=physics,
        conditions=conditions)
    result.metrics = {**_localize_metrics(result, stepper.pf, stepper.n_particles, wall,
                                          stepper.duration), **motion}
    return result


def history_ll_true(result: LocalizeResult, pf: ParticleFilter) -> float:
    """The filter's history log-likelihood under the true pose of each reading's time.

    The history is that of the filter's current segment (the readings since
    its last change point).  When they all come from one pose it is the
    filter's own sum at that pose; otherwise the segment's readings are
    decorrelated again as the filter did and each is scored at its pose.
    """
    start = pf.segment_start
    loc = result.scenario.localize
    truth = loc.theta_at(result.sample_t[start:])
    if truth.size == 0 or np.all(truth == truth[0]):
        pose = truth[0] if truth.size else result.theta_true
        return float(pf.history_log_likelihood(pose[None])[0])
    history = MeasurementHistory(pf.history.cell_size, pf.history.decorrelation,
                                 pf.history.dim)
    snapped, counted = history.add_counted(result.sample_positions[start:],
                                           result.readings[start:] == 1)
    total = 0.0
    for theta in np.unique(truth[counted], axis=0):
        at = counted & np.all(truth == theta, axis=1)
        total += float(pf.likelihood.log_likelihood(theta[None], snapped[at],
                                                    result.readings[start:][at])[0])
    return total


def _move_metrics(result: LocalizeResult, pf: ParticleFilter, trans: np.ndarray,
                  rot: np.ndarray, tolerance: tuple[float, float]) -> dict:
    """``moves``, ``time_to_recover_s`` (None without a move or never) and the times of the
    filter's ``change_points``."""
    moves = result.scenario.localize.moves
    recover = None
    if moves:
        after = result.t >= moves[-1].at - 1e-9
        converged = time_to_converge(result.t[after], trans[after], rot[after], *tolerance)
        recover = None if converged is None else converged - moves[-1].at
    return {"moves": [{"at": m.at, "theta": list(m.theta)} for m in moves],
            "time_to_recover_s": recover,
            "change_points": [float(result.sample_t[k]) for k in pf.change_points]}


def _localize_metrics(result: LocalizeResult, pf: ParticleFilter, n_particles: int,
                      wall: float, duration: float) -> dict:
    trans, rot = result.errors
    theta_est, cov = pf.estimate()
    theta_mode = mode_estimate(pf.particles, pf.weights, pf.settings.estimate_window)[0]
    theta_mean = pf.state.estimate()[0]
    diag = pf.diagnostics()
    checkpoints = {}
    for tc in CHECKPOINTS:
        if tc <= duration + 1e-9 and result.t.size:
            j = int(np.searchsorted(result.t, tc - 1e-9))
            j = min(j, result.t.size - 1)
            checkpoints[f"{tc:g}"] = {"translation_error": float(trans[j]),
                                      "rotation_error": float(rot[j])}
    final_t, final_r = (float(trans[-1]), float(rot[-1])) if trans.size else (None, None)
    tolerance = success_tolerance(result.scenario.dim)
    success = (final_t is not None and final_t <= tolerance[0] and final_r <= tolerance[1])
    ll_true = history_ll_true(result, pf)
    optimum = pf.global_optimum()
    return {
        "scenario": result.scenario.name,
        "stage": "localize",
        "controller": result.controller,
        "seed": result.seed,
        "theta_true": result.theta_true.tolist(),
        "theta_est": theta_est.tolist(),
        "theta_cov": cov.tolist(),
        "theta_mode": theta_mode.tolist(),
        "mode_errors": [float(e) for e in pose_errors(theta_mode, result.theta_true)],
        "theta_mean": theta_mean.tolist(),
        "mean_errors": [float(e) for e in pose_errors(theta_mean, result.theta_true)],
        "translation_error": final_t,
        "rotation_error": final_r,
        "success": bool(success),
        "time_to_converge_s": time_to_converge(result.t, trans, rot, *tolerance),
        **_move_metrics(result, pf, trans, rot, tolerance),
        "errors_at": checkpoints,
        "contacts": int(result.readings.sum()),
        "samples": int(result.readings.size),
        "particles": n_particles,
        "history_ll_true": ll_true,
        "history_ll_estimate": diag["history_ll_estimate"],
        "history_ll_best": diag["history_ll_best"],
        "history_ll_global": None if optimum is None else optimum.polished_log_likelihood,
        "theta_global": None if optimum is None else optimum.polished.tolist(),
        "global_searches": diag["global_moves"],
        "resamples": diag["resamples"],
        "collapse_recoveries": diag["collapse_recoveries"],
        "final_ess": float(pf.ess),
        **closing_metrics(result.physics, result.conditions, duration, wall),
    }


def _belief_outlines(result: LocalizeResult, particles: np.ndarray) -> list:
    sc = result.scenario
    outlines = sc.environment().outlines()
    centre = sc.domain.centre
    return [[apply(theta, o, centre) for o in outlines] for theta in particles]


def _figure_frames(result: LocalizeResult, frames: list) -> list:
    """Figure snapshots of frames; in a world that moved, each with the truth of its time."""
    sc = result.scenario
    out = []
    for f in frames:
        frame = {"t": f["t"], "eid": f["eid"],
                 "belief_outlines": _belief_outlines(result, f["particles"])}
        if sc.localize.moves:
            frame["true_outlines"] = sc.moved_environment(sc.localize.theta_at(f["t"])).outlines()
        out.append(frame)
    return out


#: Columns of the pose estimate in ``estimates.csv``, by dimension.
ESTIMATE_COLUMNS = {2: ["tx_est", "ty_est", "phi_est"],
                    3: ["tx_est", "ty_est", "tz_est", "rx_est", "ry_est", "rz_est"]}


def write_localize(result: LocalizeResult, out, *, figures: bool = True,
                   overwrite: bool = False) -> Path:
    """Write a stage 2 run directory.

    Contents: ``metrics.json``, ``estimates.csv`` (``t``, estimate, errors,
    ESS), ``trajectory.csv`` (``t``, position, ``y_meas`` per sensor
    sample) and, with ``figures``, ``localization.png`` (snapshots like the
    paper's Fig. 5), ``errors.png``, ``localize.gif`` and, for a physics run,
    ``physics.gif``; a 3-D run draws ``errors.png``, ``eid_slices.png``
    (:func:`~ergoloc.viz.plot_eid_slices`) and ``localize.gif``
    (:func:`~ergoloc.viz.animate_eid_slices`) instead of the planar snapshots
    and animation.  ``overwrite`` replaces an existing, non-empty ``out`` (see
    :mod:`~ergoloc.experiments.rundir`).
    """
    trans, rot = result.errors
    dim = result.scenario.dim
    with run_directory(out, overwrite=overwrite) as tmp:
        write_json(tmp / "metrics.json", result.metrics)
        write_csv(tmp / "estimates.csv",
                  ["t", *ESTIMATE_COLUMNS[dim], "translation_error", "rotation_error", "ess"],
                  np.column_stack([result.t, result.estimates, trans, rot, result.ess]))
        write_csv(tmp / "trajectory.csv", ["t", *"xyz"[:dim], "y_meas"],
                  np.column_stack([result.sample_t, result.sample_positions, result.readings]))
        if figures:
            localize_plots(result, tmp)
            localize_animations(result, tmp)
    return Path(out)


def localize_plots(result: LocalizeResult, directory: Path) -> None:
    """Draw the still figures of :func:`write_localize` into ``directory`` (which exists):
    ``errors.png`` and the snapshots, ``localization.png`` (2-D) or ``eid_slices.png`` (3-D).

    Drawing code is imported here, so that a process that hands its figures to
    workers (:mod:`~ergoloc.experiments.figure_workers`) never loads it.
    """
    from ergoloc.viz import plot_eid_slices, plot_error_vs_time, plot_localization_snapshots

    if not result.t.size:
        return
    tmp, sc, dim = Path(directory), result.scenario, result.scenario.dim
    loc = sc.localize
    trans, rot = result.errors
    plot_error_vs_time(tmp / "errors.png", result.t, trans, rot,
                       thresholds=success_tolerance(dim), moves=result.move_times,
                       change_points=result.metrics.get("change_points", []),
                       title=f"{sc.name}: pose error ({result.controller})")
    picks = np.unique(np.linspace(0, len(result.frames) - 1, N_SNAPSHOTS).round().astype(int))
    title = f"{sc.name}: {result.controller} localization"
    if dim == 2:
        plot_localization_snapshots(tmp / "localization.png",
                                    _figure_frames(result, [result.frames[i] for i in picks]),
                                    loc.search_lower, loc.search_upper, _true_outlines(result),
                                    result.positions, result.t, title=title)
    else:
        plot_eid_slices(tmp / "eid_slices.png", [result.frames[i] for i in picks],
                        loc.search_lower, loc.search_upper, result.theta_true[:3],
                        _true_occupancy(result), result.positions, result.t, title=title)


def localize_animations(result: LocalizeResult, directory: Path) -> None:
    """Draw the animations of :func:`write_localize` into ``directory`` (which exists):
    ``localize.gif`` and, for a physics run, ``physics.gif``."""
    from ergoloc.viz import animate_eid_slices, animate_localization

    if not result.t.size:
        return
    tmp, loc = Path(directory), result.scenario.localize
    if result.scenario.dim == 2:
        animate_localization(tmp / "localize.gif", _figure_frames(result, result.frames),
                             loc.search_lower, loc.search_upper, _true_outlines(result),
                             result.positions, result.t)
    else:
        animate_eid_slices(tmp / "localize.gif", result.frames, loc.search_lower,
                           loc.search_upper, result.theta_true[:3], _true_occupancy(result),
                           result.positions, result.t)
    write_physics_animation(result.physics, tmp / "physics.gif")


def _true_outlines(result: LocalizeResult) -> list:
    return result.scenario.moved_environment(result.theta_true).outlines()


def _true_occupancy(result: LocalizeResult) -> np.ndarray:
    loc = result.scenario.localize
    return result.scenario.moved_environment().occupancy(loc.search_lower, loc.search_upper,
                                                         (OCCUPANCY_GRID_3D,) * 3)
