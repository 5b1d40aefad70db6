"""The stage 2 loop (paper Algorithm 3), one control step at a time.

Every step's readings update the particle filter over theta (Eq. 9) through
the frozen model.  Every ``localize.eid_period`` seconds the expected
information density of Lemma 1 (Eq. 5) under the current belief, mixed with
the uniform floor ``localize.uniform_weight``, becomes the ergodic
controller's target; EER instead scores candidate points by the mutual
information between the reading and theta.  After each step the stepper
records the estimate, the effective sample size and the robot's position,
and at evenly spaced steps a frame for the figures.

Recommended import::

    from ergoloc.experiments.localize_stepper import LocalizeStepper
"""

from __future__ import annotations

import numpy as np

from ergoloc.experiments.controllers import InformedController
from ergoloc.experiments.explore_stepper import exploration_target
from ergoloc.experiments.robots import make_robot
from ergoloc.experiments.scenario import Scenario
from ergoloc.experiments.stepper import StageStepper, frame_indices
from ergoloc.experiments.streams import trial_streams
from ergoloc.grids import grid_points
from ergoloc.localization import ContactLikelihood, ParticleFilter, expected_information_grid
from ergoloc.localization.resampling import systematic_resample
from ergoloc.models import GridModel
from ergoloc.noise import mutual_information
from ergoloc.world.robot import Observation

#: Particles drawn as transparent objects in figures, per frame.
BELIEF_DRAWN = 12
#: Particles sampled (by weight) for the EER mutual-information score.
EER_PARTICLES = 300


def _belief_draw(pf: ParticleFilter, n: int, rng: np.random.Generator) -> np.ndarray:
    idx = systematic_resample(pf.weights, rng, n)
    return pf.particles[idx]


class LocalizeStepper(StageStepper):
    """One stage 2 run on a scenario with a frozen model, stepped by its caller.

    Parameters
    ----------
    scenario : Scenario
        Must have a ``[localize]`` section; its objects moved by
        ``localize.theta`` make the simulated world.
    model : GridModel
        The measurement model learned in stage 1, in the scenario's dimension
        (2-D: SE(2) poses; 3-D: SE(3) poses).
    seed : int
    duration : float, optional
        Simulated seconds; default ``localize.duration``.
    particles : int, optional
        Default ``localize.particles``.
    controller : {"ergodic", "eer", "random", "lawnmower"}
    dry_run : bool
        Run a hardware backend against its stand-ins
        (:func:`~ergoloc.experiments.robots.make_robot`).

    Attributes
    ----------
    pf : ParticleFilter
    likelihood : ContactLikelihood
    n_particles : int
    eid : ndarray or None
        The latest expected information density on the ``eid_grid`` grid
        over W (ergodic controller only).
    estimate : ndarray, shape (k,)
    covariance : ndarray, shape (k, k)
        The filter's estimate and covariance, from :meth:`reset` on (k = 3 in
        2-D, 6 in 3-D).
    times, estimates, ess, positions : list
        Per step: time (s, rounded to 1e-9), estimate (k,), effective sample
        size and robot position (v,).
    frames : list of dict
        ``t``, ``eid`` and ``particles`` (a weighted draw of the belief).
    """

    def __init__(self, scenario: Scenario, model: GridModel, *, seed: int = 0,
                 duration: float | None = None, particles: int | None = None,
                 controller: str = "ergodic", dry_run: bool = False):
        scenario.require_localize()
        if model.dim != scenario.dim:
            raise ValueError(f"model: localization in this {scenario.dim}-D scenario needs a "
                             f"{scenario.dim}-D model, got {model.dim}-D")
        scenario = scenario.with_overrides(localize_duration=duration, particles=particles)
        loc = scenario.localize
        super().__init__(scenario, loc.duration)
        self.model, self.seed = model, int(seed)
        self.n_particles = loc.particles
        self._streams = streams = trial_streams(seed, "localize")
        fp, fn = scenario.sensor.false_positive, scenario.sensor.false_negative
        self.likelihood = ContactLikelihood(model, false_positive=fp, false_negative=fn)
        self._lower, self._upper = np.asarray(loc.search_lower), np.asarray(loc.search_upper)
        self.pf = ParticleFilter(self.likelihood, loc.prior_lower, loc.prior_upper,
                                 self.n_particles, rng=streams["filter"],
                                 search_box=((self._lower, self._upper)
                                             if loc.environment_inside else None),
                                 settings=loc.filter_settings(),
                                 prior_max_angle=loc.prior_max_angle)
        self.controller = InformedController(controller, scenario.dynamics(), self._lower,
                                             self._upper, self.dt, streams["controller"],
                                             n_coeffs=scenario.ergodic.basis)
        self.robot = make_robot(scenario, "localize", streams["sensor"], streams["robot"],
                                streams["faults"], dry_run=dry_run)
        self._eid_shape = (loc.eid_grid,) * scenario.dim
        self._eid_points = grid_points(self._lower, self._upper, self._eid_shape)
        self._draw_rng = np.random.default_rng(streams["eid"].integers(2**63))
        self._frame_steps = set(frame_indices(self.steps).tolist())
        self._next_eid = loc.eid_period
        self.eid: np.ndarray | None = None
        self.estimate = self.covariance = None
        self.times: list[float] = []
        self.estimates: list[np.ndarray] = []
        self.ess: list[float] = []
        self.positions: list[np.ndarray] = []
        self.frames: list[dict] = []

    def _started(self) -> None:
        self.controller.inform(score=self._mi_score)
        self.eid = self._eid_grid() if self.controller.wants_density else None
        self.controller.inform(density=self.eid)
        self.estimate, self.covariance = self.pf.estimate()

    def _absorb(self, obs: Observation) -> None:
        loc = self.scenario.localize
        if len(obs.sample_t):
            self.pf.update(obs.sample_positions, obs.sample_readings)
        if self.controller.wants_density and obs.t >= self._next_eid - 1e-9:
            self.eid = self._eid_grid()
            self.controller.inform(density=self.eid)
            self._next_eid += loc.eid_period
        self.estimate, self.covariance = self.pf.estimate()
        self.times.append(round(obs.t, 9))
        self.estimates.append(self.estimate)
        self.ess.append(self.pf.ess)
        self.positions.append(obs.position)
        if self.step_index - 1 in self._frame_steps:
            self.frames.append({"t": obs.t, "eid": self.eid,
                                "particles": _belief_draw(self.pf, BELIEF_DRAWN,
                                                          self._draw_rng)})

    def _eid_grid(self) -> np.ndarray:
        loc = self.scenario.localize
        window = self.pf.settings.estimate_window if loc.eid_modes else None
        eid = expected_information_grid(self.likelihood, self.pf.particles, self.pf.weights,
                                        self._lower, self._upper, self._eid_shape,
                                        rng=self._streams["eid"], mode_window=window,
                                        disagreement=loc.eid_disagreement)
        target = exploration_target(eid, loc.uniform_weight) if loc.uniform_weight else eid
        return self._reachable(target, self._eid_points)

    def _mi_score(self, points: np.ndarray) -> np.ndarray:
        theta = _belief_draw(self.pf, EER_PARTICLES, self._streams["controller"])
        p = self.likelihood.prob_contact(theta, points)
        return mutual_information(p, np.full(len(theta), 1.0 / len(theta)))
