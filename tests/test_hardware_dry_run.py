"""The hardware loop of both backends against the stand-ins: dry runs, stops, one-line errors."""

import json
import signal
import sys
import tomllib
import types

import numpy as np
import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments.bundled import resolve_scenario
from ergoloc.experiments.explore_stepper import ExploreStepper
from ergoloc.experiments.scenario import scenario_from_dict
from ergoloc.experiments.tomlfile import dumps
from ergoloc.world.environment import Environment
from ergoloc.world.hardware.fakes import FakeFloor, SimulatedClock, dry_run_robot
from ergoloc.world.robot import RobotError
from ergoloc.world.shapes import Circle

runner = CliRunner()
BACKENDS = ("sphero", "ros")


def hardware_data(backend: str) -> dict:
    """paper-2d on a hardware backend, with collision sensing."""
    data = tomllib.loads(resolve_scenario("paper-2d").read_text())
    options = ({"toy_name": "SB-1234"} if backend == "sphero"
               else {"host": "127.0.0.1", "port": 9})
    data["name"] = f"{backend}-floor"
    data["robot"].update(backend=backend, options={**options, "max_speed": 0.4})
    data["sensor"].update(mode="collision", false_positive=0.0, false_negative=0.0,
                          min_travel=0.0)  # every sample reported: counts are exact
    data["explore"]["learner"] = "kernel"
    data["explore"].pop("learner_options")  # the paper's SVM kernel
    data["localize"]["particles"] = 200
    return data


def hardware_toml(backend: str) -> str:
    return dumps(hardware_data(backend))


def scenario(backend: str):
    return scenario_from_dict(hardware_data(backend), f"{backend}.toml")


def hardware_robot(stepper):
    """The stage's hardware robot inside the escape wrapper of collision sensing."""
    return stepper.robot.robot


@pytest.mark.parametrize("backend", BACKENDS)
def test_dry_run_of_both_stages_from_the_command_line(tmp_path, backend):
    path = tmp_path / f"{backend}.toml"
    path.write_text(hardware_toml(backend))
    explore_out, localize_out = tmp_path / "explore", tmp_path / "localize"
    result = runner.invoke(app, ["explore", "--scenario", str(path), "--out", str(explore_out),
                                 "--duration", "4", "--dry-run"])
    assert result.exit_code == 0, result.output
    metrics = json.loads((explore_out / "metrics.json").read_text())
    assert metrics["samples"] == 80 and metrics["contact_margin"] == (
        0.0365 if backend == "sphero" else 0.0)
    assert (metrics["backend"], metrics["dry_run"], metrics["pose_holds"],
            metrics["late_step_stops"]) == (backend, True, 0, 0)
    assert {"model.npz", "trajectory.csv", "likelihood.png"} <= {
        p.name for p in explore_out.iterdir()}
    result = runner.invoke(app, ["localize", "--scenario", str(path), "--model",
                                 str(explore_out / "model.npz"), "--out", str(localize_out),
                                 "--duration", "2", "--particles", "100", "--dry-run"])
    assert result.exit_code == 0, result.output
    metrics = json.loads((localize_out / "metrics.json").read_text())
    assert metrics["samples"] == 40 and metrics["theta_true"] == [0.5, 0.6, -1.1]
    estimates = np.loadtxt(localize_out / "estimates.csv", delimiter=",", skiprows=1)
    assert estimates.shape == (40, 7) and np.all(np.isfinite(estimates))


@pytest.mark.parametrize("backend", BACKENDS)
def test_dry_run_bumps_objects_and_ends_with_a_stop(backend):
    stepper = ExploreStepper(scenario(backend), seed=1, duration=20.0, dry_run=True)
    floor = hardware_robot(stepper).floor
    try:
        stepper.run()
    finally:
        stepper.close()
    assert stepper.readings.sum() > 0 and floor.collisions > 0
    assert floor.commands[-1] == ("stop", 0)
    assert sum(kind == "velocity" for kind, _ in floor.commands) > 10


def test_sigterm_during_a_run_stops_the_robot():
    stepper = ExploreStepper(scenario("sphero"), seed=0, duration=5.0, dry_run=True)
    floor = hardware_robot(stepper).floor
    clock = hardware_robot(stepper).clock

    def terminate(t, dt):
        if t > 1.0 and not floor.sent:
            floor.sent = True
            signal.raise_signal(signal.SIGTERM)

    floor.sent = False
    clock.hooks.append(terminate)
    with pytest.raises(SystemExit):
        try:
            stepper.run()
        finally:
            stepper.close()
    assert floor.commands[-1] == ("stop", 0) and stepper.step_index < stepper.steps


def test_error_between_two_steps_stops_the_robot(monkeypatch):
    stepper = ExploreStepper(scenario("ros"), seed=0, duration=5.0, dry_run=True)
    floor = hardware_robot(stepper).floor

    def broken_refit():
        raise RuntimeError("learner crashed")

    monkeypatch.setattr(stepper, "_refit", broken_refit)
    with pytest.raises(RuntimeError, match="learner crashed"):
        try:
            stepper.run()
        finally:
            stepper.close()
    assert floor.commands[-1] == ("stop", 0)


