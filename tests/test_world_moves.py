"""[[localize.moves]]: validation, the simulated world that moves, metrics and figures."""

import json
import tomllib

import numpy as np
import pytest

from ergoloc.experiments.bundled import resolve_scenario
from ergoloc.experiments.generate import GenerateOptions, generate
from ergoloc.experiments.localize import localize, write_localize
from ergoloc.experiments.scenario import ScenarioError, scenario_from_dict
from ergoloc.models import GridModel

MOVED = [0.7, 0.5, 2.0]


def with_moves(moves, backend=None, source="x.toml", name="paper-2d"):
    data = tomllib.loads(resolve_scenario(name).read_text())
    data["localize"]["moves"] = moves
    if backend is not None:
        data["robot"]["backend"] = backend
    return scenario_from_dict(data, source)


@pytest.mark.parametrize(("moves", "line"), [
    ([{"at": 0.0, "theta": MOVED}], "localize.moves[0].at: must be > 0, got 0.0"),
    ([{"at": 60.0, "theta": MOVED}], "localize.moves[0].at: must be < 60, got 60.0"),
    ([{"at": 30.0, "theta": MOVED}, {"at": 20.0, "theta": MOVED}],
     "localize.moves[1].at: must be > moves[0].at = 30 (strictly increasing), got 20.0"),
    ([{"at": 30.0, "theta": [0.7, 0.5]}], "localize.moves[0].theta: must have shape (3,), "
                                          "got shape (2,)"),
    ([{"at": 30.0, "theta": [0.7, 1.1, 0.0]}],
     "localize.moves[0].theta: must lie inside the prior box [0.0, 0.0, -3.141592653589793] - "
     "[1.2, 1.0, 3.141592653589793] (the angle modulo 2 pi), got [0.7, 1.1, 0.0]"),
    ([{"at": 30.0}], "localize.moves[0].theta: missing required key"),
    ([{"at": 30.0, "theta": MOVED, "speed": 1.0}], "localize.moves[0].speed: unknown key"),
    ([{"at": "soon", "theta": MOVED}], "localize.moves[0].at: must be a number, got 'soon'"),
])
def test_moves_are_validated_like_every_field(moves, line):
    with pytest.raises(ScenarioError) as exc:
        with_moves(moves)
    assert exc.value.problems == (f"x.toml: {line}",)


def test_moves_are_refused_in_3d():
    with pytest.raises(ScenarioError) as exc:
        with_moves([{"at": 30.0, "theta": [0.62, 0.58, 0.6, 0.0, 0.0, 1.0]}], name="paper-3d")
    assert exc.value.problems == (
        "x.toml: localize.moves: only for a 2-D domain (SE(2) motions), the domain is 3-D",)


def test_a_move_must_keep_the_objects_in_w():
    with pytest.raises(ScenarioError, match=r"^x.toml: localize.moves\[0\].theta: moves "
                                            r"objects\[\d\] out of the search space"):
        with_moves([{"at": 30.0, "theta": [0.05, 0.05, 0.0]}])


@pytest.mark.parametrize("backend", ["sphero", "ros"])
def test_moves_are_refused_on_hardware(backend):
    with pytest.raises(ScenarioError) as exc:
        with_moves([{"at": 30.0, "theta": MOVED}], backend=backend)
    assert exc.value.problems == (
        f"x.toml: localize.moves: the world can be moved only in simulation (robot.backend "
        f"= 'kinematic' or 'mujoco'), got robot.backend = '{backend}'",)


def test_poses_over_time_and_a_duration_override():
    loc = with_moves([{"at": 10.0, "theta": MOVED}, {"at": 20.0, "theta": [0.6, 0.4, 0.0]}])
    truth = loc.localize.theta_at([0.0, 9.99, 10.0, 25.0])
    np.testing.assert_allclose(truth, [[0.5, 0.6, -1.1], [0.5, 0.6, -1.1], MOVED,
                                       [0.6, 0.4, 0.0]])
    assert loc.localize.final_theta == [0.6, 0.4, 0.0]
    assert loc.with_overrides(localize_duration=21.0).localize.duration == 21.0
    with pytest.raises(ValueError, match=r"^duration: must be > 20 s, the time of the last of "
                                         r"localize.moves, got 20.0$"):
        loc.with_overrides(localize_duration=20.0)


