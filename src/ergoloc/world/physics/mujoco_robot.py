"""MuJoCo simulation of the paper's Sphero SPRK experiment (Sec. VIII, Fig. 7-8).

:class:`MujocoRobot` implements :class:`ergoloc.world.robot.Robot` with a
rolling sphere among static objects (:mod:`~ergoloc.world.physics.scene`).
The controller only sees a double integrator; everything in between is
modelled the way the real system works:

1. Command.  ``u`` (domain units / s^2, ``|u_i| <= u_max``) applied for
   ``duration`` becomes a desired velocity ``v_d``
   (:class:`~ergoloc.world.physics.drive.VelocityCommand`) and then a Sphero
   command: heading ``atan2(v_d)`` and speed ``|v_d|``.
2. Drive.  The robot is driven the way a Sphero is: an internal drive tracks
   the commanded heading and speed
   (:class:`~ergoloc.world.physics.drive.SpheroDrive`) and realizes the
   acceleration ``a`` it asks for as a rolling torque on the shell,
   ``tau = (I + m R^2) / R * (z x a)``, the torque that gives a sphere
   rolling without slip the acceleration ``a``.  Torque, not a force at the
   centre, is chosen because that is what the internal wheels exert: the
   floor's friction moves the robot, so against an object the shell spins,
   slips and pushes like a real Sphero.
3. Collision sensing.  An accelerometer site at the shell centre feeds the
   IMU-style detector (:mod:`~ergoloc.world.physics.collision`), evaluated
   at ``collision.imu_rate_hz``; reported collisions are latched until the
   next sensor sample.  MuJoCo's contact list is used only for the
   ground-truth fields of the log of :meth:`MujocoRobot.run_record`.
4. Position.  A simulated overhead camera
   (:mod:`~ergoloc.world.physics.tracker`) with noise and latency; the state
   ``[position, velocity]`` given to the controller is its alpha-beta
   estimate (predicted forward by the latency with ``tracker.predict``).

Sensor samples are taken at ``k / rate_hz`` since reset: reading 1 if a
collision was reported since the previous sample, state from the tracker's
estimate at the sample time.  The position of a sample is the tracker's
estimate at the sample time, except with ``reading_position = "event"``
for a reading 1: then it is the estimate at the instant the IMU reported the
(first) collision, the time stamp a real system attaches to a collision
event, so a reading is not placed where the robot rebounded to by the next
sample.  Time advances in whole physics steps, so
``duration`` must be a multiple of ``dt_physics``.

Tracker outages (``tracker_outages``, the scenario's ``[faults]``): no
frame is captured within the given intervals.  Once the last delivered
frame is older than ``pose_timeout`` the robot is stopped and held, with no
sensor sample taken, as the hardware loop does
(:class:`~ergoloc.world.pose_hold.PoseHold`); when frames are back the next
step commands it again.

A world that moves (``moves``): at each move's time the objects jump by a
rigid motion (:class:`~ergoloc.world.physics.moving.ObjectMoves`), before
the physics step that reaches that time (so a sample taken then sees the
moved objects); a robot an object lands on is put at the nearest free
place, at rest.  The log of :meth:`MujocoRobot.run_record` has the objects'
motion at each sample (``objects_pose``).

Randomness (tracker and IMU noise) comes only from the generator given to
the constructor or created by ``reset(seed)``; runs are bit-for-bit
repeatable.

Recommended import::

    from ergoloc.world.physics.mujoco_robot import MujocoRobot
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ergoloc.validation import check_choice, check_generator, check_positive, check_settings
from ergoloc.world.faults import check_outages, in_outage
from ergoloc.world.physics.collision import CollisionConfig, CollisionDetector, body_frame
from ergoloc.world.physics.drive import SpheroDrive, VelocityCommand, heading_speed
from ergoloc.world.physics.moving import ObjectMoves
from ergoloc.world.physics.scene import (
    IMU_SENSOR,
    IMU_SITE,
    OBJECTS_BODY,
    ROBOT_BODY,
    ROBOT_GEOM,
    SpheroBody,
    build_scene,
)
from ergoloc.world.physics.tracker import OverheadTracker, TrackerConfig
from ergoloc.world.pose_hold import PoseHold
from ergoloc.world.robot import (
    NO_GENERATOR,
    Lifecycle,
    Observation,
    RobotDescription,
    RunRecord,
)

_EPS_T = 1e-9
READING_POSITIONS = ("sample", "event")
BUMP_MERGE_GAP = 0.25
"""Contacts less than this many seconds apart form one bump (rebounds), s."""


def import_mujoco():
    """Import :mod:`mujoco` or raise ImportError with a one-line install hint."""
    try:
        import mujoco
    except ImportError as err:
        raise ImportError(
            "MujocoRobot needs MuJoCo: pip install 'ergoloc[physics]'"
        ) from err
    return mujoco


class MujocoRobot:
    """Simulated Sphero SPRK with IMU collision sensing and an overhead tracker.

    Parameters
    ----------
    objects : sequence
        Static objects: shapes with ``outline(n)`` or ``(n, 2)`` polygons
        (domain units).
    lower, upper : array_like, shape (2,)
        Domain bounds (domain units); walls stand at the bounds.
    x0 : array_like, shape (2,) or (4,)
        Start position, or a double-integrator state at rest
        ``[position, 0, 0]``.
    dt_physics : float
        Physics step (s).
    rate_hz : float
        Contact-sensor sample rate (Hz).
    collision : CollisionConfig or mapping, optional
    tracker : TrackerConfig or mapping, optional
    drive : SpheroDrive or mapping, optional
    body : SpheroBody or mapping, optional
    rng : numpy.random.Generator, optional
        Noise source; without it :meth:`reset` needs a seed.
    command_mode : {"integrate", "feedback"}
        How ``u`` becomes a velocity command (see ``drive``).
    u_max : float
        Bound on ``|u_i|`` (domain units / s^2).
    length_scale : float
        Metres per domain unit.
    walls : bool
        Arena walls at the domain bounds.  Default none: walls are collisions
        that do not move with the objects, learned in P and wrong in W; the
        controller's barrier keeps the robot in the box.
    reading_position : {"sample", "event"}
        Where a reading 1 is placed: the position estimate at the sensor
        sample, or (default) at the IMU event (see the module docstring),
        where a real system time-stamps a collision.
    object_height : float
        Height of the object prisms (m).
    n_outline : int
        Outline points asked from shapes.
    tracker_outages : sequence of (float, float)
        Intervals ``[start, end)`` (s since reset) without tracker frames.
    pose_timeout : float
        Age (s) of the last tracker frame beyond which the robot is stopped
        until frames are back.
    moves : sequence of (float, array_like)
        ``(at, motion)``: from ``at`` (s since reset) on, the objects are
        moved by the rigid motion ``motion = (t_x, t_y, phi)``,
        ``x -> R(phi) x + t`` (domain units), from where they were given.

    Attributes
    ----------
    description : RobotDescription
        Controls of length 2; contact margin the body radius in domain units
        (the tracked centre stops that far from an object); sample travel 0
        (the log holds the true contacts).
    scene : Scene
        The MuJoCo scene (also in :meth:`run_record`).
    """

    def __init__(
        self,
        objects,
        lower,
        upper,
        x0,
        dt_physics: float = 0.002,
        rate_hz: float = 20.0,
        collision: CollisionConfig | Mapping | None = None,
        tracker: TrackerConfig | Mapping | None = None,
        drive: SpheroDrive | Mapping | None = None,
        body: SpheroBody | Mapping | None = None,
        rng: np.random.Generator | None = None,
        command_mode: str = "integrate",
        u_max: float = 1.0,
        length_scale: float = 1.0,
        walls: bool = False,
        reading_position: str = "event",
        object_height: float = 0.1,
        n_outline: int = 64,
        tracker_outages=(),
        pose_timeout: float = 0.5,
        moves=(),
    ):
        mujoco = import_mujoco()
        self.tracker_outages = check_outages(tracker_outages)
        self.hold = PoseHold(pose_timeout)
        check_positive("rate_hz", rate_hz)
        self.reading_position = check_choice("reading_position", reading_position,
                                             READING_POSITIONS)
        if rng is not None:
            check_generator("rng", rng)
        self.collision_config = check_settings("collision", collision, CollisionConfig)
        self.tracker_config = check_settings("tracker", tracker, TrackerConfig)
        self.drive = check_settings("drive", drive, SpheroDrive)
        self.body = check_settings("body", body, SpheroBody)
        self.rate_hz = float(rate_hz)
        self.dt_physics = float(dt_physics)
        state0 = np.asarray(x0, dtype=float)
        if state0.shape == (4,):
            if np.any(state0[2:] != 0):
                raise ValueError(f"x0: a (4,) start state must be at rest, got {state0}")
            state0 = state0[:2]
        self.x0 = state0
        self.scene = build_scene(
            objects,
            lower,
            upper,
            state0,
            dt_physics=dt_physics,
            length_scale=length_scale,
            body=self.body,
            walls=walls,
            object_height=object_height,
            n_outline=n_outline,
            movable=bool(moves),
        )
        self.object_moves = ObjectMoves(moves, self.scene)
        self.length_scale = self.scene.length_scale
        self.command = VelocityCommand(
            self.drive.max_speed / self.length_scale, u_max, command_mode
        )
        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(self.scene.xml)
        self.data = mujoco.MjData(self.model)
        self._body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_BODY)
        self._robot_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, ROBOT_GEOM)
        self._site_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, IMU_SITE)
        self._objects_mocap = (int(self.model.body_mocapid[mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_BODY, OBJECTS_BODY)]) if moves else -1)
        sensor_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, IMU_SENSOR)
        self._sensor_adr = int(self.model.sensor_adr[sensor_id])
        self._geom_object = np.full(self.model.ngeom, -1, dtype=int)
        for name, index in self.scene.geom_object.items():
            gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)
            self._geom_object[gid] = index
        self._geom_object_list = self._geom_object.tolist()
        inertia = float(self.model.body_inertia[self._body_id][0])
        r = self.body.radius
        self._torque_gain = (inertia + float(self.model.body_mass[self._body_id]) * r * r) / r
        self._rng_given = rng
        self.rng = rng
        self._lifecycle = Lifecycle()
        self.description = RobotDescription(n_control=2,
                                            contact_margin=self.body.radius / self.length_scale)
        self.detector = CollisionDetector(self.collision_config)
        self.tracker = OverheadTracker(self.tracker_config)
        self._reset_state()

    # ------------------------------------------------------------------ state
    def _reset_state(self) -> None:
        self._n = 0
        self._psi = 0.0
        self._psi_cmd = 0.0
        self._speed_cmd = 0.0
        self._v_cmd = np.zeros(2)
        self._imu_sum = np.zeros(2)
        self._imu_count = 0
        self._next_imu = 1
        self._next_sample = 1
        self._latched_event = False
        self._event_position: np.ndarray | None = None
        self._latched_contact = False
        self._latched_object = -1
        self._in_contact = False
        self._log: dict[str, list] = {
            k: []
            for k in (
                "t",
                "position",
                "velocity",
                "reading",
                "true_position",
                "contact",
                "contact_object",
                "command_velocity",
                "qpos",
                "objects_pose",
            )
        }
        self._detections: list[float] = []
        self._bumps: list[list[float]] = []

    def _true_position(self) -> np.ndarray:
        return self.data.qpos[0:2].copy()

    def reset(self, seed: int | None = None) -> Observation:
        """Put the robot at rest at ``x0`` and return the first observation.

        Parameters
        ----------
        seed : int, optional
            Seed of a fresh noise generator; without it the generator given
            to the constructor continues.
        """
        self._lifecycle.check_reset()
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        elif self._rng_given is None:
            raise ValueError(NO_GENERATOR)
        mj = self._mj
        mj.mj_resetData(self.model, self.data)
        self.data.qpos[0:2] = self.x0 * self.length_scale
        self.data.qpos[2] = self.body.radius
        self.data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        mj.mj_forward(self.model, self.data)
        self.object_moves.reset()
        self._reset_state()
        self.command.reset()
        self.detector.reset()
        self.tracker.reset(0.0, self._true_position())
        self.hold.reset()
        self._lifecycle.start()
        p = self.x0.copy()
        return Observation(t=0.0, state=np.r_[p, 0.0, 0.0], position=p)

    @property
    def t(self) -> float:
        """Simulated time since reset (s)."""
        return self._n * self.dt_physics

    # -------------------------------------------------------------- stepping
    def _n_steps(self, duration: float) -> int:
        duration = check_positive("duration", duration)
        n = round(duration / self.dt_physics)
        if n < 1 or abs(n * self.dt_physics - duration) > 1e-6 * self.dt_physics:
            raise ValueError(
                f"duration: must be a multiple of dt_physics={self.dt_physics}, got {duration}"
            )
        return n

    def _physics_step(self) -> None:
        mj, d = self._mj, self.data
        drive = self.drive
        dt = self.dt_physics
        self._psi = drive.slew_heading(self._psi, self._psi_cmd, dt)
        qvel = d.qvel
        ax, ay = drive.acceleration(
            self._psi, self._psi_cmd, self._speed_cmd, float(qvel[0]), float(qvel[1])
        )
        k = self._torque_gain
        d.xfrc_applied[self._body_id, 3] = -k * ay
        d.xfrc_applied[self._body_id, 4] = k * ax
        v_before = d.qvel[0:3].copy()
        mj.mj_step(self.model, d)
        self._n += 1
        acc = d.site_xmat[self._site_id].reshape(3, 3) @ d.sensordata[
            self._sensor_adr : self._sensor_adr + 3
        ]
        self._imu_sum += acc[0:2]
        self._imu_count += 1
        self._record_contacts(v_before)

    def _move_objects(self) -> None:
        """Make the next move of the objects (see the module docstring)."""
        tx, ty, phi = self.object_moves.advance()
        s, d = self.length_scale, self.data
        d.mocap_pos[self._objects_mocap] = (tx * s, ty * s, 0.0)
        d.mocap_quat[self._objects_mocap] = (np.cos(phi / 2), 0.0, 0.0, np.sin(phi / 2))
        p = self._true_position() / s
        radius = self.body.radius / s
        if self.object_moves.clearance(p)[0] < radius:
            d.qpos[0:2] = self.object_moves.free_place(p, radius) * s
            d.qvel[:] = 0.0
        self._mj.mj_forward(self.model, d)

    def _obstacle_contact(self) -> tuple[int, np.ndarray] | None:
        """(object index, contact normal (3,)) of a robot-obstacle contact, or None.

        The robot is the only moving body, so every contact involves it and
        the other geom of a pair is ``geom1 + geom2 - robot``.
        """
        d = self.data
        if not d.ncon:
            return None
        pairs = d.contact.geom.tolist()
        for i, (g1, g2) in enumerate(pairs):
            other = g1 + g2 - self._robot_geom
            if self._geom_object_list[other] != -1:
                return self._geom_object_list[other], d.contact.frame[i, 0:3].copy()
        return None

    def _record_contacts(self, v_before: np.ndarray) -> None:
        """Update the ground-truth contact latch and bump list after a step."""
        t = self.t
        hit = self._obstacle_contact()
        touching = hit is not None
        if touching:
            obj, normal = hit
            self._latched_contact = True
            if self._latched_object == -1:
                self._latched_object = obj
            if not self._in_contact:
                speed = abs(float(np.dot(v_before, normal)))
                if self._bumps and t - self._bumps[-1][1] <= BUMP_MERGE_GAP:
                    self._bumps[-1][1] = t
                else:
                    self._bumps.append([t, t, float(obj), speed])
            else:
                self._bumps[-1][1] = t
        self._in_contact = touching

    def _imu_sample(self) -> None:
        t = self.t
        a_mean = self._imu_sum / max(self._imu_count, 1)
        self._imu_sum = np.zeros(2)
        self._imu_count = 0
        f = self._speed_cmd / self.drive.max_speed
        if self.detector.process(t, body_frame(a_mean, self._psi), f, self.rng):
            if not self._latched_event:
                self._event_position = self.tracker.estimate(t)[0]
            self._latched_event = True
            self._detections.append(t)

    def _check_pose(self, t: float) -> None:
        """Stop the robot while the tracker's last frame is stale (see the module docstring)."""
        if self.hold.check(t - self.tracker.filter.t) == "stop":
            self._speed_cmd = 0.0
            self._v_cmd = np.zeros(2)
            self.command.reset()

    def _sensor_sample(self, out: dict) -> None:
        if self.hold.holding:  # no pose to place a reading at
            self._latched_event = False
            self._event_position = None
            self._latched_contact = False
            self._latched_object = -1
            return
        p_m, v_m = self.tracker.estimate(self.t)
        if self._latched_event and self.reading_position == "event":
            p_m = self._event_position
        p = p_m / self.length_scale
        v = v_m / self.length_scale
        log = self._log
        log["t"].append(self.t)
        log["position"].append(p)
        log["velocity"].append(v)
        log["reading"].append(int(self._latched_event))
        log["true_position"].append(self._true_position() / self.length_scale)
        log["contact"].append(int(self._latched_contact))
        log["contact_object"].append(self._latched_object)
        log["command_velocity"].append(self._v_cmd.copy())
        log["qpos"].append(self.data.qpos.copy())
        log["objects_pose"].append(self.object_moves.pose.copy())
        out["t"].append(self.t)
        out["p"].append(p)
        out["y"].append(int(self._latched_event))
        self._latched_event = False
        self._event_position = None
        self._latched_contact = False
        self._latched_object = -1

    def step(self, u, duration: float) -> Observation:
        """Apply the acceleration command ``u`` for ``duration`` seconds.

        Parameters
        ----------
        u : array_like, shape (2,)
            Double-integrator acceleration (domain units / s^2).
        duration : float
            Seconds; a multiple of ``dt_physics``.

        Returns
        -------
        Observation
            ``state = [tracked position, estimated velocity]`` (4,) and the
            sensor samples taken during the step.
        """
        self._lifecycle.check_step()
        n_steps = self._n_steps(duration)
        _, v_hat = self.tracker.estimate()
        v_d = self.command.update(u, float(duration), v_hat / self.length_scale)
        self._v_cmd = v_d
        self._psi_cmd, self._speed_cmd = heading_speed(v_d * self.length_scale, self._psi_cmd)
        if self.hold.holding:
            self._speed_cmd = 0.0
        imu_period = 1.0 / self.collision_config.imu_rate_hz
        sample_period = 1.0 / self.rate_hz
        out: dict[str, list] = {"t": [], "p": [], "y": []}
        for _ in range(n_steps):
            if self.object_moves.due(self.t + self.dt_physics):
                self._move_objects()
            self._physics_step()
            t = self.t
            while self._next_imu * imu_period <= t + _EPS_T:
                self._imu_sample()
                self._next_imu += 1
            if self.tracker.frame_due(t) and not (self.tracker_outages
                                                  and in_outage(self.tracker_outages, t)):
                self.tracker.capture(t, self._true_position(), self.rng)
            self.tracker.deliver(t)
            self._check_pose(t)
            while self._next_sample * sample_period <= t + _EPS_T:
                self._sensor_sample(out)
                self._next_sample += 1
        p_m, v_m = self.tracker.estimate(self.t)
        p = p_m / self.length_scale
        return Observation(
            t=self.t,
            state=np.r_[p, v_m / self.length_scale],
            position=p,
            sample_t=np.asarray(out["t"], dtype=float),
            sample_positions=np.asarray(out["p"], dtype=float).reshape(-1, 2),
            sample_readings=np.asarray(out["y"], dtype=int),
        )

    def close(self) -> None:
        """Nothing to release; the simulated robot simply stops and refuses to run."""
        if self._lifecycle.close():
            self._speed_cmd = 0.0

    # ------------------------------------------------------------- records
    def run_record(self) -> RunRecord:
        """The run since reset: the log, the scene and the stale-pose holds.

        Returns
        -------
        RunRecord
            ``scene`` (the MuJoCo scene of the ``qpos`` rows), ``pose_holds``
            (tracker outages that stopped the robot) and the ``log`` of
            everything sampled, ready for ``numpy.savez``.  Per sensor sample
            (k rows): ``t``, ``position`` (k, 2) and
            ``velocity`` (k, 2) as estimated from the tracker, ``reading``
            (detector), ``command_velocity`` (k, 2) ``v_d``, and ground truth
            from the physics: ``true_position`` (k, 2), ``contact`` (MuJoCo
            contact with an object or wall since the previous sample),
            ``contact_object`` (object index, -2 wall, -1 none), ``qpos``
            (k, 7), ``objects_pose`` (k, 3) the objects' rigid motion (zero
            until a move).  Per event: ``detection_t`` (E,) times of reported
            collisions; ``bump_start``, ``bump_end``, ``bump_object``,
            ``bump_speed`` (B,) true contact episodes (contacts less than
            ``BUMP_MERGE_GAP`` apart merged) with the approach speed along the contact
            normal at onset (m/s).  Positions are in domain units.
        """
        log = self._log
        out = {
            "t": np.asarray(log["t"], dtype=float),
            "position": np.asarray(log["position"], dtype=float).reshape(-1, 2),
            "velocity": np.asarray(log["velocity"], dtype=float).reshape(-1, 2),
            "reading": np.asarray(log["reading"], dtype=int),
            "true_position": np.asarray(log["true_position"], dtype=float).reshape(-1, 2),
            "contact": np.asarray(log["contact"], dtype=int),
            "contact_object": np.asarray(log["contact_object"], dtype=int),
            "command_velocity": np.asarray(log["command_velocity"], dtype=float).reshape(-1, 2),
            "qpos": np.asarray(log["qpos"], dtype=float).reshape(-1, self.model.nq),
            "objects_pose": np.asarray(log["objects_pose"], dtype=float).reshape(-1, 3),
            "detection_t": np.asarray(self._detections, dtype=float),
        }
        bumps = np.asarray(self._bumps, dtype=float).reshape(-1, 4)
        out["bump_start"] = bumps[:, 0]
        out["bump_end"] = bumps[:, 1]
        out["bump_object"] = bumps[:, 2].astype(int)
        out["bump_speed"] = bumps[:, 3]
        return RunRecord(log=out, scene=self.scene, pose_holds=self.hold.holds)