def test_dry_run_needs_a_hardware_backend(tmp_path):
    result = runner.invoke(app, ["explore", "--scenario", "paper-2d", "--out",
                                 str(tmp_path / "x"), "--dry-run"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        "Error: dry_run: only for the hardware backends (sphero, ros); paper-2d has "
        "robot.backend = 'kinematic', which is simulated already"]


def _fake_spherov2(monkeypatch):
    class ToyNotFoundError(Exception):
        pass

    def find_toy(toy_name=None, timeout=5.0):
        raise ToyNotFoundError(f"no toy named {toy_name} found")

    package = types.ModuleType("spherov2")
    package.scanner = types.SimpleNamespace(find_toy=find_toy)
    edu = types.ModuleType("spherov2.sphero_edu")
    edu.EventType = types.SimpleNamespace(on_collision="on_collision")
    edu.SpheroEduAPI = object
    monkeypatch.setitem(sys.modules, "spherov2", package)
    monkeypatch.setitem(sys.modules, "spherov2.sphero_edu", edu)
    return "Error: sphero: cannot reach the robot (ToyNotFoundError: no toy named SB-1234 found)"


def _fake_roslibpy(monkeypatch):
    class RosTimeoutError(Exception):
        pass

    class Ros:
        def __init__(self, host, port, **kwargs):
            self.is_connected = False

        def run(self, timeout=None):
            raise RosTimeoutError("Failed to connect to ROS")

    module = types.ModuleType("roslibpy")
    module.Ros, module.Topic = Ros, object
    monkeypatch.setitem(sys.modules, "roslibpy", module)
    return "Error: ros: cannot reach the robot (RosTimeoutError: Failed to connect to ROS)"


@pytest.mark.parametrize("backend", BACKENDS)
def test_unreachable_robot_is_one_line_with_exit_code_3(tmp_path, monkeypatch, backend):
    expected = (_fake_spherov2 if backend == "sphero" else _fake_roslibpy)(monkeypatch)
    path = tmp_path / f"{backend}.toml"
    path.write_text(hardware_toml(backend))
    result = runner.invoke(app, ["explore", "--scenario", str(path), "--out",
                                 str(tmp_path / "run"), "--duration", "1"])
    assert result.exit_code == 3, result.output
    assert result.output.strip().splitlines() == [expected]
    assert not (tmp_path / "run").exists()


def test_missing_extra_without_dry_run_is_bad_input(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "roslibpy", None)
    path = tmp_path / "ros.toml"
    path.write_text(hardware_toml("ros"))
    result = runner.invoke(app, ["explore", "--scenario", str(path), "--out",
                                 str(tmp_path / "run")])
    assert result.exit_code == 2
    assert "pip install 'ergoloc[ros]'" in result.output


def test_floor_rebounds_off_objects_and_stays_in_its_box():
    clock = SimulatedClock()
    env = Environment([Circle([0.5, 0.5], 0.1)])
    floor = FakeFloor(clock, env, [0.0, 0.0], [1.0, 1.0], [0.2, 0.5], radius=0.05)
    events = []
    floor.listeners.append(lambda: events.append(clock.t))
    floor.command([0.5, 0.0])
    clock.sleep(2.0)
    assert float(env.signed_distance(floor.p[None])[0]) > 0.05
    assert len(events) >= 5 and np.all(np.diff(events) >= 0.2 - 1e-9)
    floor.command([-1.0, 0.0])
    clock.sleep(2.0)
    assert floor.p[0] == 0.0 and floor.commands[-1][0] == "velocity"
    floor.command([0.0, 0.0])
    assert floor.commands[-1] == ("stop", 0)


def test_dry_run_robot_refuses_a_simulated_backend():
    env = Environment([Circle([0.5, 0.5], 0.1)])
    with pytest.raises(ValueError, match="^backend: must be one of sphero, ros"):
        dry_run_robot("mujoco", env, [0, 0], [1, 1], [0.1, 0.1])


@pytest.mark.parametrize("command", [["compare", "--seeds", "2"], ["demo"]])
def test_many_run_commands_refuse_a_hardware_backend(tmp_path, command):
    path = tmp_path / "sphero.toml"
    path.write_text(hardware_toml("sphero"))
    result = runner.invoke(app, [*command, "--scenario", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2, result.output
    assert "runs simulated robots only" in result.output and "'sphero'" in result.output
    assert not (tmp_path / "o").exists()


def stand_in(backend):
    env = Environment([Circle([0.5, 0.5], 0.1)])
    robot = dry_run_robot(backend, env, [0, 0], [1, 1], [0.2, 0.2], rate_hz=20.0, u_max=1.0,
                          geofence=([0, 0], [1, 1]))
    robot.reset()
    robot.step(np.array([1.0, 0.0]), 0.3)
    assert robot.floor.commands[-1][0] == "velocity"
    return robot


def _interrupt_soon(robot):
    start = robot.clock.t

    def hook(t, dt):
        if t - start > 0.05:
            robot.clock.hooks.remove(hook)
            raise KeyboardInterrupt

    robot.clock.hooks.append(hook)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("way_out", ["rejected command", "interrupt", "lost link", "close"])
def test_each_backend_ends_with_a_stop(backend, way_out):
    robot = stand_in(backend)
    if way_out == "rejected command":
        with pytest.raises(ValueError, match="u_max"):
            robot.step(np.array([3.0, 0.0]), 0.1)
    elif way_out == "interrupt":
        _interrupt_soon(robot)
        with pytest.raises(KeyboardInterrupt):
            robot.step(np.array([1.0, 0.0]), 0.3)
    elif way_out == "lost link" and backend == "sphero":
        robot.transport.api.get_location = lambda: 1 / 0  # a failing Bluetooth call
        with pytest.raises(RobotError, match="lost connection.*stop commanded$"):
            robot.step(np.array([1.0, 0.0]), 0.3)
        assert robot.floor.commands[-1] == ("stop", 0)
    elif way_out == "lost link":
        robot.transport.ros.is_connected = False  # the stop cannot get through either
        with pytest.raises(RobotError, match="lost connection.*; stop command failed"):
            robot.step(np.array([1.0, 0.0]), 0.3)
        robot.transport.ros.is_connected = True  # the link is back: close stops the robot
    robot.close()
    assert robot.floor.commands[-1] == ("stop", 0)
