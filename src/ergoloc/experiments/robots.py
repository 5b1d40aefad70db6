"""The robot of a scenario stage, whatever its backend.

``[robot] backend`` chooses the implementation of
:class:`ergoloc.world.robot.Robot`:

- ``kinematic``: :class:`~ergoloc.world.kinematic.KinematicRobot`, the
  scenario's dynamics with hard walls and the geometric ``overlap`` sensor;
- ``mujoco``: :class:`~ergoloc.world.physics.mujoco_robot.MujocoRobot`, a
  rolling sphere with IMU collision detection and an overhead tracker
  (optional extra ``physics``, checked by :func:`check_backend` before a
  run starts); ``[robot.options]`` is passed to it, ``[faults]
  tracker_outages`` too;
- ``sphero`` and ``ros``: the hardware robots
  :class:`~ergoloc.world.hardware.sphero.SpheroRobot` and
  :class:`~ergoloc.world.hardware.ros.RosRobot` (extras ``sphero`` and
  ``ros``), paced in real time, with the stage's box as their geofence;
  with ``dry_run`` they talk to the stand-ins of
  :mod:`ergoloc.world.hardware.fakes` on a simulated clock instead, and
  need neither extra.

With ``[sensor] mode = "collision"`` the robot is wrapped in
:class:`~ergoloc.world.escape.EscapingRobot`, which backs away from a stall.
With ``[faults] dropout > 0`` a simulated robot is wrapped in
:class:`~ergoloc.world.faults.DropoutRobot`, which loses samples.  With
``[sensor] min_travel > 0`` any robot is wrapped in
:class:`~ergoloc.world.travel_gate.TravelGatedRobot`, which passes on free
readings per distance travelled instead of per unit of time.

In stage 1 the robot works in the model frame P among the objects as given;
in stage 2 in the search space W among the objects moved by the true
``localize.theta``, which the simulated backends move again at the times of
``[[localize.moves]]``.

Recommended import::

    from ergoloc.experiments.robots import check_backend, ground_truth, make_robot
"""

from __future__ import annotations

import importlib

import numpy as np

from ergoloc.experiments.scenario import Scenario
from ergoloc.names import HARDWARE_BACKENDS
from ergoloc.world.escape import EscapingRobot
from ergoloc.world.faults import DropoutRobot
from ergoloc.world.transform import inverse, relative_motion
from ergoloc.world.travel_gate import TravelGatedRobot

#: The optional extra and the module a backend needs.
BACKEND_EXTRAS = {"mujoco": ("physics", "mujoco"), "sphero": ("sphero", "spherov2"),
                  "ros": ("ros", "roslibpy")}


def check_dry_run(scenario: Scenario, dry_run: bool) -> None:
    """Refuse a dry run of a simulated backend (it has no hardware to stand in for).

    Raises
    ------
    ValueError
        ``dry_run: ...``.
    """
    backend = scenario.robot.backend
    if dry_run and backend not in HARDWARE_BACKENDS:
        raise ValueError(f"dry_run: only for the hardware backends "
                         f"({', '.join(HARDWARE_BACKENDS)}); {scenario.source} has "
                         f"robot.backend = {backend!r}, which is simulated already")


def check_simulated(scenario: Scenario, what: str) -> None:
    """Refuse a hardware backend where many or unattended runs would drive the robot.

    Raises
    ------
    ValueError
        ``robot.backend: ...`` naming ``what`` (e.g. ``"compare"``).
    """
    backend = scenario.robot.backend
    if backend in HARDWARE_BACKENDS:
        raise ValueError(f"robot.backend: {what} runs simulated robots only, {scenario.source} "
                         f"has the hardware backend {backend!r}; run `ergoloc explore` and "
                         "`ergoloc localize` on the robot")


