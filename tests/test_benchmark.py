"""``ergoloc benchmark``: tables, failure kinds, paired tests and errors recomputed from files."""

import csv
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments.benchmark import COLUMNS, SEARCH_MARGIN, classify_failure
from ergoloc.experiments.metrics import SUCCESS_TOLERANCE, paired_tests, pose_errors
from ergoloc.experiments.scenario import load_scenario

runner = CliRunner()


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "b"
    result = runner.invoke(app, ["benchmark", "--layouts", "2", "--seed", "1000", "--out",
                                 str(out), "--controller", "ergodic", "--controller", "random",
                                 "--explore-duration", "6", "--localize-duration", "4",
                                 "--jobs", "2"])
    assert result.exit_code == 0, result.output
    return out


def _rows(run):
    with open(run / "trials.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_writes_every_output(run):
    names = {p.name for p in run.iterdir()}
    assert {"layouts", "trials.csv", "summary.json", "summary.md", "gallery.png",
            "worst"} <= names
    assert sorted(p.name for p in (run / "layouts").iterdir()) == ["gen-1000.toml",
                                                                  "gen-1001.toml"]
    assert any(p.suffix == ".png" for p in (run / "worst").iterdir())


def test_trials_csv_has_every_column_and_no_empty_number(run):
    rows = _rows(run)
    assert len(rows) == 4 and tuple(rows[0]) == COLUMNS
    assert [(r["layout"], r["controller"]) for r in rows] == [
        ("gen-1000", "ergodic"), ("gen-1000", "random"), ("gen-1001", "ergodic"),
        ("gen-1001", "random")]
    for r in rows:
        for c in COLUMNS:
            if c != "error":
                assert r[c] != "", c
        assert r["failure"] in ("none", "search", "model", "error")


def test_errors_recomputed_from_each_layout_file_agree(run):
    for r in _rows(run):
        scenario = load_scenario(run / "layouts" / f"{r['layout']}.toml")
        assert [float(r[k]) for k in ("tx", "ty", "phi")] == scenario.localize.theta
        est = [float(r[k]) for k in ("tx_est", "ty_est", "phi_est")]
        trans, rot = pose_errors(est, scenario.localize.theta)
        assert float(r["translation_error"]) == pytest.approx(float(trans), abs=1e-12)
        assert float(r["rotation_error"]) == pytest.approx(float(rot), abs=1e-12)
        ok = trans <= SUCCESS_TOLERANCE[0] and rot <= SUCCESS_TOLERANCE[1]
        assert float(r["success"]) == float(ok)
        assert float(r["objects_total"]) == len(scenario.objects)
        gap = float(r["history_ll_true"]) - float(r["history_ll_estimate"])
        expected = "none" if ok else ("search" if gap > SEARCH_MARGIN else "model")
        assert r["failure"] == expected


def test_summary_counts_match_the_table(run):
    summary = json.loads((run / "summary.json").read_text())
    rows = _rows(run)
    for c in ("ergodic", "random"):
        mine = [r for r in rows if r["controller"] == c]
        s = summary["per_controller"][c]
        assert s["trials"] == 2
        assert s["successes"] == sum(float(r["success"]) == 1.0 for r in mine)
        for kind in ("search", "model", "error"):
            assert s["failures"][kind] == sum(r["failure"] == kind for r in mine)
        for name in ("mode", "mean"):
            assert {r[f"{name}_success"] for r in mine} <= {"0.0", "1.0"}
            assert s[f"{name}_successes"] == sum(float(r[f"{name}_success"]) == 1.0
                                                 for r in mine)
    assert summary["success_rate"] == summary["per_controller"]["ergodic"]["success_rate"]
    assert (summary["first_seed"], summary["last_seed"]) == (1000, 1001)
    pair = summary["paired"][0]
    assert (pair["a"], pair["b"]) == ("ergodic", "random")
    assert "exact McNemar" in (run / "summary.md").read_text()


@pytest.mark.parametrize("success, ll_true, ll_est, error, kind", [
    (True, -10.0, -50.0, None, "none"),
    (False, -10.0, -50.0, None, "search"),
    (False, -10.0, -13.0, None, "model"),
    (False, -10.0, -12.9, None, "model"),
    (False, -60.0, -10.0, None, "model"),
    (None, None, None, None, "none"),
    (None, None, None, "RuntimeError: boom", "error"),
    (False, -10.0, -50.0, "ValueError: x", "error"),
])
def test_failure_classification(success, ll_true, ll_est, error, kind):
    assert classify_failure(success, ll_true, ll_est, error) == kind


def test_paired_tests_on_constructed_pairs():
    a = [True] * 6 + [False] * 4
    b = [False] * 6 + [False] * 4
    tests = paired_tests(a, b, np.arange(10.0), 2.0 * np.arange(10.0) + 1.0)
    m, w = tests["mcnemar"], tests["wilcoxon"]
    assert (m["a_only"], m["b_only"], m["better"]) == (6, 0, "a")
    assert m["p_value"] == pytest.approx(2 * 0.5 ** 6)
    assert w["n"] == 10 and w["median_difference_s"] == -5.5 and w["faster"] == "a"
    assert w["p_value"] == pytest.approx(2 / 2 ** 10)
    same = paired_tests(a, a, np.ones(10), np.ones(10))
    assert same["mcnemar"]["p_value"] == 1.0 and same["wilcoxon"]["p_value"] is None
    assert same["mcnemar"]["better"] == "tie" and same["wilcoxon"]["faster"] == "tie"


def test_paired_tests_reject_unequal_lengths():
    with pytest.raises(ValueError, match="^success_b: "):
        paired_tests([True], [True, False], [1.0], [1.0])


@pytest.mark.parametrize("args, field", [
    (["--layouts", "0"], "layouts"), (["--layouts", "2", "--controller", "foo"], "controller"),
    (["--layouts", "2", "--stage", "x"], "stage"), (["--layouts", "2", "--jobs", "0"], "jobs"),
    (["--layouts", "2", "--objects", "3", "9"], "objects"),
    (["--layouts", "2", "--controller", "eer", "--controller", "eer"], "controller"),
])
def test_bad_options_one_line_exit_2_nothing_written(tmp_path, args, field):
    out = tmp_path / "b"
    result = runner.invoke(app, ["benchmark", "--out", str(out), *args])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"Error: {field}: ")
    assert list(tmp_path.iterdir()) == []


def test_nan_is_written_for_numbers_that_do_not_exist(tmp_path):
    out = tmp_path / "b"
    result = runner.invoke(app, ["benchmark", "--layouts", "1", "--seed", "1002", "--stage",
                                 "explore", "--explore-duration", "3", "--out", str(out)])
    assert result.exit_code == 0, result.output
    (row,) = _rows(out)
    assert row["failure"] == "none" and row["error"] == ""
    assert all(math.isnan(float(row[c])) for c in ("tx_est", "success", "history_ll_true"))
    assert 0.0 <= float(row["auc"]) <= 1.0
