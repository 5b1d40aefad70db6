import tomllib
import typing

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from ergoloc.dynamics import DYNAMICS_NAMES
from ergoloc.experiments.bundled import bundled_names, resolve_scenario
from ergoloc.experiments.explore_stepper import ExploreStepper
from ergoloc.experiments.options import learner_value_problems, robot_options
from ergoloc.experiments.scenario import (
    RobotConfig,
    Scenario,
    ScenarioError,
    default_uniform_weight,
    load_scenario,
    scenario_from_dict,
)
from ergoloc.world.environment import Environment, MovedEnvironment
from ergoloc.world.kinematic import KinematicRobot
from ergoloc.world.sensor import ContactSensor
from ergoloc.world.shapes import Circle, Ellipse, Polygon, Rectangle, Torus

SHIPPED = bundled_names()
PAPER_2D = resolve_scenario("paper-2d").read_text()
PAPER_3D = resolve_scenario("paper-3d").read_text()
PI = 3.141592653589793


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_scenario_loads(name):
    scenario = load_scenario(name)
    assert isinstance(scenario, Scenario)
    assert scenario.source == name and scenario.name == name
    env = scenario.environment()
    assert len(env) == len(scenario.objects) >= 1
    assert scenario.explore.uniform_weight is not None and scenario.explore.grid is not None
    if scenario.localize is not None:
        moved = scenario.moved_environment()
        lo, hi = moved.bounds()
        assert np.all(lo >= scenario.localize.search_lower)
        assert np.all(hi <= scenario.localize.search_upper)


def test_at_least_two_own_planar_scenarios_with_localization():
    own = [load_scenario(name) for name in SHIPPED
           if name not in ("paper-2d", "paper-3d", "sphero-experiment")]
    planar = [s for s in own if s.dim == 2 and s.localize is not None]
    assert len(planar) >= 2
    non_convex = [o for s in planar for o in s.shapes()
                  if isinstance(o, Polygon) and o.area() < ConvexHull(o.vertices).volume - 1e-9]
    assert non_convex
    assert any(len(s.objects) >= 4 for s in planar)


def test_paper_2d_is_the_contract():
    s = load_scenario("paper-2d")
    assert s.name == "paper-2d" and s.dim == 2
    circle, square, oval = s.shapes()
    assert isinstance(circle, Circle) and circle.radius == 0.10
    np.testing.assert_array_equal(circle.center, [0.25, 0.70])
    assert isinstance(square, Rectangle) and square.angle == 0.4
    np.testing.assert_array_equal(square.size, [0.18, 0.18])
    assert isinstance(oval, Ellipse) and oval.angle == -0.3
    np.testing.assert_array_equal(oval.radii, [0.16, 0.07])
    assert (s.robot.dynamics, s.robot.dt, s.robot.u_max, s.robot.x0) == (
        "double_integrator", 0.05, 1.0, [0.1, 0.1])
    assert s.robot.backend == "kinematic" and s.robot.options == {}
    assert (s.explore.duration, s.explore.learner, s.explore.uniform_weight, s.explore.grid,
            s.explore.refit_period) == (60.0, "svm", 0.75, 64, 1.0)
    loc = s.localize
    assert loc.theta == [0.5, 0.6, -1.1] and loc.particles == 1000 and loc.duration == 60.0
    assert (loc.search_lower, loc.search_upper) == ([0.0, 0.0], [1.2, 1.2])
    assert (loc.prior_lower, loc.prior_upper) == ([0.0, 0.0, -PI], [1.2, 1.0, PI])
    assert (loc.eid_period, loc.eid_grid, loc.eid_disagreement) == (0.5, 48, 0.0)
    np.testing.assert_array_equal(s.domain.centre, [0.5, 0.5])
    sensor = s.contact_sensor()
    assert isinstance(sensor, ContactSensor) and sensor.mode == "overlap"
    assert sensor.rate_hz == 20.0
    moved = s.moved_environment()
    assert isinstance(moved, MovedEnvironment)
    np.testing.assert_array_equal(moved.theta, [0.5, 0.6, -1.1])


