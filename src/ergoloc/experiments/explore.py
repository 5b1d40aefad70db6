"""Stage 1: ergodic exploration that builds the measurement model (paper Algorithm 2).

The robot starts with a uniform target on the domain P (Sec. V-A).  Every
``refit_period`` seconds the learner is refit on all readings so far and the
target becomes the *exploration target*

    phi(s) = (1 - w) p(y=1|s) / int_P p(y=1|s') ds'  +  w / |P|,

the normalized contact likelihood mixed with the uniform density with the
exploration floor ``w = explore.uniform_weight``.  With ``w = 0`` (the
paper's target taken literally) the robot keeps circling the objects it found
first, because the background likelihood is nearly zero; the floor keeps
unexplored space in the target so every object gets visited.  The
controller, given phi_k of this density (Eq. 4), is Algorithm 1.

Baseline controllers run the same loop with what they need instead: EER gets
the entropy of the model's prediction, the random walk and the lawnmower
nothing.

The result holds the readings, the final estimator, the frozen
:class:`~ergoloc.models.GridModel` and the scores of Sec. VII-A (ROC AUC,
IoU of ``{p >= 0.5}`` and Brier score on a uniform grid against the true
occupancy; objects with at least one true contact).

Recommended import::

    from ergoloc.experiments.explore import explore, write_explore
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ergoloc.experiments.explore_stepper import ExploreStepper, exploration_target
from ergoloc.experiments.metrics import model_scores, objects_found
from ergoloc.experiments.robots import closing_metrics, ground_truth, write_physics_animation
from ergoloc.experiments.rundir import run_directory, write_csv, write_json
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.stepper import frame_indices
from ergoloc.experiments.threads import one_thread
from ergoloc.grids import grid_points
from ergoloc.models import GridModel

__all__ = ["EVALUATION_GRID", "ExploreResult", "evaluation_likelihood", "exploration_target",
           "explore", "explore_figures", "write_explore"]

#: Cells per axis of the grid on which stage 1 is scored, by dimension.
EVALUATION_GRID = {2: 100, 3: 40}


@dataclass
class ExploreResult:
    """Everything a stage 1 run produced.

    Attributes
    ----------
    scenario : Scenario
    controller : str
    learner : str
    seed : int
    sample_t : ndarray, shape (k,)
        Sensor sample times, seconds.
    sample_positions : ndarray, shape (k, v)
    readings : ndarray of int, shape (k,)
        Reported readings ``y_meas``.
    true_contact : ndarray of bool, shape (k,)
        Noise-free contact at each sample.
    estimator : object
        The final fitted learner.
    model : GridModel
        The frozen model on the scenario's model grid.
    frames : list of (float, ndarray)
        ``(t, likelihood grid)`` after each refit, for the animation.
    contact_margin : float
        Distance outside an object at which the sensor fires (0 for the
        ``overlap`` sensor, the body radius for collision sensing); the truth
        of the scores is the objects grown by it.
    physics : dict or None
        The physics record of a MuJoCo run (for its animation).
    conditions : dict
        How the run ran, for its metrics (see
        :func:`~ergoloc.experiments.robots.run_conditions`).
    metrics : dict
    """

    scenario: Scenario
    controller: str
    learner: str
    seed: int
    sample_t: np.ndarray
    sample_positions: np.ndarray
    readings: np.ndarray
    true_contact: np.ndarray
    estimator: object
    model: GridModel
    frames: list = field(default_factory=list)
    contact_margin: float = 0.0
    physics: dict | None = None
    conditions: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)


@one_thread
def explore(scenario: Scenario, *, seed: int = 0, duration: float | None = None,
            learner: str | None = None, controller: str = "ergodic",
            progress: Callable[[int, int], None] | None = None,
            dry_run: bool = False) -> ExploreResult:
    """Run stage 1 (Algorithm 2) on a scenario.

    Parameters
    ----------
    scenario, seed, duration, learner, controller, dry_run
        As in :class:`~ergoloc.experiments.explore_stepper.ExploreStepper`,
        which runs the loop.
    progress : callable, optional
        Called as ``progress(step, steps)`` after each control step.
    """
    stepper = ExploreStepper(scenario, seed=seed, duration=duration, learner=learner,
                             controller=controller, dry_run=dry_run)
    wall_start = time.perf_counter()
    try:
        stepper.run(progress)
        positions = stepper.sample_positions
        true_contact, objects = ground_truth(stepper.robot, scenario, "explore", positions)
        margin = stepper.robot.description.contact_margin
        physics, conditions, motion = stepper.record(scenario, scenario.environment(), dry_run)
    finally:
        stepper.close()
    model = stepper.frozen_model()
    wall = time.perf_counter() - wall_start

    result = ExploreResult(
        scenario=scenario, controller=controller, learner=stepper.learner, seed=int(seed),
        sample_t=stepper.sample_t, sample_positions=positions, readings=stepper.readings,
        true_contact=true_contact, estimator=stepper.estimator, model=model,
        frames=_thin(stepper.frames), contact_margin=margin, physics=physics,
        conditions=conditions)
    result.metrics = {**_explore_metrics(result, objects, wall, stepper.duration), **motion}
    return result


def _thin(frames: list) -> list:
    return [frames[i] for i in frame_indices(len(frames))]


def evaluation_likelihood(result: ExploreResult) -> tuple[np.ndarray, np.ndarray]:
    """The final likelihood and the true occupancy on the evaluation grid (image convention).

    Occupancy is the objects grown by the run's contact margin.
    """
    sc = result.scenario
    shape = (EVALUATION_GRID[sc.dim],) * sc.dim
    pts = grid_points(sc.domain.lower, sc.domain.upper, shape)
    likelihood = result.estimator.contact_likelihood(pts).reshape(shape)
    env = sc.environment()
    if result.contact_margin > 0:
        occupancy = env.signed_distance(pts) <= result.contact_margin
    else:
        occupancy = env.contains(pts)
    return likelihood, occupancy.reshape(shape)


def _explore_metrics(result: ExploreResult, objects: np.ndarray, wall: float,
                     duration: float) -> dict:
    likelihood, occupancy = evaluation_likelihood(result)
    scores = model_scores(likelihood, occupancy)
    n_objects = len(result.scenario.objects)
    return {
        "scenario": result.scenario.name,
        "stage": "explore",
        "controller": result.controller,
        "learner": result.learner,
        "seed": result.seed,
        **scores,
        "objects_found": objects_found(objects, result.true_contact, n_objects),
        "objects_total": n_objects,
        "contacts": int(result.readings.sum()),
        "true_contacts": int(result.true_contact.sum()),
        "samples": int(result.readings.size),
        "uniform_weight": result.scenario.explore.uniform_weight,
        "contact_margin": result.contact_margin,
        **closing_metrics(result.physics, result.conditions, duration, wall),
    }


def write_explore(result: ExploreResult, out, *, figures: bool = True,
                  overwrite: bool = False) -> Path:
    """Write a stage 1 run directory.

    Contents: ``model.npz``, ``trajectory.csv`` (``t``, position, ``y_meas``),
    ``metrics.json`` and, with ``figures``, ``likelihood.png`` (2-D, paper
    Fig. 3) or ``likelihood_slices.png`` (3-D, Fig. 4), ``explore.gif`` and,
    for a physics run, ``physics.gif`` (the rendered simulation).
    The directory appears only when everything has been written;
    ``overwrite`` replaces an existing, non-empty ``out`` (see
    :mod:`~ergoloc.experiments.rundir`).
    """
    sc = result.scenario
    dim = sc.dim
    names = ["x", "y", "z"][:dim]
    with run_directory(out, overwrite=overwrite) as tmp:
        result.model.save(tmp / "model.npz")
        write_csv(tmp / "trajectory.csv", ["t", *names, "y_meas"],
                  np.column_stack([result.sample_t, result.sample_positions, result.readings]))
        write_json(tmp / "metrics.json", result.metrics)
        if figures:
            explore_figures(result, tmp)
    return Path(out)


def explore_figures(result: ExploreResult, directory: Path) -> None:
    """Draw the figures of :func:`write_explore` into ``directory`` (which exists).

    Drawing code is imported here, so that a process that hands its figures to
    workers (:mod:`~ergoloc.experiments.figure_workers`) never loads it.
    """
    from ergoloc.viz import animate_model_building, plot_likelihood_map, plot_likelihood_slices

    tmp = Path(directory)
    sc = result.scenario
    likelihood, occupancy = evaluation_likelihood(result)
    contacts = result.sample_positions[result.readings == 1]
    title = (f"{sc.name}\np(y=1|s), {result.controller}, {result.learner}, "
             f"AUC {result.metrics['auc'] or float('nan'):.3f}")
    if sc.dim == 2:
        outlines = sc.environment().outlines()
        plot_likelihood_map(tmp / "likelihood.png", likelihood, sc.domain.lower, sc.domain.upper,
                            outlines, result.sample_positions, contacts, title=title)
    else:
        outlines = []
        plot_likelihood_slices(tmp / "likelihood_slices.png", likelihood, sc.domain.lower,
                               sc.domain.upper, result.sample_positions,
                               true_occupancy=occupancy, title=title)
    if result.frames:
        animate_model_building(tmp / "explore.gif", result.frames, sc.domain.lower,
                               sc.domain.upper, outlines, result.sample_positions,
                               result.sample_t)
    write_physics_animation(result.physics, tmp / "physics.gif")
