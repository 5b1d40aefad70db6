"""``ergoloc/Localize-v0``: stage 2 (active localization) as a gymnasium environment.

The scenario's objects have been moved by the unknown ``localize.theta``; an
agent drives the robot through the search space W while the particle filter
over theta assimilates the readings through the frozen model
(:class:`~ergoloc.experiments.localize_stepper.LocalizeStepper`).  Spaces,
seeding and ``controller_action`` are those of :mod:`ergoloc.envs.base`;
the observation adds the belief:

- ``estimate`` ``(3,)``: the filter's point estimate ``(t_x, t_y, phi)``
  (the mean of the heaviest mode);
- ``covariance`` ``(9,)``: the belief's 3x3 covariance about it, row-major.

Reward: the decrease of the belief's Gaussian entropy,

    r_t = 1/2 [ln det(Sigma_{t-1} + eps I) - ln det(Sigma_t + eps I)],   eps = 1e-12,

in nats, with ``Sigma_t`` the covariance after step ``t`` (``Sigma_0`` that
of the prior particles at reset); ``eps`` keeps it finite should the
particles collapse onto one pose.  Readings that concentrate the belief give
positive rewards, a resampling or a move that spreads it negative ones; the
episode's rewards sum to the entropy lost since the start.

Terminated: the belief has converged, i.e. the standard deviation of its
translation along its widest direction, ``sqrt(lambda_max(Sigma[:2, :2]))``,
is at most ``converged_std[0]`` and that of its angle,
``sqrt(Sigma[2, 2])``, at most ``converged_std[1]``.  The default, half the
success tolerances of ``ergoloc localize`` (0.025 and 0.05 rad), puts two
standard deviations within them.  Convergence is a statement about the
belief, not the truth (a belief can converge on a wrong pose): ``info``
holds the true errors.  With ``converged_std=None`` an episode always runs
the stage's duration, like ``ergoloc localize``.

Truncated: ``localize.duration`` is up.  ``info`` adds
``translation_error`` and ``rotation_error`` (the estimate against the true
``localize.theta``, which only the simulator knows; in a world that moves,
the pose of the current time) and ``ess``.

Recommended import::

    from ergoloc.envs.localize import LocalizeEnv
"""

from __future__ import annotations

import numpy as np

from ergoloc.envs.base import StageEnv, vector_space
from ergoloc.experiments.localize_stepper import LocalizeStepper
from ergoloc.experiments.metrics import SUCCESS_TOLERANCE, pose_errors
from ergoloc.models import GridModel

#: Default belief standard deviations of convergence (translation, rotation in rad).
CONVERGED_STD = tuple(0.5 * tol for tol in SUCCESS_TOLERANCE)
#: Added to the covariance's diagonal in the reward's log-determinant.
COVARIANCE_FLOOR = 1e-12


def belief_log_det(covariance: np.ndarray) -> float:
    """``ln det(Sigma + COVARIANCE_FLOOR I)`` of a (k, k) covariance (k = 3 or 6)."""
    k = covariance.shape[0]
    return float(np.linalg.slogdet(covariance + COVARIANCE_FLOOR * np.eye(k))[1])


def belief_converged(covariance: np.ndarray, converged_std) -> bool:
    """Whether the belief's translation and angle standard deviations are within
    ``converged_std = (translation, rotation in rad)`` (in SE(3) the largest standard
    deviations of the translation and of the rotation block)."""
    v = 2 if covariance.shape[0] == 3 else 3
    translation = float(np.sqrt(max(np.linalg.eigvalsh(covariance[:v, :v])[-1], 0.0)))
    spread = (covariance[2, 2] if v == 2 else np.linalg.eigvalsh(covariance[3:, 3:])[-1])
    rotation = float(np.sqrt(max(spread, 0.0)))
    return translation <= converged_std[0] and rotation <= converged_std[1]


def _load_model(model) -> GridModel:
    if isinstance(model, GridModel):
        return model
    try:
        return GridModel.load(model)
    except (TypeError, ValueError) as err:
        raise ValueError(f"model: must be a GridModel or the path of a model.npz ({err})") \
            from None


def _check_converged_std(value) -> tuple[float, float] | None:
    if value is None:
        return None
    std = np.asarray(value, dtype=float)
    if std.shape != (2,) or not np.all(np.isfinite(std)) or np.any(std <= 0):
        raise ValueError(f"converged_std: must be None or two numbers > 0 (translation, "
                         f"rotation in rad), got {value!r}")
    return float(std[0]), float(std[1])


class LocalizeEnv(StageEnv):
    """Stage 2 of a scenario with a frozen model as an environment.

    Invalid ``duration``, ``particles`` or ``controller`` values, a scenario
    without ``[localize]`` or a model not in the scenario's dimension raise
    ``ValueError`` at :meth:`reset`.  A 3-D scenario localizes in SE(3):
    ``estimate`` has 6 entries and ``covariance`` 36.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        A scenario with a ``[localize]`` section, a bundled name
        (``"paper-2d"``) or a TOML path.
    model : GridModel or str or os.PathLike
        The measurement model of stage 1, or the path of its ``model.npz``.
    duration : float, optional
        Simulated seconds of an episode; default ``localize.duration``.
    particles : int, optional
        Default ``localize.particles``.
    controller : {"ergodic", "eer", "random", "lawnmower"}
        The controller behind :meth:`controller_action`.
    converged_std : pair of float or None
        Translation and rotation (rad) standard deviations below which the
        belief has converged and the episode terminates; None never
        terminates.
    """

    def __init__(self, scenario, model, *, duration: float | None = None,
                 particles: int | None = None, controller: str = "ergodic",
                 converged_std=CONVERGED_STD):
        super().__init__(scenario)
        self.model = _load_model(model)
        self.converged_std = _check_converged_std(converged_std)
        self._options = {"duration": duration, "particles": particles,
                         "controller": controller}

    def _stage_spaces(self) -> dict:
        k = 3 if self.scenario.dim == 2 else 6
        return {"estimate": vector_space(k), "covariance": vector_space(k * k)}

    def _make_stepper(self, seed: int) -> LocalizeStepper:
        return LocalizeStepper(self.scenario, self.model, seed=seed, **self._options)

    def _episode_started(self) -> None:
        self._log_det = belief_log_det(self._stepper.covariance)

    def _reward(self) -> float:
        before = self._log_det
        self._log_det = belief_log_det(self._stepper.covariance)
        return 0.5 * (before - self._log_det)

    def _terminated(self) -> bool:
        return (self.converged_std is not None
                and belief_converged(self._stepper.covariance, self.converged_std))

    def _stage_observation(self) -> dict:
        return {"estimate": np.array(self._stepper.estimate, dtype=np.float64),
                "covariance": np.array(self._stepper.covariance, dtype=np.float64).reshape(-1)}

    def _stage_info(self) -> dict:
        truth = self.scenario.localize.theta_at(self._stepper.obs.t)
        trans, rot = pose_errors(self._stepper.estimate, truth)
        return {"translation_error": float(trans), "rotation_error": float(rot),
                "ess": float(self._stepper.pf.ess)}
