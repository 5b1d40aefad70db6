"""``ergoloc/Explore-v0``: stage 1 (model construction) as a gymnasium environment.

An agent drives the robot through the scenario's domain P while the
scenario's learner builds the contact likelihood p(y=1|s) from the readings
(:class:`~ergoloc.experiments.explore_stepper.ExploreStepper`: refit every
``explore.refit_period`` seconds and at the last step).  Spaces, seeding and
``controller_action`` are those of :mod:`ergoloc.envs.base`.

Reward: the information the model gained, as the decrease of its mean
binary entropy on the model grid,

    r_t = H(p_{t-1}) - H(p_t),   H(p) = mean over cells of -p ln p - (1-p) ln(1-p),

in nats per cell, with ``p`` the likelihood of the latest refit and
``H = ln 2`` (``p = 1/2`` everywhere) before the first.  It is nonzero only
at the steps that refit, and the episode's rewards sum to
``ln 2 - H(final model)``.  A step may have a negative reward: a first
contact makes the model unsure around it.

The episode is truncated when ``explore.duration`` is up; it never
terminates.  ``info`` adds ``model_entropy`` (``H`` now, nats).
:meth:`ExploreEnv.frozen_model` gives the learned model after the
episode, ready for ``ergoloc/Localize-v0``.

Recommended import::

    from ergoloc.envs.explore import ExploreEnv
"""

from __future__ import annotations

import math

import numpy as np

from ergoloc.envs.base import StageEnv
from ergoloc.experiments.explore_stepper import ExploreStepper
from ergoloc.models import GridModel
from ergoloc.noise import binary_entropy


class ExploreEnv(StageEnv):
    """Stage 1 of a scenario as an environment.

    Invalid ``duration``, ``learner`` or ``controller`` values raise
    ``ValueError`` at :meth:`reset`.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        A scenario, a bundled name (``"paper-2d"``) or a TOML path.
    duration : float, optional
        Simulated seconds of an episode; default ``explore.duration``.
    learner : {"svm", "gp", "kernel"}, optional
        Default ``explore.learner``.
    controller : {"ergodic", "eer", "random", "lawnmower"}
        The controller behind :meth:`controller_action`.
    """

    def __init__(self, scenario, *, duration: float | None = None, learner: str | None = None,
                 controller: str = "ergodic"):
        super().__init__(scenario)
        self._options = {"duration": duration, "learner": learner, "controller": controller}

    def frozen_model(self) -> GridModel:
        """The model learned in the finished episode (what ``ergoloc explore`` saves)."""
        if self._stepper is None:
            raise RuntimeError("reset: call reset() and finish an episode before frozen_model()")
        return self._stepper.frozen_model()

    def _make_stepper(self, seed: int) -> ExploreStepper:
        return ExploreStepper(self.scenario, seed=seed, **self._options)

    def _episode_started(self) -> None:
        self._refits = 0
        self._entropy = math.log(2.0)

    def _reward(self) -> float:
        frames = self._stepper.frames
        if len(frames) == self._refits:
            return 0.0
        self._refits = len(frames)
        before = self._entropy
        self._entropy = float(np.mean(binary_entropy(self._stepper.likelihood)))
        return before - self._entropy

    def _stage_info(self) -> dict:
        return {"model_entropy": self._entropy}