def test_the_kinematic_world_moves_at_the_given_time():
    sc = with_moves([{"at": 1.0, "theta": MOVED}])
    robot = sc.kinematic_robot("localize", rng=np.random.default_rng(0))
    inside_before = sc.moved_environment().outlines()[0].mean(axis=0)
    inside_after = sc.moved_environment(MOVED).outlines()[0].mean(axis=0)
    robot.reset()
    at = np.array([0.95, 1.0])
    contains = robot._contains(at, np.stack([inside_before, inside_before]))
    np.testing.assert_array_equal(contains, [True, False])
    np.testing.assert_array_equal(robot._contains(at, np.stack([inside_after] * 2)),
                                  [False, True])


def test_generated_moves_leave_the_rest_of_the_layout_as_it_was():
    plain, text = generate(3, GenerateOptions(localize_duration=90.0))
    moved, moved_text = generate(3, GenerateOptions(localize_duration=90.0, move_times=(30.0,)))
    assert plain.localize.moves == [] and [m.at for m in moved.localize.moves] == [30.0]
    assert moved.localize.moves[0].theta != plain.localize.theta
    assert moved_text.startswith(text.split("[localize]")[0].replace(
        plain.description, moved.description))
    assert moved.model_copy(update={"localize": moved.localize.model_copy(
        update={"moves": []}), "description": plain.description}) == plain
    with pytest.raises(ValueError, match=r"^move_times\[0\]: must be < 60"):
        GenerateOptions(move_times=(70.0,))


def true_model(sc, cells=64):
    """The layout's occupancy as a frozen model."""
    occupancy = sc.environment().occupancy(sc.domain.lower, sc.domain.upper, (cells, cells))
    return GridModel(occupancy.astype(float), np.zeros((cells, cells, 2)), sc.domain.lower,
                     sc.domain.upper)


@pytest.fixture(scope="module")
def moved_run(tmp_path_factory):
    """A short closed-loop run: the model is the true layout, the world jumps at 12 s."""
    sc = with_moves([{"at": 12.0, "theta": MOVED}])
    result = localize(sc, true_model(sc), seed=0, duration=30.0, particles=300)
    out = write_localize(result, tmp_path_factory.mktemp("moved") / "run")
    return result, json.loads((out / "metrics.json").read_text()), out


def test_a_closed_loop_run_notices_the_move(moved_run):
    result, metrics, out = moved_run
    assert metrics["moves"] == [{"at": 12.0, "theta": MOVED}]
    assert metrics["theta_true"] == MOVED
    assert len(metrics["change_points"]) >= 1
    assert all(11.0 <= t <= 30.0 for t in metrics["change_points"])
    assert metrics["time_to_recover_s"] is None or 0.0 <= metrics["time_to_recover_s"] <= 18.0
    assert {"errors.png", "localization.png", "localize.gif"} <= {p.name for p in
                                                                 out.iterdir()}


