"""The free-form option tables of a scenario, checked against what receives them.

``[robot.options]`` is passed to the robot class of ``[robot] backend`` and
``[explore.learner_options]`` to the learner of ``[explore] learner``.  Their
keys are checked when the file is loaded: against the constructor parameters
of the receiving class (:func:`inspect.signature`; for a learner, the
estimator's parameter names), less those a run fills in from the rest of the
scenario.  A robot parameter annotated with a dataclass (e.g. the MuJoCo
robot's ``collision``, a :class:`~ergoloc.world.physics.collision.CollisionConfig`
or a mapping) takes a sub-table whose keys are checked against the
dataclass fields.  A learner's values are checked at load time too, by the
estimator's own ``check_params``; a robot's when the robot is built.

Each function returns the problems found as ``(location, message)`` pairs,
the location a tuple of keys inside the table.

Recommended import::

    from ergoloc.experiments.options import learner_option_problems, robot_option_problems
"""

from __future__ import annotations

import dataclasses
import inspect
import typing
from collections.abc import Mapping

from ergoloc.models import learner_parameters, make_model
from ergoloc.validation import InvalidValue

#: Robot constructor parameters a run fills in from the scenario, by backend.
SUPPLIED_TO_ROBOT = {
    "mujoco": ("objects", "lower", "upper", "x0", "rate_hz", "u_max", "rng", "tracker_outages",
               "moves"),
    "sphero": ("x0", "rate_hz", "u_max", "geofence"),
    "ros": ("rate_hz", "u_max", "geofence"),
}
#: Learner parameters a run fills in (the domain box, the seed of the trial, the sensor's
#: noise rates from `[sensor]`).
SUPPLIED_TO_LEARNER = ("false_negative", "false_positive", "random_state")

Problem = tuple[tuple[str, ...], str]


def robot_class(backend: str):
    """The class that receives ``[robot.options]``; ``None`` for the kinematic robot."""
    if backend == "mujoco":
        from ergoloc.world.physics.mujoco_robot import MujocoRobot

        return MujocoRobot
    if backend == "sphero":
        from ergoloc.world.hardware.sphero import SpheroRobot

        return SpheroRobot
    if backend == "ros":
        from ergoloc.world.hardware.ros import RosRobot

        return RosRobot
    return None


def _table_fields(annotation) -> tuple[str, ...] | None:
    """Field names of the dataclass an annotation admits, else ``None``."""
    for candidate in typing.get_args(annotation) or (annotation,):
        if dataclasses.is_dataclass(candidate):
            return tuple(f.name for f in dataclasses.fields(candidate))
    return None


def robot_options(backend: str) -> dict[str, tuple[str, ...] | None]:
    """The keys ``[robot.options]`` accepts for a backend.

    Returns
    -------
    dict
        Option name -> the keys of its sub-table for an option that takes a
        dataclass, else ``None``; empty for the kinematic backend, which
        takes no options.
    """
    cls = robot_class(backend)
    if cls is None:
        return {}
    hints = typing.get_type_hints(cls.__init__)
    return {name: _table_fields(hints.get(name))
            for name, param in inspect.signature(cls).parameters.items()
            if name not in SUPPLIED_TO_ROBOT[backend]
            and param.kind not in (param.VAR_POSITIONAL, param.VAR_KEYWORD)}


def robot_option_problems(backend: str, options: Mapping) -> list[Problem]:
    """Unknown keys of ``[robot.options]`` (and of its sub-tables) for a backend."""
    accepted = robot_options(backend)
    if not accepted:
        return [((key,), f"the {backend} backend takes no options") for key in options]
    problems = []
    for key, value in options.items():
        if key not in accepted:
            problems.append(((key,), f"unknown option of the {backend} backend; allowed: "
                                     f"{', '.join(sorted(accepted))}"))
            continue
        fields = accepted[key]
        if fields is None:
            continue
        if not isinstance(value, Mapping):
            problems.append(((key,), f"must be a table, got {value!r}"))
            continue
        problems.extend(((key, sub), f"unknown setting; allowed: {', '.join(sorted(fields))}")
                        for sub in value if sub not in fields)
    return problems


def learner_option_problems(learner: str, options: Mapping) -> list[Problem]:
    """Unknown keys of ``[explore.learner_options]`` for a learner."""
    allowed = [p for p in learner_parameters(learner) if p not in SUPPLIED_TO_LEARNER]
    return [((key,), f"unknown option of learner {learner!r}; allowed: {', '.join(allowed)}")
            for key in options if key not in allowed]


def learner_value_problems(learner: str, lower, upper, options: Mapping) -> list[Problem]:
    """The first bad value of ``[explore.learner_options]`` (keys known), by the learner's rules.

    The estimator is built on the domain box ``lower, upper`` and checks its
    parameters as its ``fit`` would (:meth:`~ergoloc.models.base.ContactModel.check_params`);
    the error (:class:`~ergoloc.validation.InvalidValue`) is placed at its field when
    that is an option of the table, else (or for any other ``ValueError``) at the table.
    """
    try:
        make_model(learner, lower, upper, **options).check_params()
    except InvalidValue as err:
        return [((err.field,), err.rule) if err.field in options else ((), str(err))]
    except ValueError as err:
        return [((), str(err))]
    return []
