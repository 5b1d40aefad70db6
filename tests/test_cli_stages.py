"""The stage commands of the CLI: outputs, and one-line errors with exit code 2."""

import json
import shutil

import numpy as np
import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments.bundled import resolve_scenario

runner = CliRunner()
PAPER = "paper-2d"


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def explored(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "explore"
    result = invoke("explore", "--scenario", PAPER, "--out", out, "--duration", 8,
                    "--learner", "kernel", "--seed", 0)
    assert result.exit_code == 0, result.output
    return out


def test_explore_command_writes_run(explored):
    names = {p.name for p in explored.iterdir()}
    assert {"model.npz", "trajectory.csv", "metrics.json", "likelihood.png",
            "explore.gif"} <= names
    metrics = json.loads((explored / "metrics.json").read_text())
    assert metrics["samples"] == 160 and metrics["learner"] == "kernel"


def test_predict_prints_one_number_per_point(tmp_path, explored):
    pts = tmp_path / "p.csv"
    pts.write_text("0.25,0.70\n0.95,0.05\n0.5,0.5\n")
    result = invoke("predict", "--model", explored / "model.npz", "--points", pts)
    assert result.exit_code == 0, result.output
    values = [float(v) for v in result.output.split()]
    assert len(values) == 3 and all(0.0 <= v <= 1.0 for v in values)


def test_localize_command_writes_run(tmp_path, explored):
    out = tmp_path / "loc"
    result = invoke("localize", "--scenario", PAPER, "--model", explored / "model.npz",
                    "--out", out, "--duration", 2, "--particles", 100)
    assert result.exit_code == 0, result.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["theta_est"]) == 3
    # The weighted mean is reported beside the estimate, with its own errors.
    mean, truth = np.asarray(metrics["theta_mean"]), np.asarray(metrics["theta_true"])
    turn = abs(np.angle(np.exp(1j * (mean[2] - truth[2]))))
    np.testing.assert_allclose(metrics["mean_errors"],
                               [np.hypot(*(mean[:2] - truth[:2])), turn], rtol=1e-12)
    assert (out / "estimates.csv").read_text().startswith("t,tx_est,ty_est,phi_est")


def _bad_scenario(tmp_path, old, new):
    text = resolve_scenario(PAPER).read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize("change,field", [
    (("rate_hz = 20.0", "rate_hz = -5.0"), "sensor.rate_hz"),
    (("duration = 60.0", "duration = -1.0"), "explore.duration"),
    (("radius = 0.10", "radius = 0.9"), "objects[0]"),
    (('shape = "circle"', 'shape = "blob"'), "objects[0]"),
    (("false_positive = 0.0", "false_positive = 1.5"), "sensor.false_positive"),
])
def test_explore_bad_scenario_exit_2_and_no_files(tmp_path, change, field):
    bad = _bad_scenario(tmp_path, *change)
    out = tmp_path / "run"
    result = invoke("explore", "--scenario", bad, "--out", out)
    assert result.exit_code == 2
    assert field in result.output and len(result.output.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("args,field", [
    (["--learner", "forest"], "learner"),
    (["--controller", "greedy"], "controller"),
    (["--duration", "-3"], "duration"),
])
def test_explore_bad_options(tmp_path, args, field):
    out = tmp_path / "run"
    result = invoke("explore", "--scenario", PAPER, "--out", out, *args)
    assert result.exit_code == 2 and field in result.output
    assert not out.exists()
    assert [p for p in tmp_path.iterdir()] == []


def test_localize_bad_model_file(tmp_path):
    broken = tmp_path / "model.npz"
    broken.write_bytes(b"not a zip file")
    out = tmp_path / "loc"
    result = invoke("localize", "--scenario", PAPER, "--model", broken, "--out", out)
    assert result.exit_code == 2 and "model.npz" in result.output
    assert not out.exists()
    missing = invoke("localize", "--scenario", PAPER, "--model", tmp_path / "none.npz",
                     "--out", out)
    assert missing.exit_code == 2 and not out.exists()


def test_predict_bad_points(tmp_path, explored):
    pts = tmp_path / "p.csv"
    pts.write_text("0.1,0.2,0.3\n")
    result = invoke("predict", "--model", explored / "model.npz", "--points", pts)
    assert result.exit_code == 2 and "points" in result.output


def test_existing_output_is_never_overwritten(tmp_path, explored):
    out = tmp_path / "taken"
    shutil.copytree(explored, out)
    before = sorted(p.name for p in out.iterdir())
    result = invoke("explore", "--scenario", PAPER, "--out", out, "--duration", 1)
    assert result.exit_code == 2 and "out" in result.output
    assert sorted(p.name for p in out.iterdir()) == before


def test_compare_and_sweep_bad_options(tmp_path, explored):
    out = tmp_path / "cmp"
    r = invoke("compare", "--scenario", PAPER, "--seeds", 2, "--out", out, "--controller",
               "ergodic", "--controller", "foo")
    assert r.exit_code == 2 and "'foo' is not one of" in r.output and not out.exists()
    r = invoke("compare", "--scenario", PAPER, "--seeds", 2, "--out", out, "--controller",
               "eer", "--controller", "eer")
    assert r.exit_code == 2 and "controller: must be distinct" in r.output
    assert not out.exists()
    r = invoke("compare", "--scenario", PAPER, "--seeds", 0, "--out", out)
    assert r.exit_code == 2 and "seeds" in r.output and not out.exists()
    r = invoke("sweep", "--scenario", PAPER, "--model", explored / "model.npz", "--out", out,
               "--n", 0)
    assert r.exit_code == 2 and "n:" in r.output and not out.exists()


def test_sweep_command(tmp_path, explored):
    out = tmp_path / "sweep"
    r = invoke("sweep", "--scenario", PAPER, "--model", explored / "model.npz", "--out", out,
               "--n", 2, "--duration", 1, "--particles", 50)
    assert r.exit_code == 0, r.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["summary"]["n"] == 2 and len(summary["runs"]) == 2
    table = np.loadtxt(out / "runs.csv", delimiter=",", skiprows=1)
    assert table.shape == (2, 11)