def check_backend(backend: str, dry_run: bool = False) -> None:
    """Fail early, before any work, when a backend's optional package is missing.

    A dry run of a hardware backend needs no extra.

    Raises
    ------
    ValueError
        ``robot.backend: ...`` naming the extra to install.
    """
    if backend not in BACKEND_EXTRAS or (dry_run and backend in HARDWARE_BACKENDS):
        return
    extra, module = BACKEND_EXTRAS[backend]
    try:
        importlib.import_module(module)
    except ImportError:
        raise ValueError(f"robot.backend: {backend!r} needs the optional extra {extra!r}: "
                         f"pip install 'ergoloc[{extra}]'") from None


def make_robot(scenario: Scenario, stage: str, sensor_rng: np.random.Generator,
               robot_rng: np.random.Generator, faults_rng: np.random.Generator | None = None,
               dry_run: bool = False):
    """Build the robot of a stage.

    Parameters
    ----------
    scenario : Scenario
    stage : {"explore", "localize"}
    sensor_rng : numpy.random.Generator
        Sensor-noise stream of the kinematic robot.
    robot_rng : numpy.random.Generator
        Noise stream of the physics backend (tracker, IMU).
    faults_rng : numpy.random.Generator, optional
        Stream of the injected faults; needed when ``[faults] dropout > 0``.
    dry_run : bool
        A hardware backend against the stand-ins (see the module docstring).
    """
    check_dry_run(scenario, dry_run)
    check_backend(scenario.robot.backend, dry_run)
    robot = _backend_robot(scenario, stage, sensor_rng, robot_rng, dry_run)
    if scenario.sensor.mode == "collision":
        robot = EscapingRobot(robot, float(np.max(scenario.robot.u_max)))
    dropout = scenario.faults.dropout
    if dropout > 0:
        if faults_rng is None:
            raise ValueError("faults_rng: required when faults.dropout > 0")
        robot = DropoutRobot(robot, dropout, faults_rng)
    min_travel = scenario.sensor.min_travel
    return TravelGatedRobot(robot, min_travel) if min_travel > 0 else robot


def _backend_robot(scenario: Scenario, stage: str, sensor_rng: np.random.Generator,
                   robot_rng: np.random.Generator, dry_run: bool):
    backend = scenario.robot.backend
    if backend == "kinematic":
        return scenario.kinematic_robot(stage, rng=sensor_rng)
    environment, lower, upper, x0 = scenario.stage_world(stage)
    options = dict(scenario.robot.options)
    common = {"rate_hz": scenario.sensor.rate_hz, "u_max": scenario.robot.u_max}
    if backend == "mujoco":
        from ergoloc.world.physics.mujoco_robot import MujocoRobot

        moves = ([(m.at, relative_motion(scenario.localize.theta, m.theta))
                  for m in scenario.localize.moves] if stage == "localize" else [])
        return MujocoRobot(environment.outlines(), lower, upper, x0, rng=robot_rng,
                           tracker_outages=scenario.faults.tracker_outages, moves=moves,
                           **common, **options)
    common["geofence"] = (lower, upper)
    if dry_run:
        from ergoloc.world.hardware.fakes import dry_run_robot

        return dry_run_robot(backend, environment, lower, upper, x0, **common, **options)
    if backend == "sphero":
        from ergoloc.world.hardware.sphero import SpheroRobot

        return SpheroRobot(x0, **common, **options)
    from ergoloc.world.hardware.ros import RosRobot

    return RosRobot(**common, **options)


def run_conditions(robot, scenario: Scenario, dry_run: bool = False) -> dict:
    """What a run's metrics add about how it ran: hardware, dry run, injected faults.

    Returns
    -------
    dict
        Empty for a simulated run without faults (its metrics stay as they
        were); else ``backend``, ``dry_run`` and ``late_step_stops`` (how
        often the next step came too late and the watchdog stopped the
        robot) for a hardware robot, ``faults`` (the ``[faults]`` table)
        when any is configured, and ``pose_holds``, how often a stale pose
        stopped a robot that has a pose to lose (see
        :class:`~ergoloc.world.robot.RunRecord`).
    """
    record = robot.run_record()
    out: dict = {}
    if robot.description.hardware:
        out.update(backend=scenario.robot.backend, dry_run=bool(dry_run),
                   late_step_stops=int(record.late_step_stops))
    if scenario.faults.any:
        out["faults"] = scenario.faults.model_dump()
    if out and record.pose_holds is not None:
        out["pose_holds"] = int(record.pose_holds)
    return out


