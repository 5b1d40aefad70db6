"""Generated layouts: valid, separated, reproducible, varied and never exactly symmetric."""

import collections
import itertools
import math
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from ergoloc.cli import app
from ergoloc.experiments.generate import (
    KINDS,
    STRUCTURES,
    GenerateOptions,
    generate,
    layout_plan,
)
from ergoloc.experiments.scenario import load_scenario, scenario_from_dict
from ergoloc.world.environment import Environment
from ergoloc.world.shapes import Circle, Polygon
from ergoloc.world.symmetry import self_overlap

SEEDS = range(1000, 1020)


@pytest.fixture(scope="module")
def layouts():
    return {seed: generate(seed) for seed in SEEDS}


def _gap(a, b) -> float:
    """Distance between two shapes, from dense outlines (independent of the generator's own)."""
    return min(b.signed_distance(a.outline(800)).min(), a.signed_distance(b.outline(800)).min())


def _inscribed_radius(shape) -> float:
    """Radius of the largest disc inside a planar shape, on a 1 mm grid."""
    lo, hi = shape.bounds()
    xs, ys = np.meshgrid(np.arange(lo[0], hi[0], 0.001), np.arange(lo[1], hi[1], 0.001))
    return float(-shape.signed_distance(np.column_stack([xs.ravel(), ys.ravel()])).min())


def test_text_loads_and_validates_as_the_same_scenario(layouts):
    for seed, (scenario, text) in layouts.items():
        again = scenario_from_dict(tomllib.loads(text), f"layout {seed}")
        assert again.model_dump() == scenario.model_dump()
        assert scenario.name == f"gen-{seed}"
        assert f"--seed {seed}" in scenario.description


def test_objects_inside_the_domain_with_margin_and_apart(layouts):
    for scenario, _ in layouts.values():
        shapes = scenario.shapes()
        assert 2 <= len(shapes) <= 6
        for s in shapes:
            lo, hi = s.bounds()
            assert np.all(lo >= 0.02 - 1e-9) and np.all(hi <= 0.98 + 1e-9)
            # At least 0.03 across everywhere it matters: a 0.03 disc fits inside.
            assert _inscribed_radius(s) >= 0.015 - 1.5e-3
        for a, b in itertools.combinations(shapes, 2):
            assert _gap(a, b) >= 0.03 - 1e-4


def test_true_transform_keeps_every_object_inside_w_and_starts_are_free(layouts):
    for scenario, _ in layouts.values():
        loc = scenario.localize
        lo, hi = scenario.moved_environment().bounds()
        assert np.all(lo >= loc.search_lower) and np.all(hi <= loc.search_upper)
        assert loc.prior_lower[2] <= loc.theta[2] <= loc.prior_upper[2]
        x0 = np.asarray([scenario.robot.x0])
        assert scenario.environment().signed_distance(x0)[0] >= 0.05
        assert scenario.moved_environment().signed_distance(np.asarray([loc.x0]))[0] >= 0.05
        assert (loc.duration, scenario.explore.duration, loc.particles) == (60.0, 60.0, 1000)


def test_no_layout_is_exactly_symmetric(layouts):
    for scenario, _ in layouts.values():
        overlap = self_overlap(scenario.environment())
        assert overlap <= 0.9
        assert f"self-overlap {overlap:.3f}" in scenario.description


def test_self_overlap_finds_exact_symmetries_and_not_asymmetric_ones():
    twins = Environment([Circle([0.3, 0.5], 0.1), Circle([0.7, 0.5], 0.1)])
    assert self_overlap(twins) > 0.97
    ell = [[0.1, 0.1], [0.3, 0.1], [0.3, 0.15], [0.15, 0.15], [0.15, 0.3], [0.1, 0.3]]
    half_turn = Environment([Polygon(ell), Polygon(1.0 - np.asarray(ell))])
    assert self_overlap(half_turn) > 0.97
    broken = Environment([*half_turn, Circle([0.8, 0.2], 0.08)])
    assert self_overlap(broken) < 0.8


def test_same_seed_same_bytes_and_seeds_differ(layouts):
    texts = [text for _, text in layouts.values()]
    assert generate(1003)[1] == layouts[1003][1]
    assert len(set(texts)) == len(texts)