def _without_localize(text: str, source: str):
    return scenario_from_dict(_parse(text.split("[localize]")[0]), source)


def test_paper_3d_has_a_torus_and_an_se3_localization():
    s = load_scenario("paper-3d")
    assert s.dim == 3 and s.explore.duration == 120.0
    assert any(isinstance(o, Torus) for o in s.shapes()) and len(s.objects) >= 3
    assert (s.explore.uniform_weight, s.explore.grid) == (0.75, 24)
    assert s.dynamics().n_state == 6
    loc = s.localize
    assert (len(loc.theta), loc.eid_grid, loc.particles, loc.duration) == (6, 24, 2000, 120.0)
    assert loc.eid_disagreement == 0.0
    moved = s.moved_environment()
    assert moved.dim == 3
    lo, hi = moved.bounds()
    assert np.all(lo >= loc.search_lower) and np.all(hi <= loc.search_upper)
    flat = _without_localize(PAPER_3D, "paper-3d")
    with pytest.raises(ScenarioError, match=r"^paper-3d: localize: .*no \[localize\]"):
        flat.moved_environment()


@pytest.mark.parametrize(("sensor", "expected"), [
    ("false_positive = 0.0", 0.75),
    ("false_positive = 0.02", 0.55),
    ("false_positive = 0.05", 0.25),
    ("false_positive = 0.2", 0.25),
])
def test_false_contacts_lower_the_planar_floor(sensor, expected):
    s = scenario_from_dict(_parse(PAPER_2D.replace("false_positive = 0.0", sensor)), "n.toml")
    assert s.explore.uniform_weight == pytest.approx(expected)
    chosen = PAPER_2D.replace("false_positive = 0.0", sensor).replace(
        'learner = "svm"', 'learner = "svm"\nuniform_weight = 0.6')
    assert scenario_from_dict(_parse(chosen), "n.toml").explore.uniform_weight == 0.6


def test_the_floor_follows_false_contacts_in_planar_overlap_sensing_only():
    assert default_uniform_weight(2, "overlap", 0.03) == pytest.approx(0.45)
    assert default_uniform_weight(2, "collision", 0.03) == 0.75
    assert default_uniform_weight(3, "overlap", 0.03) == 0.75


def test_builders_make_runnable_robots():
    s = load_scenario("paper-2d")
    for stage, x0 in (("explore", s.robot.x0), ("localize", s.localize.x0)):
        robot = s.kinematic_robot(stage, np.random.default_rng(0))
        assert isinstance(robot, KinematicRobot)
        obs = robot.reset(seed=1)
        np.testing.assert_array_equal(obs.position, x0)
        obs = robot.step(np.array([0.5, 0.5]), s.robot.dt)
        assert obs.sample_t.shape == (1,)
    assert isinstance(s.kinematic_robot("explore").environment, Environment)
    assert isinstance(s.kinematic_robot("localize").environment, MovedEnvironment)
    with pytest.raises(ValueError, match="^stage:"):
        s.kinematic_robot("map")


def test_dynamics_names_match_the_dynamics_package():
    assert typing.get_args(RobotConfig.model_fields["dynamics"].annotation) == DYNAMICS_NAMES


def test_optional_keys_override_defaults():
    paper_options = PAPER_2D.index("[explore.learner_options]")
    text = PAPER_2D[:paper_options] + PAPER_2D[PAPER_2D.index("[localize]"):]
    text = text.replace('learner = "svm"', 'learner = "gp"\nuniform_weight = 0.3\ngrid = 32\n'
                        'refit_period = 2.0\n[explore.learner_options]\nlength_scale = 0.05')
    text = text.replace("x0 = [0.1, 0.1]\n", 'x0 = [0.1, 0.1]\nbackend = "mujoco"\n'
                        '[robot.options]\nwalls = false\n', 1)
    s = scenario_from_dict(_parse(text), "inline.toml")
    assert (s.explore.learner, s.explore.uniform_weight, s.explore.grid) == ("gp", 0.3, 32)
    assert s.explore.learner_options == {"length_scale": 0.05}
    assert s.robot.backend == "mujoco" and s.robot.options == {"walls": False}
    collision = text.replace('mode = "overlap"', 'mode = "collision"')
    assert scenario_from_dict(_parse(collision)).sensor.mode == "collision"


