"""The demo replaces only a previous demo directory."""

import pytest

from ergoloc.experiments import demo


def test_demo_refuses_a_directory_that_is_not_a_demo(tmp_path):
    precious = tmp_path / "data"
    precious.mkdir()
    (precious / "notes.txt").write_text("keep me")
    with pytest.raises(ValueError, match="out: .*not a previous demo directory"):
        demo.run_demo(precious)
    assert (precious / "notes.txt").read_text() == "keep me"


def test_demo_replaces_its_own_previous_output(tmp_path, monkeypatch):
    real_explore, real_localize = demo.explore, demo.localize
    monkeypatch.setattr(demo, "explore", lambda sc, **kw: real_explore(
        sc, seed=kw["seed"], duration=2.0, learner="kernel"))
    monkeypatch.setattr(demo, "localize", lambda sc, model, **kw: real_localize(
        sc, model, seed=kw["seed"], duration=1.0, particles=50))
    out = tmp_path / "demo"
    first = demo.run_demo(out)
    assert {p.name for p in out.iterdir()} == set(demo.DEMO_ENTRIES)
    second = demo.run_demo(out)
    assert second["explore"]["samples"] == first["explore"]["samples"] == 40
    assert {p.name for p in out.iterdir()} == set(demo.DEMO_ENTRIES)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
