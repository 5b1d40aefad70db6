"""The error contract of the command line.

One line per problem, exit code 2 for bad input and 3 for a runtime failure,
no traceback without --debug, and no run directory left behind.
"""

import sys

import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments import compare as compare_module
from ergoloc.experiments import explore as explore_module
from ergoloc.experiments import explore_stepper as explore_stepper_module
from ergoloc.experiments.bundled import resolve_scenario
from ergoloc.world.robot import RobotError

runner = CliRunner()
PAPER = resolve_scenario("paper-2d").read_text()


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def error_lines(result) -> list[str]:
    lines = result.output.strip().splitlines()
    assert all(line.startswith("Error: ") for line in lines), result.output
    assert "Traceback" not in result.output
    return [line.removeprefix("Error: ") for line in lines]


def nothing_written(tmp_path, *keep) -> bool:
    return sorted(p.name for p in tmp_path.iterdir()) == sorted(keep)


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_scenario_problem_is_printed_on_its_own_line(tmp_path):
    assert "\nsigma2 = 0.01 " in PAPER
    bad = write(tmp_path, "bad.toml", PAPER.replace("radius = 0.10", "radius = -0.1")
                .replace("dt = 0.05", "dt = -0.05").replace("rate_hz = 20.0", "rate_hz = 0.0")
                .replace("\nsigma2 = 0.01 ", "\nsigma = 0.1 "))
    result = invoke("explore", "--scenario", bad, "--out", "run")
    assert result.exit_code == 2
    assert error_lines(result) == [
        f"{bad}: objects[0].radius: must be > 0, got -0.1",
        f"{bad}: robot.dt: must be > 0, got -0.05",
        f"{bad}: sensor.rate_hz: must be > 0, got 0.0",
        f"{bad}: explore.learner_options.sigma: unknown option of learner 'svm'; allowed: C, "
        "class_weight, cv, max_samples, noise_cap, resolution, sigma2",
    ]
    assert nothing_written(tmp_path, "bad.toml")


def test_an_unknown_robot_option_names_the_key_and_the_allowed_ones(tmp_path):
    bad = write(tmp_path, "bad.toml", PAPER + "\n[robot.options]\nwalls = false\n")
    result = invoke("localize", "--scenario", bad, "--model", "model.npz", "--out", "run")
    assert result.exit_code == 2
    assert error_lines(result) == [
        f"{bad}: robot.options.walls: the kinematic backend takes no options"]
    assert nothing_written(tmp_path, "bad.toml")


@pytest.mark.parametrize("command", [
    ["explore", "--scenario", "sphero-experiment", "--out", "run", "--duration", "1"],
    ["compare", "--scenario", "sphero-experiment", "--seeds", "1", "--out", "run"],
    ["benchmark", "--layouts", "1", "--backend", "mujoco", "--out", "run"],
    ["demo", "--scenario", "sphero-experiment"],
])
def test_a_missing_physics_extra_is_one_line_naming_it(tmp_path, monkeypatch, command):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` raises ImportError
    result = invoke(*command)
    assert result.exit_code == 2
    assert error_lines(result) == ["robot.backend: 'mujoco' needs the optional extra 'physics': "
                                   "pip install 'ergoloc[physics]'"]
    assert nothing_written(tmp_path)


class FailingRobot:
    """A robot that loses its connection after a few steps."""

    def __init__(self, robot, steps):
        self.robot, self.steps = robot, steps

    def __getattr__(self, name):
        return getattr(self.robot, name)

    def step(self, u, duration):
        self.steps -= 1
        if self.steps < 0:
            raise RobotError("sphero: lost the connection; stopped")
        return self.robot.step(u, duration)


def test_a_robot_error_exits_3_and_leaves_no_run_directory(tmp_path, monkeypatch):
    real = explore_stepper_module.make_robot
    monkeypatch.setattr(explore_stepper_module, "make_robot",
                        lambda *args, **kw: FailingRobot(real(*args, **kw), steps=5))
    result = invoke("explore", "--scenario", "paper-2d", "--out", "run", "--duration", "2")
    assert result.exit_code == 3
    assert error_lines(result) == ["sphero: lost the connection; stopped"]
    assert nothing_written(tmp_path)


def test_a_failure_while_writing_removes_the_half_written_run(tmp_path, monkeypatch):
    def disk_full(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(explore_module, "explore_figures", disk_full)
    result = invoke("explore", "--scenario", "paper-2d", "--out", "run", "--duration", "1",
                    "--learner", "kernel")
    assert result.exit_code == 3
    assert error_lines(result) == ["[Errno 28] No space left on device"]
    assert nothing_written(tmp_path)


def test_a_connection_error_exits_3(tmp_path, monkeypatch):
    def unreachable(*args, **kwargs):
        raise ConnectionError("tcp://10.0.0.1:8786: connection refused")

    monkeypatch.setattr(compare_module, "run_tasks", unreachable)
    result = invoke("compare", "--scenario", "paper-2d", "--seeds", "1", "--out", "run",
                    "--dask-scheduler", "tcp://10.0.0.1:8786")
    assert result.exit_code == 3
    assert error_lines(result) == ["tcp://10.0.0.1:8786: connection refused"]
    assert nothing_written(tmp_path)


def test_debug_adds_the_traceback_and_keeps_the_exit_code(tmp_path):
    bad = write(tmp_path, "bad.toml", PAPER.replace("dt = 0.05", "dt = -0.05"))
    plain = invoke("explore", "--scenario", bad, "--out", "run")
    debug = invoke("--debug", "explore", "--scenario", bad, "--out", "run")
    assert plain.exit_code == debug.exit_code == 2
    assert "Traceback" not in plain.output and "Traceback" in debug.output
    assert f"Error: {bad}: robot.dt: must be > 0, got -0.05" in debug.output
    assert nothing_written(tmp_path, "bad.toml")


def test_an_unexpected_error_is_one_line_pointing_to_debug(tmp_path, monkeypatch):
    def bug(*args, **kwargs):
        raise KeyError("samples")

    monkeypatch.setattr(explore_module, "explore", bug)
    result = invoke("explore", "--scenario", "paper-2d", "--out", "run")
    assert result.exit_code == 1
    [line] = error_lines(result)
    assert line.startswith("unexpected KeyError: 'samples'") and "--debug" in line
    assert nothing_written(tmp_path)
