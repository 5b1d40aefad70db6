"""Figures drawn by worker processes: the same files as drawn in place, failures raised."""

from pathlib import Path

import pytest

from ergoloc.experiments import demo
from ergoloc.experiments.figure_workers import FigureWorkers, default_workers, usable_cores


def write_text(path: Path, text: str) -> None:
    path.write_text(text)


def fail(message: str) -> None:
    raise OSError(28, message)


def test_without_workers_a_job_runs_at_once(tmp_path):
    with FigureWorkers(0) as jobs:
        jobs.submit(write_text, tmp_path / "a.txt", "drawn")
        assert (tmp_path / "a.txt").read_text() == "drawn"


def test_a_worker_job_is_done_when_the_block_ends(tmp_path):
    with FigureWorkers(1) as jobs:
        jobs.submit(write_text, tmp_path / "a.txt", "drawn")
    assert (tmp_path / "a.txt").read_text() == "drawn"


@pytest.mark.parametrize("workers", [0, 1])
def test_a_failing_job_fails_the_block(workers):
    with pytest.raises(OSError, match="No space"), FigureWorkers(workers) as jobs:
        jobs.submit(fail, "No space left on device")
        jobs.wait()


def test_workers_must_be_a_count():
    with pytest.raises(ValueError, match="workers: "):
        FigureWorkers(-1)


def test_the_default_uses_a_worker_only_with_a_second_core():
    assert default_workers() == (1 if usable_cores() >= 2 else 0)


def test_the_demo_writes_the_same_files_with_a_worker(tmp_path, short_demo):
    here = tmp_path / "here"
    there = tmp_path / "there"
    demo.run_demo(here, workers=0)
    demo.run_demo(there, workers=1)
    files = sorted(p.relative_to(here) for p in here.rglob("*") if p.is_file())
    assert {"explore/likelihood.png", "explore/explore.gif", "localize/localization.png",
            "localize/errors.png", "localize/localize.gif"} <= {str(f) for f in files}
    assert files == sorted(p.relative_to(there) for p in there.rglob("*") if p.is_file())
    for f in files:
        if f.suffix != ".json":  # metrics.json holds wall times
            assert (here / f).read_bytes() == (there / f).read_bytes(), f


def test_a_failed_figure_removes_the_demo(tmp_path, monkeypatch, short_demo):
    monkeypatch.setattr(demo, "localize_plots", lambda *args: fail("No space left on device"))
    with pytest.raises(OSError, match="No space"):
        demo.run_demo(tmp_path / "demo", workers=1)
    assert list(tmp_path.iterdir()) == []
