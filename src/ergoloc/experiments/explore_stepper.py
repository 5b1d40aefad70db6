"""The stage 1 loop (paper Algorithm 2), one control step at a time.

Every ``explore.refit_period`` seconds the learner is refit on all readings
so far (an online learner also takes each step's readings at once), its
contact likelihood is evaluated on the model grid, and the controller's
target becomes the exploration target of that likelihood
(:func:`exploration_target`), zero where a collision-sensing robot has found
the world solid (:meth:`StageStepper._reachable`).  The last step refits once
more unless a refit has just happened.  Until the first refit the ergodic controller covers the
uniform density; EER scores candidates by the entropy of the model's
prediction.

Recommended import::

    from ergoloc.experiments.explore_stepper import ExploreStepper, exploration_target
"""

from __future__ import annotations

import numpy as np

from ergoloc.baselines import prediction_entropy
from ergoloc.experiments.controllers import InformedController
from ergoloc.experiments.robots import make_robot
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.stepper import StageStepper
from ergoloc.experiments.streams import integer_seed, trial_streams
from ergoloc.grids import grid_points
from ergoloc.models import GridModel, learner_parameters, make_model
from ergoloc.world.robot import Observation


def exploration_target(likelihood: np.ndarray, uniform_weight: float) -> np.ndarray:
    """The stage 1 target density on a grid: normalized likelihood mixed with uniform.

    Parameters
    ----------
    likelihood : ndarray
        p(y=1|s) on the cell centres of a grid (image convention), >= 0.
    uniform_weight : float in [0, 1]
        The exploration floor ``w``.

    Returns
    -------
    ndarray, same shape
        ``(1 - w) p / mean(p) + w``: mean one over the grid, so a density up to
        the constant 1/|P|.  A likelihood that is zero everywhere gives the
        uniform density.
    """
    p = np.asarray(likelihood, dtype=float)
    mean = float(p.mean())
    if not (np.isfinite(mean) and mean > 0):
        return np.ones_like(p)
    return (1.0 - uniform_weight) * p / mean + uniform_weight


def _learner_params(scenario: Scenario, learner: str) -> dict:
    """The learner's options, with the sensor's noise rates for a learner that takes them."""
    params = (dict(scenario.explore.learner_options) if learner == scenario.explore.learner
              else scenario.learner_defaults(learner))
    if learner == "kernel":
        params.setdefault("outside", "ignore")
    if "false_positive" in learner_parameters(learner):
        params.update(false_positive=scenario.sensor.false_positive,
                      false_negative=scenario.sensor.false_negative)
    return params


class ExploreStepper(StageStepper):
    """One stage 1 run on a scenario, stepped by its caller.

    Parameters
    ----------
    scenario : Scenario
    seed : int
        Trial seed (sensor noise, learner, controller randomness).
    duration : float, optional
        Simulated seconds; default ``explore.duration``.
    learner : {"svm", "gp", "kernel"}, optional
        Default ``explore.learner``.
    controller : {"ergodic", "eer", "random", "lawnmower"}
    dry_run : bool
        Run a hardware backend against its stand-ins
        (:func:`~ergoloc.experiments.robots.make_robot`).

    Attributes
    ----------
    estimator : object
        The learner, refit on the readings as the run goes (and fitted on no
        reading by :meth:`frozen_model` if never refit).
    grid_shape : tuple of int
        The model grid, ``(explore.grid,) * v``.
    frames : list of (float, ndarray)
        ``(t, likelihood on the model grid)`` after each refit.
    """

    def __init__(self, scenario: Scenario, *, seed: int = 0, duration: float | None = None,
                 learner: str | None = None, controller: str = "ergodic", dry_run: bool = False):
        scenario = scenario.with_overrides(explore_duration=duration, learner=learner)
        cfg = scenario.explore
        super().__init__(scenario, cfg.duration)
        learner = cfg.learner
        self.learner, self.seed = learner, int(seed)
        streams = trial_streams(seed, "explore")
        lower, upper = np.asarray(scenario.domain.lower), np.asarray(scenario.domain.upper)
        self.grid_shape = (cfg.grid,) * scenario.dim
        self._grid_points = grid_points(lower, upper, self.grid_shape)
        self.estimator = make_model(learner, lower, upper,
                                    random_state=integer_seed(streams["learner"]),
                                    **_learner_params(scenario, learner))
        self.controller = InformedController(controller, scenario.dynamics(), lower, upper,
                                             self.dt, streams["controller"],
                                             n_coeffs=scenario.ergodic.basis)
        self.robot = make_robot(scenario, "explore", streams["sensor"], streams["robot"],
                                streams["faults"], dry_run=dry_run)
        self.frames: list = []
        self._online = hasattr(self.estimator, "partial_fit")
        self._fitted = False
        self._next_refit = cfg.refit_period

    @property
    def likelihood(self) -> np.ndarray | None:
        """p(y=1|s) on the model grid after the latest refit (image convention), or None."""
        return self.frames[-1][1] if self.frames else None

    def frozen_model(self) -> GridModel:
        """The model of the finished run (what ``ergoloc explore`` saves as ``model.npz``).

        The final estimator (fitted on no reading, a constant model, if it was
        never refit) frozen on the model grid and de-noised by the sensor's
        rates; its metadata has the seed, controller, duration and
        ``uniform_weight``.
        """
        if not self.done:
            raise RuntimeError(f"frozen_model: the run is over only after {self.steps} steps, "
                               f"{self.step_index} taken")
        sc = self.scenario
        with self._one_thread():
            if not self._fitted:
                self.estimator.fit(np.zeros((0, self.dim)), np.zeros(0, dtype=int))
            model = GridModel.from_estimator(
                self.estimator, np.asarray(sc.domain.lower), np.asarray(sc.domain.upper),
                self.grid_shape, scenario=sc.name, learner=self.learner,
                metadata={"seed": self.seed, "controller": self.controller.name,
                          "duration": self.duration,
                          "uniform_weight": sc.explore.uniform_weight})
        return model.denoised(sc.sensor.false_positive, sc.sensor.false_negative)

    def _started(self) -> None:
        if self.controller.wants_score:
            self.estimator.fit(np.zeros((0, self.dim)), np.zeros(0, dtype=int))
            self.controller.inform(score=self._entropy_score)

    def _absorb(self, obs: Observation) -> None:
        if len(obs.sample_t) and self._online:
            self.estimator.partial_fit(obs.sample_positions, obs.sample_readings)
        if obs.t >= self._next_refit - 1e-9 and self.has_samples:
            self._refit()
            self._next_refit += self.scenario.explore.refit_period
        if self.done and self.has_samples and (not self.frames or self.frames[-1][0] < obs.t):
            self._refit()

    def _entropy_score(self, points: np.ndarray) -> np.ndarray:
        return prediction_entropy(self.estimator.contact_likelihood(points))

    def _refit(self) -> None:
        if not self._online:
            self.estimator.fit(self.sample_positions, self.readings)
        self._fitted = True
        likelihood = self.estimator.contact_likelihood(self._grid_points).reshape(
            self.grid_shape)
        self.frames.append((self.obs.t, likelihood))
        density = exploration_target(likelihood, self.scenario.explore.uniform_weight)
        self.controller.inform(density=self._reachable(density, self._grid_points))
