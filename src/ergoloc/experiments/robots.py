"""The robot of a scenario stage, whatever its backend.

``[robot] backend`` chooses the implementation of
:class:`ergoloc.world.robot.Robot`:

- ``kinematic``: :class:`~ergoloc.world.kinematic.KinematicRobot`, the
  scenario's dynamics with hard walls and the geometric ``overlap`` sensor;
- ``mujoco``: :class:`~ergoloc.world.physics.mujoco_robot.MujocoRobot`, a
  rolling sphere with IMU collision detection and an overhead tracker
  (optional extra ``physics``, checked by :func:`check_backend` before a
  run starts); ``[robot.options]`` is passed to it.

With ``[sensor] min_travel > 0`` either is wrapped in
:class:`~ergoloc.world.travel_gate.TravelGatedRobot`, which passes on free
readings per distance travelled instead of per unit of time.

In stage 1 the robot works in the model frame P among the objects as given;
in stage 2 in the search space W among the objects moved by the true
``localize.theta``.

Recommended import::

    from ergoloc.experiments.robots import check_backend, ground_truth, make_robot
"""

from __future__ import annotations

import importlib

import numpy as np

from ergoloc.experiments.scenario import Scenario
from ergoloc.world.escape import EscapingRobot
from ergoloc.world.travel_gate import TravelGatedRobot

#: The optional extra and the module a simulated backend needs.
BACKEND_EXTRAS = {"mujoco": ("physics", "mujoco")}


def check_backend(backend: str) -> None:
    """Fail early, before any work, when a backend's optional package is missing.

    Raises
    ------
    ValueError
        ``robot.backend: ...`` naming the extra to install.
    """
    if backend not in BACKEND_EXTRAS:
        return
    extra, module = BACKEND_EXTRAS[backend]
    try:
        importlib.import_module(module)
    except ImportError:
        raise ValueError(f"robot.backend: {backend!r} needs the optional extra {extra!r}: "
                         f"pip install 'ergoloc[{extra}]'") from None


def make_robot(scenario: Scenario, stage: str, sensor_rng: np.random.Generator,
               robot_rng: np.random.Generator):
    """Build the robot of a stage.

    Parameters
    ----------
    scenario : Scenario
    stage : {"explore", "localize"}
    sensor_rng : numpy.random.Generator
        Sensor-noise stream of the kinematic robot.
    robot_rng : numpy.random.Generator
        Noise stream of the physics backend (tracker, IMU).
    """
    check_backend(scenario.robot.backend)
    robot = _backend_robot(scenario, stage, sensor_rng, robot_rng)
    if scenario.sensor.mode == "collision":
        robot = EscapingRobot(robot, float(np.max(scenario.robot.u_max)))
    min_travel = scenario.sensor.min_travel
    return TravelGatedRobot(robot, min_travel) if min_travel > 0 else robot


def _backend_robot(scenario: Scenario, stage: str, sensor_rng: np.random.Generator,
                   robot_rng: np.random.Generator):
    backend = scenario.robot.backend
    if backend == "kinematic":
        return scenario.kinematic_robot(stage, rng=sensor_rng)
    if backend == "mujoco":
        from ergoloc.world.physics.mujoco_robot import MujocoRobot

        environment, lower, upper, x0 = scenario.stage_world(stage)
        options = dict(scenario.robot.options)
        return MujocoRobot(environment.outlines(), lower, upper, x0,
                           rate_hz=scenario.sensor.rate_hz, u_max=scenario.robot.u_max,
                           rng=robot_rng, **options)
    raise ValueError(f"{scenario.source}: robot.backend: {backend!r} is a hardware backend; "
                     "run it with the hardware loop, not the simulator")


def contact_margin(robot) -> float:
    """How far outside an object the sensing point is when the sensor fires.

    The kinematic ``overlap`` sensor fires inside objects (margin 0).  A rolling
    robot that senses collisions never enters an object: its centre, the
    tracked position, stops one body radius outside.  Stage 1 is scored
    against the objects grown by this margin, the set the sensor can report.

    Returns
    -------
    float
        Margin in domain units.
    """
    body = getattr(robot, "body", None)
    if body is None:
        return 0.0
    return float(body.radius) / float(robot.length_scale)


#: Most frames of the physics animation of a run.
PHYSICS_FRAMES = 150


def physics_record(robot, environment) -> dict | None:
    """What a physics run leaves for its animation and its penetration check.

    Parameters
    ----------
    robot : Robot
        After the run.
    environment : Environment or MovedEnvironment
        The objects of the stage.

    Returns
    -------
    dict or None
        None for a robot without physics; else ``scene`` (the MuJoCo scene),
        ``qpos`` (k, nq) and ``readings`` (k,) per sensor sample, and
        ``min_clearance``: the smallest distance between the robot's true
        surface and an object over the samples (negative: penetration), in
        domain units.
    """
    scene = getattr(robot, "scene", None)
    recorded = getattr(robot, "recorded", None)
    if scene is None or not callable(recorded):
        return None
    log = recorded()
    true = log["true_position"]
    clearance = (float(np.min(environment.signed_distance(true))) - contact_margin(robot)
                 if len(true) else None)
    return {"scene": scene, "qpos": log["qpos"], "readings": log["reading"],
            "min_clearance": clearance}


def write_physics_animation(record: dict | None, path) -> None:
    """Render the physics animation of a run headless (``MUJOCO_GL=egl`` or osmesa).

    Nothing is written for a run without physics; when no OpenGL backend
    works the renderer warns in one line and writes nothing.
    """
    if record is None or len(record["qpos"]) == 0:
        return
    from ergoloc.world.physics.render import render_animation

    stride = max(1, -(-len(record["qpos"]) // PHYSICS_FRAMES))
    render_animation(record["scene"], record["qpos"], path, readings=record["readings"],
                     stride=stride)


def ground_truth(robot, scenario: Scenario, stage: str, positions: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free contact and object index of every reported sensor sample of a run.

    Parameters
    ----------
    robot : Robot
        The robot after the run.
    scenario : Scenario
    stage : {"explore", "localize"}
    positions : ndarray, shape (k, v)
        Sample positions reported by the robot.

    Returns
    -------
    true_contact : ndarray of bool, shape (k,)
        Kinematic robot: the sensing point is inside an object.  Physics
        robot: MuJoCo reported a contact with an object since the previous
        sample (walls excluded).
    object_index : ndarray of int, shape (k,)
        The object touched, -1 for none.
    """
    recorded = getattr(robot, "recorded", None)
    if callable(recorded):
        log = recorded()
        obj = np.asarray(log["contact_object"], dtype=int)
        if "reported" in log:
            obj = obj[log["reported"]]
        obj = np.where(obj >= 0, obj, -1)
        return obj >= 0, obj
    environment = scenario.stage_world(stage)[0]
    obj = environment.object_index(positions) if len(positions) else np.zeros(0, dtype=int)
    return obj >= 0, obj
