"""MuJoCo Sphero benchmark: wall time per simulated second (paper Sec. VIII).

The robot of the bundled ``sphero-experiment`` scenario (three objects,
dt_physics = 2 ms, 20 Hz sensor, 30 Hz tracker, 100 Hz IMU detector; arena
walls added, as the random drive has no barrier keeping it in the box) is
driven for 20 simulated seconds by a seeded smooth random acceleration
command (an Ornstein-Uhlenbeck process clipped to |u_i| <= 1, 0.05 s control
steps) that makes it bump into the objects and walls.  Reported:

- ``wall_ms_per_sim_s``: best of three runs of the full ``MujocoRobot``
  (physics, drive, contact bookkeeping, detector, tracker);
- ``mj_step_ms_per_sim_s``: bare ``mujoco.mj_step`` on the same model, for
  the share of the time spent in the physics engine itself;
- ``real_time_factor``: simulated seconds per wall second;
- the collision detector's detection rate and false alarms per minute
  against MuJoCo's ground-truth contacts in that run.

Run: ``python benchmarks/bench_physics.py`` (prints one JSON object).
"""

from __future__ import annotations

import json
import time

import numpy as np

SCENARIO = "sphero-experiment"
SIM_SECONDS = 20.0
DT = 0.05
SEED = 0
REPEATS = 3


def commands(n: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth random accelerations, shape (n, 2), each component in [-1, 1]."""
    u = np.zeros((n, 2))
    for i in range(1, n):
        u[i] = 0.9 * u[i - 1] + 0.6 * rng.standard_normal(2)
    return np.clip(u, -1.0, 1.0)


def _robot(scenario):
    from ergoloc.world.physics.mujoco_robot import MujocoRobot

    return MujocoRobot(
        scenario.environment().outlines(),
        scenario.domain.lower,
        scenario.domain.upper,
        scenario.robot.x0,
        rate_hz=scenario.sensor.rate_hz,
        u_max=scenario.robot.u_max,
        **{**dict(scenario.robot.options), "walls": True},
    )


def main() -> dict:
    try:
        import mujoco
    except ImportError:
        return {"skipped": "mujoco not installed (pip install 'ergoloc[physics]')"}
    from ergoloc.experiments.scenario import load_scenario
    from ergoloc.world.physics.collision import detection_metrics

    scenario = load_scenario(SCENARIO)
    n = int(round(SIM_SECONDS / DT))
    u = commands(n, np.random.default_rng(SEED))
    robot = _robot(scenario)
    times = []
    for _ in range(REPEATS):
        robot.reset(seed=SEED)
        start = time.perf_counter()
        for k in range(n):
            robot.step(u[k], DT)
        times.append(time.perf_counter() - start)
    rec = robot.run_record().log
    metrics = detection_metrics(rec["detection_t"], rec["bump_start"], rec["bump_end"], robot.t)

    model = robot.model
    data = mujoco.MjData(model)
    steps = int(round(SIM_SECONDS / robot.dt_physics))
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    bare = time.perf_counter() - start

    best = min(times)
    return {
        "scenario": scenario.name,
        "sim_seconds": SIM_SECONDS,
        "dt_physics_s": robot.dt_physics,
        "wall_ms_per_sim_s": 1000.0 * best / SIM_SECONDS,
        "mj_step_ms_per_sim_s": 1000.0 * bare / SIM_SECONDS,
        "real_time_factor": SIM_SECONDS / best,
        "bumps": metrics["n_bumps"],
        "detection_rate": metrics["detection_rate"],
        "false_alarms_per_min": metrics["false_alarms_per_min"],
        "mujoco_version": mujoco.__version__,
    }


if __name__ == "__main__":
    print(json.dumps(main()))
