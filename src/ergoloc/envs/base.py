"""What the two stage environments share: spaces, seeding, stepping, padded samples.

An episode is one run of a stage stepper
(:class:`~ergoloc.experiments.stepper.StageStepper`): :meth:`StageEnv.reset`
builds a new stepper with the trial seed and puts the robot at its start,
:meth:`StageEnv.step` holds the action for the scenario's ``robot.dt`` and
lets the stepper absorb the readings.  The episode is truncated when the
stage's duration is up (``round(duration / dt)`` steps).

Seeding: ``reset(seed=s)`` runs trial seed ``s``, the very streams of
``ergoloc explore``/``ergoloc localize --seed s``; ``reset()`` without a seed
draws the trial seed from the environment's ``np_random``.

Actions are the robot's controls, ``Box(-u_max, u_max)`` of shape ``(m,)``
from the scenario's dynamics (float64); an action outside it is refused.
:meth:`StageEnv.controller_action` is the action of the stage's own
controller (default: ergodic), informed as in the stage functions: taking
it every step reproduces their run.

Observations (a ``Dict``):

- ``state`` ``(n,)``: the robot's state;
- ``sample_positions`` ``(K, v)``, ``sample_readings`` ``(K,)`` (0/1) and
  ``sample_count``: the sensor samples of the last step, padded with zeros
  to ``K = ceil(rate_hz * dt) + 1`` (the most a step can bring at the
  sensor's rate, plus one for clock rounding); a step that brings more shows
  its latest ``K``, though the stage uses them all.  The start observation
  has none: the stages use the samples of the steps.

``info`` always has ``t`` (s), ``samples`` and ``contacts`` (totals of the
episode), plus what the robot reported in its own side channel
(:attr:`~ergoloc.world.robot.Observation.info`; with collision sensing
``escapes`` and ``escaping``: while the robot escapes a stall, the agent's
actions are not applied).

Recommended import::

    from ergoloc.envs.base import StageEnv
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ergoloc.experiments.scenario import Scenario, load_scenario
from ergoloc.experiments.stepper import StageStepper
from ergoloc.world.robot import Observation


def vector_space(*shape: int) -> spaces.Box:
    """An unbounded float64 ``Box`` of the given shape."""
    return spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float64)


class StageEnv(gym.Env):
    """Base of the stage environments (subclasses build the stepper and score the step).

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        A scenario, a bundled scenario name (``"paper-2d"``) or the path of a
        TOML file.

    Attributes
    ----------
    scenario : Scenario
    max_samples : int
        ``K``, the samples shown per step.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario):
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        dynamics = self.scenario.dynamics()
        u_max = np.asarray(dynamics.u_max, dtype=float)
        self.action_space = spaces.Box(-u_max, u_max, dtype=np.float64)
        rate, dt = self.scenario.sensor.rate_hz, self.scenario.robot.dt
        self.max_samples = math.ceil(rate * dt) + 1
        dim = len(dynamics.explore_index)
        self.observation_space = spaces.Dict({
            "state": vector_space(dynamics.n_state),
            "sample_positions": vector_space(self.max_samples, dim),
            "sample_readings": spaces.MultiBinary(self.max_samples),
            "sample_count": spaces.Discrete(self.max_samples + 1),
            **self._stage_spaces(),
        })
        self._stepper: StageStepper | None = None
        self._samples = self._contacts = 0

    # --- gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: trial seed ``seed`` (else one drawn from ``np_random``).

        Parameters
        ----------
        seed : int >= 0, optional
        options : None or empty dict
            The environments take no reset options.

        Returns
        -------
        observation : dict
        info : dict
        """
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options: the environment takes none, got {sorted(options)}")
        trial = seed if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self.close()
        self._stepper = self._make_stepper(trial)
        obs = self._stepper.reset()
        self._samples = self._contacts = 0
        self._episode_started()
        return self._observation(obs, 0), self._info()

    def step(self, action):
        """Hold ``action`` for ``robot.dt`` seconds.

        Returns
        -------
        observation : dict
        reward : float
        terminated : bool
        truncated : bool
            Whether the stage's duration is up.
        info : dict
        """
        if self._stepper is None:
            raise RuntimeError("reset: call reset() before step()")
        if action not in self.action_space:
            low, high = self.action_space.low.tolist(), self.action_space.high.tolist()
            raise ValueError(f"action: must be {self.action_space.shape[0]} controls within "
                             f"{low} - {high}, got {np.asarray(action).tolist()}")
        obs = self._stepper.step(np.asarray(action, dtype=float))
        count = len(obs.sample_t)
        self._samples += count
        self._contacts += int(np.sum(obs.sample_readings))
        reward = self._reward()
        return (self._observation(obs, count), reward, self._terminated(), self._stepper.done,
                self._info())

    def close(self) -> None:
        """Stop the episode's robot and end the episode (safe to call again)."""
        if self._stepper is not None:
            self._stepper.close()
            self._stepper = None

    # --- beyond gymnasium ---------------------------------------------------------------------
    @property
    def stepper(self) -> StageStepper | None:
        """The stepper of the current episode (None before :meth:`reset` and after
        :meth:`close`): its filter or learner, records and trial ``seed``."""
        return self._stepper

    def controller_action(self) -> np.ndarray:
        """The action of the stage's controller now, shape (m,).

        The controller records the state it was asked about, as in the stage
        functions; feeding its actions back reproduces their run.
        """
        if self._stepper is None:
            raise RuntimeError("reset: call reset() before controller_action()")
        return self._stepper.control()

    # --- for subclasses -----------------------------------------------------------------------
    def _stage_spaces(self) -> dict:
        """Observation spaces beyond the common ones."""
        return {}

    def _make_stepper(self, seed: int) -> StageStepper:
        raise NotImplementedError

    def _episode_started(self) -> None:
        """Set the reward's reference after :meth:`reset`."""

    def _reward(self) -> float:
        raise NotImplementedError

    def _terminated(self) -> bool:
        return False

    def _stage_observation(self) -> dict:
        return {}

    def _stage_info(self) -> dict:
        return {}

    # --- internals ----------------------------------------------------------------------------
    def _observation(self, obs: Observation, count: int) -> dict:
        k = self.max_samples
        shown = min(count, k)
        positions = np.zeros((k, self.observation_space["sample_positions"].shape[1]))
        readings = np.zeros(k, dtype=np.int8)
        if shown:
            positions[:shown] = obs.sample_positions[count - shown:]
            readings[:shown] = obs.sample_readings[count - shown:]
        return {"state": np.array(obs.state, dtype=np.float64), "sample_positions": positions,
                "sample_readings": readings, "sample_count": np.int64(shown),
                **self._stage_observation()}

    def _info(self) -> dict:
        return {**self._stepper.obs.info, "t": float(self._stepper.obs.t),
                "samples": self._samples, "contacts": self._contacts, **self._stage_info()}