def test_planar_overlap_svm_defaults_to_the_narrow_kernel():
    assert scenario_from_dict(_parse(PAPER_2D)).explore.learner_options == {"sigma2": 0.01}
    assert load_scenario("l-shape-2d").explore.learner_options == {"sigma2": 0.0025}
    assert load_scenario("paper-3d").explore.learner_options == {}
    assert load_scenario("l-shape-2d").with_overrides(learner="kernel").explore \
        .learner_options == {}
    sphero = load_scenario("sphero-experiment").with_overrides(learner="svm")
    assert sphero.explore.learner_options == {}
    # The default reaches the stage-1 estimator.
    assert ExploreStepper(load_scenario("l-shape-2d"), seed=0).estimator.sigma2 == 0.0025
    assert ExploreStepper(load_scenario("paper-2d"), seed=0).estimator.sigma2 == 0.01


def test_ergodic_section_is_optional():
    s = scenario_from_dict(_parse(PAPER_2D + "\n[ergodic]\nbasis = 6\n"))
    assert s.ergodic.basis == 6
    assert scenario_from_dict(_parse(PAPER_2D)).ergodic.basis == 10


def test_periodic_angle_in_prior():
    wrapped = PAPER_2D.replace("theta = [0.5, 0.6, -1.1]", f"theta = [0.5, 0.6, {-1.1 + 2 * PI}]")
    assert scenario_from_dict(_parse(wrapped)).localize.theta[2] == pytest.approx(-1.1 + 2 * PI)
    narrow = PAPER_2D.replace("-3.141592653589793]", "-0.5]").replace("3.141592653589793]",
                                                                        "0.5]")
    with pytest.raises(ScenarioError, match="localize.theta: must lie inside the prior box"):
        scenario_from_dict(_parse(narrow))


def _parse(text):
    return tomllib.loads(text)


def _with_localize_keys(lines: str):
    return scenario_from_dict(_parse(PAPER_2D.replace("[localize]\n", f"[localize]\n{lines}\n")))


def test_mode_disagreement_follows_the_mode_mixture():
    assert _with_localize_keys("eid_disagreement = 0.2").localize.eid_disagreement == 0.2
    off = _with_localize_keys("eid_modes = false\neid_disagreement = 0.0").localize
    assert (off.eid_modes, off.eid_disagreement) == (False, 0.0)
    with pytest.raises(ScenarioError, match="localize.eid_disagreement: needs eid_modes = true"):
        _with_localize_keys("eid_modes = false\neid_disagreement = 0.3")
    with pytest.raises(ScenarioError, match="localize.eid_disagreement: "):
        _with_localize_keys("eid_disagreement = 1.5")


REMOVE_SENSOR = ('[sensor]\nmode = "overlap"\nrate_hz = 20.0\nfalse_positive = 0.0\n'
                 'false_negative = 0.0\n')
BOW_TIE = 'shape = "polygon"\nvertices = [[0.1, 0.6], [0.3, 0.8], [0.3, 0.6], [0.1, 0.8]]'
CIRCLE = 'shape = "circle"\ncenter = [0.25, 0.70]\nradius = 0.10'

