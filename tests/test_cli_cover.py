import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments.cover import example_density, run_cover
from ergoloc.experiments.rundir import run_directory, write_csv

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, ["cover", *map(str, args)])


def test_cover_writes_the_run_directory(tmp_path):
    density = tmp_path / "d.npy"
    np.save(density, example_density(shape=(40, 50)))
    out = tmp_path / "run"
    result = invoke("--density", density, "--lower", 0, 0, "--upper", 1, 1, "--dynamics",
                    "double_integrator", "--dt", 0.1, "--u-max", 1, "--duration", 3, "--x0",
                    0.2, 0.2, "--seed", 0, "--out", out)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["coverage.png", "metrics.json",
                                                     "trajectory.csv"]
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert lines[0] == "t,x,y,vx,vy"
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert table.shape == (31, 5)
    np.testing.assert_allclose(table[0], [0.0, 0.2, 0.2, 0.0, 0.0])
    np.testing.assert_allclose(table[-1, 0], 3.0)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["steps"] == 30
    assert {"ergodic_metric", "step_ms_median", "step_ms_p95"} <= metrics.keys()
    assert 0 < metrics["ergodic_metric"] < 1
    assert (out / "coverage.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cover_without_a_density_uses_the_example(tmp_path):
    out = tmp_path / "run"
    result = invoke("--duration", 1, "--out", out)
    assert result.exit_code == 0, result.output
    assert json.loads((out / "metrics.json").read_text())["density_shape"] == [100, 100]


def test_cover_in_3d_with_a_unicycle_rejected_and_accepted_models(tmp_path):
    density = tmp_path / "d3.npy"
    np.save(density, np.ones((4, 5, 6)))
    out = tmp_path / "run3"
    result = invoke("--density", density, "--lower", 0, 0, 0, "--upper", 1, 1, 2,
                    "--duration", 1, "--x0", 0.5, 0.5, 0.5, "--out", out)
    assert result.exit_code == 0, result.output
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header == "t,x,y,z,vx,vy,vz"
    result = invoke("--dynamics", "unicycle", "--u-max", 1, 3, "--dt", 0.05, "--duration", 1,
                    "--lower", -1, -1, "--upper", 1, 1, "--x0", 0, 0, "--out", tmp_path / "u")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "u" / "trajectory.csv").read_text().startswith("t,x,y,heading\n")


def bad_density(tmp_path, values):
    path = tmp_path / "bad.npy"
    np.save(path, values)
    return path


BAD_CASES = {
    "negative": (lambda p: ["--density", bad_density(p, -np.ones((5, 5)))], "density"),
    "nan": (lambda p: ["--density", bad_density(p, np.full((5, 5), np.nan))], "density"),
    "all zero": (lambda p: ["--density", bad_density(p, np.zeros((5, 5)))], "density"),
    "rank 1": (lambda p: ["--density", bad_density(p, np.ones(5))], "density"),
    "rank 4": (lambda p: ["--density", bad_density(p, np.ones((2, 2, 2, 2)))], "density"),
    "rank vs box": (lambda p: ["--density", bad_density(p, np.ones((3, 3))), "--lower", 0, 0, 0,
                               "--upper", 1, 1, 1], "lower"),
    "missing file": (lambda p: ["--density", p / "nope.npy"], "density"),
    "lower >= upper": (lambda p: ["--lower", 0, 1, "--upper", 1, 1], "bounds"),
    "x0 outside": (lambda p: ["--x0", 1.5, 0.5], "x0"),
    "x0 length": (lambda p: ["--x0", 0.5], "x0"),
    "unknown dynamics": (lambda p: ["--dynamics", "car"], "dynamics"),
    "bad u_max": (lambda p: ["--u-max", -1], "u_max"),
    "bad dt": (lambda p: ["--dt", 0], "dt"),
}


@pytest.mark.parametrize("case", BAD_CASES.keys())
def test_bad_inputs_exit_2_and_write_nothing(tmp_path, case):
    make_args, field = BAD_CASES[case]
    args = make_args(tmp_path)
    before = set(tmp_path.iterdir())
    result = invoke(*args, "--duration", 1, "--out", tmp_path / "run")
    assert result.exit_code == 2
    message = result.output.strip()
    assert "\n" not in message and message.startswith(f"Error: {field}:"), message
    assert set(tmp_path.iterdir()) == before


def test_an_existing_run_is_not_overwritten(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    result = invoke("--duration", 1, "--out", out)
    assert result.exit_code == 2
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_a_failing_run_leaves_nothing(tmp_path):
    def explode(step, steps):
        if step == 3:
            raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError, match="interrupted"):
        run_cover(tmp_path / "run", duration=1.0, progress=explode)
    assert list(tmp_path.iterdir()) == []


def test_run_directory_is_atomic(tmp_path):
    with pytest.raises(ValueError, match="^rows:"), run_directory(tmp_path / "r") as tmp:
        write_csv(tmp / "a.csv", ["t", "x"], [[0.0, 1.0]])
        write_csv(tmp / "b.csv", ["t", "x"], [[0.0, 1.0, 2.0]])
    assert list(tmp_path.iterdir()) == []
    with run_directory(tmp_path / "r") as tmp:
        write_csv(tmp / "a.csv", ["t", "x"], [[0.0, 1.0]])
    assert (tmp_path / "r" / "a.csv").read_text() == "t,x\n0,1\n"