def test_generate_and_benchmark_commands_move_the_world(tmp_path):
    from typer.testing import CliRunner

    from ergoloc.cli import app
    from ergoloc.experiments.scenario import load_scenario

    runner = CliRunner()
    out = tmp_path / "layout.toml"
    result = runner.invoke(app, ["generate", "--seed", "1", "--out", str(out),
                                 "--localize-duration", "90", "--move-at", "30",
                                 "--move-at", "50"])
    assert result.exit_code == 0, result.output
    assert [m.at for m in load_scenario(out).localize.moves] == [30.0, 50.0]
    result = runner.invoke(app, ["generate", "--seed", "1", "--out", str(tmp_path / "x.toml"),
                                 "--move-at", "70"])
    assert result.exit_code == 2 and result.output.startswith("Error: move_times[0]: must be < 60")
    bench = tmp_path / "bench"
    result = runner.invoke(app, ["benchmark", "--layouts", "1", "--seed", "1000", "--out",
                                 str(bench), "--explore-duration", "4", "--localize-duration",
                                 "4", "--move-at", "2"])
    assert result.exit_code == 0, result.output
    layout = load_scenario(bench / "layouts" / "gen-1000.toml")
    with open(bench / "trials.csv") as fh:
        row = dict(zip(*[line.strip().split(",") for line in fh], strict=True))
    assert [float(row[k]) for k in ("tx", "ty", "phi")] == layout.localize.final_theta
    assert row["change_points"] in ("0", "0.0", "1", "1.0")
    summary = json.loads((bench / "summary.json").read_text())
    assert summary["generator"]["move_times"] == [2.0]
    assert "recovered" in summary["per_controller"]["ergodic"]
    assert "recovered after the world's last move" in (bench / "summary.md").read_text()


def test_the_physics_world_moves_and_puts_aside_a_robot_it_lands_on():
    pytest.importorskip("mujoco")
    from ergoloc.world.physics.mujoco_robot import MujocoRobot

    box = np.array([[0.6, 0.4], [0.8, 0.4], [0.8, 0.6], [0.6, 0.6]])
    # At 0.5 s the box moves by -0.45 in x: onto the robot standing at (0.25, 0.5).
    robot = MujocoRobot([box], [0, 0], [1, 1], [0.25, 0.5],
                        moves=[(0.5, [-0.45, 0.0, 0.0])], collision={"spike_rate": 0.0})
    robot.reset(seed=0)
    for _ in range(20):
        robot.step(np.zeros(2), 0.05)
    rec = robot.run_record().log
    before, after = rec["t"] < 0.5 - 1e-9, rec["t"] >= 0.5 - 1e-9
    np.testing.assert_array_equal(rec["objects_pose"][before], 0.0)
    np.testing.assert_allclose(rec["objects_pose"][after], [[-0.45, 0.0, 0.0]] * after.sum())
    # The robot was put aside, just clear of the moved box, and stays there.
    moved_box = box + [-0.45, 0.0]
    x = rec["true_position"][after]
    outside = (np.abs(x[:, 0] - moved_box[:, 0].mean()) > 0.1 + 0.0365 - 1e-3) | (
        np.abs(x[:, 1] - 0.5) > 0.1 + 0.0365 - 1e-3)
    assert outside.all()
    assert np.ptp(x, axis=0).max() < 0.01
    assert robot.object_moves.clearance(x).min() >= 0.0365
    # The box is where MuJoCo puts it: driving into it from the right stops at its face.
    robot = MujocoRobot([box], [0, 0], [1, 1], [0.9, 0.5], moves=[(0.05, [-0.45, 0.0, 0.0])],
                        collision={"spike_rate": 0.0})
    robot.reset(seed=0)
    for _ in range(40):
        robot.step(np.array([-1.0, 0.0]), 0.05)
    x_true = robot.run_record().log["true_position"][:, 0]
    assert x_true.min() >= 0.35 + 0.0365 - 2e-3 and x_true[-1] < 0.4


def test_a_physics_run_in_a_world_that_moves(tmp_path):
    pytest.importorskip("mujoco")
    sc = with_moves([{"at": 1.0, "theta": MOVED}], name="sphero-experiment")
    result = localize(sc, true_model(sc), seed=0, duration=2.0, particles=100)
    assert result.metrics["moves"] == [{"at": 1.0, "theta": MOVED}]
    poses = result.physics["objects_pose"]
    assert np.any(poses[:, 2] != 0.0) and np.all(poses[0] == 0.0)
    assert result.metrics["min_clearance"] > -0.01