BAD_2D = [
    # (replacements, field path, problem)
    ([("radius = 0.10", "radius = -0.1")], "objects[0].radius", "must be > 0, got -0.1"),
    ([("[sensor]", "[ergodic]\nbasis = 1\n\n[sensor]")], "ergodic.basis",
     "must be >= 2, got 1"),
    ([("radius = 0.10", 'radius = "big"')], "objects[0].radius", "must be a number"),
    ([("radius = 0.10", "radius = inf")], "objects[0].radius", "must be finite"),
    ([('shape = "circle"', 'shape = "hexagon"')], "objects[0].shape", "unknown shape 'hexagon'"),
    ([('shape = "circle"\n', "")], "objects[0].shape", "missing required key"),
    ([("radius = 0.10", "radius = 0.10\ncolour = 3")], "objects[0].colour", "unknown key"),
    ([("radius = 0.10\n", "")], "objects[0].radius", "missing required key"),
    ([("center = [0.25, 0.70]", "center = [0.25, 0.70, 0.1]")], "objects[0].center",
     "must have shape (2,)"),
    ([("center = [0.25, 0.70]", "center = [0.05, 0.70]")], "objects[0]",
     "must lie inside the domain"),
    ([("size = [0.18, 0.18]", "size = [0.18, 0.0]")], "objects[1].size", "must be > 0"),
    ([("radii = [0.16, 0.07]", "radii = [0.16]")], "objects[2].radii", "must have shape (2,)"),
    ([(CIRCLE, BOW_TIE)], "objects[0].vertices", "edges 0 and 2 intersect"),
    ([("name = \"paper-2d\"", "name = \"paper 2d\"")], "name", "must be non-empty"),
    ([("name = \"paper-2d\"\n", "")], "name", "missing required key"),
    ([("upper = [1.0, 1.0]", "upper = [1.0, 0.0]")], "domain.upper", "must be > lower"),
    ([("lower = [0.0, 0.0]", "lower = [0.0, 0.0, 0.0, 0.0]", 1)], "domain.lower", "2 or 3"),
    ([("u_max = 1.0", "u_max = 1.0\nmass = 2.0")], "robot.mass", "unknown key"),
    ([("dt = 0.05\n", "")], "robot.dt", "missing required key"),
    ([("dt = 0.05", "dt = -0.05")], "robot.dt", "must be > 0"),
    ([('dynamics = "double_integrator"', 'dynamics = "rocket"')], "robot.dynamics",
     "must be one of"),
    ([('x0 = [0.1, 0.1]\n', 'x0 = [1.5, 0.1]\n', 1)], "robot.x0", "must lie in the domain"),
    ([('x0 = [0.1, 0.1]\n', 'x0 = [0.25, 0.7]\n', 1)], "robot.x0",
     "must not start inside objects[0]"),
    ([('x0 = [0.1, 0.1]\n', 'x0 = [0.1]\n', 1)], "robot.x0", "must have shape (2,)"),
    ([(REMOVE_SENSOR, "")], "sensor", "missing required key"),
    ([("rate_hz = 20.0", "rate_hz = -5.0")], "sensor.rate_hz", "must be > 0"),
    ([("false_positive = 0.0", "false_positive = 1.5")], "sensor.false_positive",
     "must be in [0, 1)"),
    ([("false_positive = 0.0", "false_positive = 0.6"),
      ("false_negative = 0.0", "false_negative = 0.5")], "sensor.false_positive", "must be < 1"),
    ([('mode = "overlap"', 'mode = "collision"')], "sensor.mode", "physics or hardware backend"),
    ([("false_negative = 0.0", "false_negative = 0.0\nmin_travel = -0.1")], "sensor.min_travel",
     "must be >= 0, got -0.1"),
    ([("duration = 60.0", "duration = -1.0", 1)], "explore.duration", "must be > 0, got -1.0"),
    ([('learner = "svm"', 'learner = "forest"')], "explore.learner", "must be one of"),
    ([('learner = "svm"', 'learner = "svm"\nuniform_weight = 1.5')], "explore.uniform_weight",
     "must be <= 1"),
    ([('learner = "svm"', 'learner = "svm"\ngrid = 32.5')], "explore.grid",
     "must be an integer"),
    ([("duration = 60.0\ntheta", "duration = 0.0\ntheta")], "localize.duration", "must be > 0"),
    ([("particles = 1000", "particles = true")], "localize.particles", "must be an integer"),
    ([("particles = 1000", "particles = 1")], "localize.particles", "must be >= 2"),
    ([("theta = [0.5, 0.6, -1.1]", "theta = [0.5, 0.6]")], "localize.theta",
     "must have shape (3,)"),
    ([("theta = [0.5, 0.6, -1.1]", "theta = [1.1, 0.6, -1.1]")], "localize.theta",
     "moves objects[0] out of the search space"),
    ([("theta = [0.5, 0.6, -1.1]", "theta = [0.5, 1.1, -1.1]")], "localize.theta",
     "must lie inside the prior box"),
    ([("prior_upper = [1.2, 1.0, 3.141592653589793]", "prior_upper = [1.2, 1.0, -3.2]")],
     "localize.prior_upper", "must be > prior_lower"),
    ([("search_upper = [1.2, 1.2]", "search_upper = [1.2, 1.2, 1.0]")], "localize.search_upper",
     "must have shape (2,)"),
    ([("particles = 1000\nx0 = [0.1, 0.1]", "particles = 1000\nx0 = [1.3, 0.1]")], "localize.x0",
     "must lie in the search space"),
    ([("particles = 1000\nx0 = [0.1, 0.1]", "particles = 1000\nx0 = [0.56, 0.91]")],
     "localize.x0", "must not start inside objects[0]"),
    ([("[explore]", "[extra]\nfoo = 1\n\n[explore]")], "extra", "unknown key"),
    ([("radius = 0.10", "radius = = 0.10")], "", "TOML syntax error"),
]