def closing_metrics(physics: dict | None, conditions: dict, duration: float, wall: float
                    ) -> dict:
    """The last entries of a stage's metrics.json.

    Parameters
    ----------
    physics : dict or None
        :func:`physics_record` of the run.
    conditions : dict
        :func:`run_conditions` of the run.
    duration, wall : float
        Simulated and wall-clock seconds of the run.

    Returns
    -------
    dict
        ``min_clearance`` (a physics run only), the conditions, ``sim_time_s``
        and ``wall_time_s``.
    """
    return {
        **({} if physics is None else {"min_clearance": physics["min_clearance"]}),
        **conditions,
        "sim_time_s": float(duration),
        "wall_time_s": float(wall),
    }


#: Most frames of the physics animation of a run.
PHYSICS_FRAMES = 150


def physics_record(robot, environment) -> dict | None:
    """What a physics run leaves for its animation and its penetration check.

    Parameters
    ----------
    robot : Robot
        After the run.
    environment : Environment or MovedEnvironment
        The objects of the stage at its start; in a world that moved during
        the run, the log's ``objects_pose`` tells where they were at each
        sample.

    Returns
    -------
    dict or None
        None for a robot without physics (no ``scene`` in its
        :meth:`~ergoloc.world.robot.Robot.run_record`); else ``scene``,
        ``qpos`` (k, nq), ``objects_pose`` (k, 3) and ``readings`` (k,) per
        sensor sample, and ``min_clearance``: the smallest distance between
        the robot's true surface and an object (where it was then) over the
        samples (negative: penetration), in domain units.
    """
    record = robot.run_record()
    if record.scene is None:
        return None
    log = record.log
    true, poses = log["true_position"], log["objects_pose"]
    margin = robot.description.contact_margin
    clearance = (min(_clearance(environment, true[np.all(poses == pose, axis=1)], pose)
                     for pose in np.unique(poses, axis=0)) - margin if len(true) else None)
    return {"scene": record.scene, "qpos": log["qpos"], "objects_pose": poses,
            "readings": log["reading"], "min_clearance": clearance}


def _clearance(environment, points: np.ndarray, motion: np.ndarray) -> float:
    """Smallest signed distance from ``points`` to the objects moved by the rigid motion
    ``motion = (t_x, t_y, phi)`` about the origin."""
    if np.any(motion):
        points = inverse(motion, points, np.zeros(2))
    return float(np.min(environment.signed_distance(points)))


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
                     objects_pose=record["objects_pose"],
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
        sample (walls excluded), from its run record.  Hardware robot: the
        reported position is within the contact margin plus the sample
        travel of its description of an object of the scenario (the
        surveyed layout; moved by ``localize.theta`` in stage 2).
    object_index : ndarray of int, shape (k,)
        The object touched, -1 for none.
    """
    log = robot.run_record().log
    if "contact_object" in log:
        obj = np.asarray(log["contact_object"], dtype=int)
        if "reported" in log:
            obj = obj[log["reported"]]
        obj = np.where(obj >= 0, obj, -1)
        return obj >= 0, obj
    environment = scenario.stage_world(stage)[0]
    description = robot.description
    reach = description.contact_margin + description.sample_travel
    obj = _nearby_object(environment, positions, reach)
    return obj >= 0, obj


def _nearby_object(environment, positions: np.ndarray, margin: float) -> np.ndarray:
    """Index of the first object within ``margin`` of each position, -1 for none."""
    if not len(positions):
        return np.zeros(0, dtype=int)
    if margin <= 0:
        return environment.object_index(positions)
    near = environment.object_distances(positions) <= margin
    return np.where(near.any(axis=0), np.argmax(near, axis=0), -1)
