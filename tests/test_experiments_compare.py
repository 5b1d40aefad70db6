"""Comparison of controllers: summaries, executors and failure handling."""

import csv
import json

import pytest

from ergoloc.experiments import compare as compare_module
from ergoloc.experiments import trials as trials_module
from ergoloc.experiments.compare import compare, summarize, summary_markdown, write_compare

PAPER = "paper-2d"
SMALL = dict(seeds=2, stage="both", controllers=("ergodic", "eer"), explore_duration=4.0,
             localize_duration=2.0, particles=50)


@pytest.fixture(scope="module")
def serial():
    return compare(PAPER, jobs=1, **SMALL)


def test_summary_structure(serial):
    s = serial["summary"]
    assert s["seeds"] == 2 and s["failures"] == []
    for name in ("ergodic", "eer"):
        assert s["explore"][name]["trials"] == 2
        loc = s["localize"][name]
        assert loc["trials"] == 2
        lo, hi = loc["success_interval"]
        assert 0.0 <= lo <= hi <= 1.0
    assert s["localize_overlaps"][0]["a"] == "ergodic"


def test_joblib_gives_identical_summary(serial):
    parallel = compare(PAPER, jobs=2, **SMALL)
    assert json.dumps(parallel["summary"], sort_keys=True) == json.dumps(serial["summary"],
                                                                         sort_keys=True)


def test_dask_gives_identical_summary(serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1,
                                  processes=True, dashboard_address=None) as cluster:
        result = compare(PAPER, jobs=1, dask_scheduler=cluster.scheduler_address, **SMALL)
    assert json.dumps(result["summary"], sort_keys=True) == json.dumps(serial["summary"],
                                                                       sort_keys=True)


def test_failing_run_is_reported_not_fatal(monkeypatch):
    real = trials_module.localize

    def flaky(scenario, model, *, controller="ergodic", **kwargs):
        if controller == "eer":
            raise RuntimeError("simulated failure")
        return real(scenario, model, controller=controller, **kwargs)

    monkeypatch.setattr(trials_module, "localize", flaky)
    result = compare(PAPER, jobs=1, **{**SMALL, "seeds": 1})
    failures = result["summary"]["failures"]
    assert failures == [{"stage": "localize", "controller": "eer", "seed": 0,
                         "error": "RuntimeError: simulated failure"}]
    assert result["summary"]["localize"]["ergodic"]["trials"] == 1
    assert "simulated failure" in summary_markdown(result["summary"])


def test_write_compare_outputs(tmp_path, serial):
    out = write_compare(serial, tmp_path / "cmp", PAPER)
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "summary.md", "trials.csv", "fig6_comparison.png",
            "error_bands.png"} <= names
    rows = (out / "trials.csv").read_text().splitlines()
    assert rows[0].split(",") == list(compare_module.TRIAL_COLUMNS)
    assert len(rows) == 1 + 2 * 2 * 2
    with open(out / "trials.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    runs = [r for t in serial["trials"] for r in t["rows"] if r["stage"] == "localize"]
    written = [r for r in table if r["stage"] == "localize"]
    assert len(written) == len(runs) > 0
    for run, row in zip(runs, written, strict=True):
        assert [float(row[c]) for c in compare_module.ESTIMATE_COLUMNS] == run["theta_est"]
        assert float(row["longest_stall_s"]) == run["longest_stall_s"]
    assert all(r["tx_est"] == "" for r in table if r["stage"] == "explore")


def test_summary_counts_successes():
    rows = [{"stage": "localize", "controller": "ergodic", "seed": s, "success": ok,
             "translation_error": e, "rotation_error": 0.01, "time_to_converge_s": c,
             "contacts": 5} for s, (ok, e, c) in enumerate([(True, 0.01, 3.0), (True, 0.02, 5.0),
                                                          (False, 0.4, None)])]
    summary = summarize([{"rows": rows}], ("ergodic",), "x", "localize")
    loc = summary["localize"]["ergodic"]
    assert loc["successes"] == 2 and loc["success_rate"] == pytest.approx(2 / 3)
    assert loc["translation_error_median"] == pytest.approx(0.02)
    assert loc["time_to_converge_median_s"] == pytest.approx(4.0) and loc["converged"] == 2
    assert "error <= 0.05 and <= 0.1 rad" in summary_markdown(summary)
    spatial = summarize([{"rows": rows}], ("ergodic",), "x", "localize", dim=3)
    assert spatial["success_tolerance"] == [0.05, 0.15]
    assert "error <= 0.05 and <= 0.15 rad" in summary_markdown(spatial)


@pytest.mark.parametrize("names", [(), ("ergodic", "foo"), ("eer", "eer")])
def test_compare_rejects_bad_controller_lists(names):
    with pytest.raises(ValueError, match="^controller: must be distinct names among ergodic, "
                                         "eer, random, lawnmower, got "):
        compare(PAPER, **{**SMALL, "controllers": names})


@pytest.mark.parametrize("kwargs,field", [({"seeds": 0}, "seeds"), ({"stage": "x"}, "stage"),
                                          ({"jobs": 0}, "jobs")])
def test_compare_rejects_bad_settings(kwargs, field):
    with pytest.raises(ValueError, match=field):
        compare(PAPER, **{**SMALL, **kwargs})