BAD_3D = [
    ([('dynamics = "double_integrator"', 'dynamics = "unicycle"')], "robot.dynamics",
     "'unicycle' is planar"),
    ([('shape = "sphere"\ncenter = [0.74, 0.28, 0.68]\nradius = 0.13',
       'shape = "circle"\ncenter = [0.74, 0.28]\nradius = 0.13')], "objects[1].shape",
     "'circle' is a 2-D shape but the domain is 3-D"),
    ([("minor_radius = 0.07", "minor_radius = 0.2")], "objects[0].minor_radius",
     "must be < major_radius"),
    ([("theta = [0.62, 0.58, 0.60, 0.3, -0.2, 1.4]", "theta = [0.5, 0.5, 0.0]")],
     "localize.theta", "must have shape (6,)"),
    ([("particles = 2000\n", "particles = 2000\nprior_max_angle = 4.0\n")],
     "localize.prior_max_angle", "must be <= 3.14"),
    ([("1.4]", "3.4]")], "localize.theta", "rotation angle be at most"),
    ([("theta = [0.62, 0.58", "theta = [0.9, 0.58")], "localize.theta",
     "moves objects[1] out of the search space"),
]


def _apply(text, replacements):
    for old, new, *count in replacements:
        assert old in text, old
        text = text.replace(old, new, *count)
    return text


@pytest.mark.parametrize("base, replacements, field, problem",
                         [("2d", *case) for case in BAD_2D] + [("3d", *case) for case in BAD_3D],
                         ids=[f"{b}-{c[1] or 'syntax'}-{i}" for i, (b, c) in
                              enumerate([("2d", c) for c in BAD_2D] + [("3d", c) for c in BAD_3D])])
def test_bad_scenario_names_file_and_field(tmp_path, base, replacements, field, problem):
    path = tmp_path / "bad.toml"
    path.write_text(_apply(PAPER_2D if base == "2d" else PAPER_3D, replacements))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    assert "\n" not in message
    prefix = f"{path}: {field}: " if field else f"{path}: "
    assert message.startswith(prefix), message
    assert problem in message, message