def test_every_kind_and_structure_occurs_over_a_few_hundred_seeds(layouts):
    kinds, structures = collections.Counter(), collections.Counter()
    for seed in range(300):
        plan = layout_plan(seed)
        kinds.update(plan.kinds)
        structures[plan.structure] += 1
    assert set(kinds) == set(KINDS)
    assert sum(kinds[k] for k in ("L", "U", "T", "zigzag", "star")) >= 200
    assert set(structures) == set(STRUCTURES)
    # The plan is what the layout holds: its kinds, in order, are in the description.
    for seed, (scenario, _) in layouts.items():
        plan = layout_plan(seed)
        assert f"{plan.n} objects ({', '.join(plan.kinds)})" in scenario.description
        assert f"{plan.structure} placement" in scenario.description


def test_pair_layouts_hold_two_congruent_objects_and_a_breaker():
    seed = next(s for s in range(1000, 1100) if layout_plan(s).structure == "pair")
    scenario, _ = generate(seed)
    a, b = scenario.shapes()[:2]
    assert len(scenario.shapes()) >= 3
    assert math.isclose(a.area(), b.area(), rel_tol=1e-3)


def test_noise_drawn_in_range_or_fixed():
    noisy = [generate(s)[0].sensor for s in SEEDS]
    assert any(n.false_positive == 0 and n.false_negative == 0 for n in noisy)
    assert any(n.false_negative > 0 for n in noisy)
    assert all(0 <= n.false_positive <= 0.03 and 0 <= n.false_negative <= 0.15 for n in noisy)
    fixed = generate(1000, GenerateOptions(false_positive=0.05, false_negative=0.2))[0].sensor
    assert (fixed.false_positive, fixed.false_negative) == (0.05, 0.2)


def test_options_change_counts_durations_and_gap():
    options = GenerateOptions(objects=(5, 5), min_gap=0.06, explore_duration=30.0,
                              localize_duration=40.0)
    scenario, _ = generate(1000, options)
    shapes = scenario.shapes()
    assert len(shapes) == 5
    assert min(_gap(a, b) for a, b in itertools.combinations(shapes, 2)) >= 0.06 - 1e-4
    assert (scenario.explore.duration, scenario.localize.duration) == (30.0, 40.0)


def test_physics_layout_keeps_the_robot_clear():
    scenario, _ = generate(1000, GenerateOptions(backend="mujoco"))
    assert scenario.robot.backend == "mujoco" and scenario.sensor.mode == "collision"
    assert (scenario.explore.duration, scenario.localize.duration) == (120.0, 130.0)
    shapes = scenario.shapes()
    assert min(_gap(a, b) for a, b in itertools.combinations(shapes, 2)) >= 0.083 - 1e-4


@pytest.mark.parametrize("options, field", [
    (dict(objects=(1, 3)), "objects"), (dict(objects=(4, 3)), "objects"),
    (dict(objects=(2, 7)), "objects"), (dict(backend="sphero"), "backend"),
    (dict(mode="sonar"), "mode"), (dict(mode="collision"), "mode"),
    (dict(min_gap=-0.1), "min_gap"), (dict(backend="mujoco", min_gap=0.05), "min_gap"),
    (dict(explore_duration=0.0), "explore_duration"),
    (dict(false_positive=1.0), "false_positive"), (dict(false_negative=-0.1), "false_negative"),
])
def test_bad_options_name_the_field(options, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        GenerateOptions(**options)


runner = CliRunner()


def test_generate_command_writes_a_loadable_file(tmp_path):
    out = tmp_path / "layout.toml"
    result = runner.invoke(app, ["generate", "--seed", "1007", "--out", str(out),
                                 "--objects", "3", "4"])
    assert result.exit_code == 0, result.output
    scenario = load_scenario(out)
    assert scenario.name == "gen-1007" and 3 <= len(scenario.objects) <= 4
    assert out.read_text() == generate(1007, GenerateOptions(objects=(3, 4)))[1]


@pytest.mark.parametrize("args, field", [
    (["--objects", "0", "3"], "objects"), (["--backend", "foo"], "backend"),
    (["--false-positive", "1.5"], "false_positive"), (["--seed", "-2"], "seed"),
    (["--mode", "collision"], "mode"),
])
def test_generate_command_bad_input_one_line_exit_2_nothing_written(tmp_path, args, field):
    out = tmp_path / "layout.toml"
    result = runner.invoke(app, ["generate", "--seed", "1", "--out", str(out), *args])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"Error: {field}: ")
    assert list(tmp_path.iterdir()) == []


def test_generate_command_refuses_an_existing_file(tmp_path):
    out = tmp_path / "layout.toml"
    out.write_text("keep")
    result = runner.invoke(app, ["generate", "--seed", "1", "--out", str(out)])
    assert result.exit_code == 2 and "already exists" in result.output
    assert out.read_text() == "keep"