def test_missing_file_and_unreadable_content(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError, match=rf"^{missing}: file not found$"):
        load_scenario(missing)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"name = \"\xff\xfe\"\n")
    with pytest.raises(ScenarioError, match=rf"^{binary}: "):
        load_scenario(binary)
    with pytest.raises(ScenarioError, match=rf"^{tmp_path}: cannot read the file"):
        load_scenario(tmp_path)


def test_empty_object_list_and_wrong_section_type():
    data = _parse(PAPER_2D)
    data["objects"] = []
    with pytest.raises(ScenarioError, match=r"^mem\.toml: objects: must have at least 1"):
        scenario_from_dict(data, "mem.toml")
    data = _parse(PAPER_2D)
    data["robot"] = 3
    with pytest.raises(ScenarioError, match=r"^<scenario>: robot: must be a table, got 3"):
        scenario_from_dict(data)


def test_every_problem_is_listed_one_line_each():
    text = _apply(PAPER_2D, [("radius = 0.10", "radius = -0.1"), ("dt = 0.05", "dt = -0.05"),
                             ('learner = "svm"', 'learner = "forest"')])
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(_parse(text), "three.toml")
    assert info.value.problems == (
        "three.toml: objects[0].radius: must be > 0, got -0.1",
        "three.toml: robot.dt: must be > 0, got -0.05",
        "three.toml: explore.learner: must be one of 'svm', 'gp' or 'kernel', got 'forest'")
    assert str(info.value) == "\n".join(info.value.problems)


def _with_tables(tables: dict) -> dict:
    data = _parse(PAPER_2D)
    for section, values in tables.items():
        data[section].update(values)
    return data


@pytest.mark.parametrize("tables, problems", [
    ({"robot": {"options": {"radius": 0.03}}},
     ["robot.options.radius: the kinematic backend takes no options"]),
    ({"robot": {"backend": "mujoco", "options": {"walls": False, "wall": True,
                                                 "collision": {"x_thresh": 5.0}}}},
     ["robot.options.wall: unknown option of the mujoco backend; allowed: body, collision, "
      "command_mode, drive, dt_physics, length_scale, n_outline, object_height, "
      "pose_timeout, reading_position, tracker, walls",
      "robot.options.collision.x_thresh: unknown setting; allowed: dead_time, imu_rate_hz, "
      "noise_sd, spike_rate, spike_sd, x_speed, x_threshold, y_speed, y_threshold"]),
    ({"robot": {"backend": "mujoco", "options": {"tracker": 3}}},
     ["robot.options.tracker: must be a table, got 3"]),
    ({"explore": {"learner_options": {"sigma2": 0.02, "sigma": 1.0, "random_state": 3}}},
     ["explore.learner_options.sigma: unknown option of learner 'svm'; allowed: C, "
      "class_weight, cv, max_samples, noise_cap, resolution, sigma2",
      "explore.learner_options.random_state: unknown option of learner 'svm'; allowed: C, "
      "class_weight, cv, max_samples, noise_cap, resolution, sigma2"]),
    ({"explore": {"learner": "kernel", "learner_options": {"sigma2": 0.01}}},
     ["explore.learner_options.sigma2: unknown option of learner 'kernel'; allowed: "
      "bandwidth, outside, prior_a, prior_b, shape"]),
])
def test_unknown_option_keys_are_rejected_at_load(tables, problems):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(_with_tables(tables), "o.toml")
    assert info.value.problems == tuple(f"o.toml: {p}" for p in problems)


@pytest.mark.parametrize("tables, problem", [
    ({"explore": {"learner_options": {"sigma2": -0.01}}},
     "explore.learner_options.sigma2: must be > 0, got -0.01"),
    ({"explore": {"learner_options": {"cv": 1}}},
     "explore.learner_options.cv: must be an integer >= 2, got 1"),
    ({"explore": {"learner": "kernel", "learner_options": {"prior_a": 0.0}}},
     "explore.learner_options.prior_a: must be > 0, got 0.0"),
    ({"explore": {"learner": "kernel", "learner_options": {"shape": [4]}}},
     "explore.learner_options.shape: must be 2 ints >= 1 (image convention), got [4]"),
    ({"explore": {"learner": "gp", "learner_options": {"amplitude_bounds": [2.0, 1.0]}}},
     "explore.learner_options.amplitude_bounds: must be a pair 0 < low < high, got [2.0, 1.0]"),
    ({"explore": {"learner": "gp", "learner_options": {"amplitude_bounds": 5}}},
     "explore.learner_options.amplitude_bounds: must have shape (2,), got shape ()"),
    ({"explore": {"learner": "gp", "learner_options": {"optimize": "yes"}}},
     "explore.learner_options.optimize: must be true or false, got 'yes'"),
    ({"explore": {"learner": "kernel", "learner_options": {"shape": 4}}},
     "explore.learner_options.shape: must be 2 ints >= 1 (image convention), got 4"),
    ({"explore": {"learner": "kernel", "learner_options": {"shape": [True, 4]}}},
     "explore.learner_options.shape: must be 2 ints >= 1 (image convention), got [True, 4]"),
])
def test_bad_learner_option_values_are_rejected_at_load(tables, problem):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(_with_tables(tables), "o.toml")
    assert info.value.problems == (f"o.toml: {problem}",)


@pytest.mark.parametrize("backend", ["mujoco", "sphero", "ros"])
def test_every_robot_option_of_a_backend_is_a_constructor_parameter(backend):
    accepted = robot_options(backend)
    options = {key: {} if table else 1 for key, table in accepted.items()}
    data = _with_tables({"robot": {"backend": backend, "options": options}})
    if backend != "mujoco":
        data["sensor"]["mode"] = "collision"
    assert scenario_from_dict(data).robot.options.keys() == accepted.keys()
    assert not {"x0", "rate_hz", "u_max", "self"} & accepted.keys()


def test_scenario_is_immutable():
    s = load_scenario("paper-2d")
    with pytest.raises(ValueError, match="frozen"):
        s.explore = None


@pytest.mark.parametrize("bound,ok", [([1.0, 3.0], True), ([1.0, -3.0], False), (-1.0, False),
                                      ([1.0, 2.0, 3.0], False), ([], False)])
def test_unicycle_takes_one_bound_per_input(bound, ok):
    data = load_scenario("paper-2d").model_dump()
    data["robot"].update(dynamics="unicycle", u_max=bound)
    if ok:
        np.testing.assert_allclose(scenario_from_dict(data, "u.toml").dynamics().u_max, bound)
    else:
        with pytest.raises(ScenarioError, match=r"^u\.toml: robot\.u_max: "):
            scenario_from_dict(data, "u.toml")


@pytest.mark.parametrize("table, message", [
    ("mh_stepz = 3", "localize.filter.mh_stepz: unknown filter setting"),
    ("mh_steps = -3", "localize.filter.mh_steps: must be an integer >= 0"),
    ("global_std = [0.01]", r"localize.filter.global_std: must have shape \(2,\)"),
])
def test_filter_settings_are_validated_at_load(tmp_path, table, message):
    path = tmp_path / "s.toml"
    path.write_text(PAPER_2D + f"\n[localize.filter]\n{table}\n")
    with pytest.raises(ScenarioError, match=message):
        load_scenario(path)


def test_filter_settings_reach_the_filter(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(PAPER_2D
                    + "\n[localize.filter]\nmh_steps = 1\ndecorrelation = 0.02\n")
    settings = load_scenario(path).localize.filter_settings()
    assert settings.mh_steps == 1 and settings.decorrelation == 0.02
    assert settings.global_sweeps == 3


def test_collision_sensing_brings_its_own_defaults():
    from ergoloc.experiments.scenario import COLLISION_DEFAULTS, load_scenario

    sphero = load_scenario("sphero-experiment")
    assert sphero.sensor.min_travel == COLLISION_DEFAULTS["min_travel"] == 0.02
    assert sphero.explore.grid == 128
    assert sphero.explore.learner_options == {"bandwidth": 0.03, "prior_a": 0.02,
                                              "prior_b": 0.98}
    paper = load_scenario("paper-2d")
    assert paper.sensor.min_travel == 0.0 and paper.explore.grid == 64


def test_collision_defaults_sit_under_the_files_own_settings():
    from ergoloc.experiments.scenario import load_scenario, scenario_from_dict

    table = load_scenario("sphero-experiment").model_dump()
    table["sensor"]["min_travel"] = 0.05
    table["explore"].update(grid=64, learner_options={"bandwidth": 0.05})
    own = scenario_from_dict(table)
    assert own.sensor.min_travel == 0.05 and own.explore.grid == 64
    assert own.explore.learner_options == {"bandwidth": 0.05, "prior_a": 0.02, "prior_b": 0.98}
    table["explore"].update(learner="svm", learner_options={})
    assert scenario_from_dict(table).explore.learner_options == {}


def test_overrides_make_a_new_scenario_and_keep_the_rest(paper):
    changed = paper.with_overrides(explore_duration=4, localize_duration=2.0, particles=50,
                                   learner="kernel")
    assert changed is not paper and changed.source == paper.source
    assert (changed.explore.duration, changed.explore.learner) == (4.0, "kernel")
    assert (changed.localize.duration, changed.localize.particles) == (2.0, 50)
    assert changed.model_copy(update={"explore": paper.explore,
                                      "localize": paper.localize}) == paper
    assert paper.with_overrides() is paper
    assert paper.with_overrides(particles=None).localize == paper.localize


@pytest.mark.parametrize("kwargs, field", [
    ({"explore_duration": 0.0}, "duration"), ({"localize_duration": -1.0}, "duration"),
    ({"particles": 1}, "particles"), ({"particles": 2.5}, "particles"),
    ({"learner": "tree"}, "learner"),
])
def test_bad_overrides_name_the_field(paper, kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}: "):
        paper.with_overrides(**kwargs)


def test_localize_overrides_need_a_localize_section():
    flat = _without_localize(PAPER_3D, "paper-3d")
    with pytest.raises(ScenarioError, match=r"^paper-3d: localize: .*no \[localize\]"):
        flat.with_overrides(particles=100)
    assert flat.with_overrides(explore_duration=1.0).explore.duration == 1.0


def test_a_learner_override_brings_that_learners_own_defaults():
    sphero = load_scenario("sphero-experiment")
    assert sphero.with_overrides(learner="svm").explore.learner_options == {}
    kernel = sphero.with_overrides(learner="svm").with_overrides(learner="kernel")
    assert kernel.explore.learner_options == sphero.explore.learner_options
    assert sphero.with_overrides(learner="kernel") is sphero


def test_a_learner_error_outside_the_table_is_placed_at_the_table():
    assert learner_value_problems("kernel", [0.0, 0.0], [1.0, -1.0], {"bandwidth": 0.05}) == [
        ((), "bounds: must be lower < upper on every axis, got lower=[0.0, 0.0] upper=[1.0, -1.0]")]
    assert learner_value_problems("svm", [0.0, 0.0], [1.0, 1.0], {"sigma2": 0.01}) == []


@pytest.mark.parametrize("learner, options, field", [
    ("svm", {"sigma2": -1.0}, "sigma2"), ("gp", {"length_scale_bounds": [0.2, 0.1]},
                                         "length_scale_bounds"),
    ("kernel", {"shape": [8]}, "shape"), ("kernel", {"outside": "wrap"}, "outside"),
])
def test_a_learner_error_is_placed_at_its_option(learner, options, field):
    [(where, rule)] = learner_value_problems(learner, [0.0, 0.0], [1.0, 1.0], options)
    assert where == (field,)
    assert rule.startswith("must ") and not rule.startswith(field)
