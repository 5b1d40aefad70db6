"""Generated layouts: random planar scenarios nobody tuned for.

:func:`generate_layout` turns a layout seed into one complete scenario table
(the contract of :mod:`ergoloc.experiments.scenario`); :func:`layout_toml`
gives its TOML text, byte for byte the same for the same seed and options.
A layout holds:

- 2 to 6 objects (``objects``) in the unit-square model frame P, each drawn
  from every planar shape of the contract: circles, ellipses, rectangles,
  convex polygons and the non-convex polygons L, U, T, zig-zag and star.
  The largest dimension of an object lies in ``[0.08, 0.36 - 0.03 n]`` for
  ``n`` objects (:data:`SIZE_RANGE`; larger for some polygon kinds, see
  :data:`MIN_SIZE`), aspect ratios up to 6, and no object is less than
  :data:`MIN_WIDTH` across (the width of a thin bar, the arm of an L);
- placed at least :data:`EDGE_MARGIN` from the domain's edge and at least
  ``min_gap`` from one another (default :data:`MIN_GAP`; with the physics
  backend at least the robot's diameter plus 1 cm);
- by design some layouts are near-symmetric, the hard cases of stage 2: a
  congruent pair of objects (``pair``, with at least one further object) or
  objects paired with their images under a half-turn about the domain's
  centre plus at least one unpaired object (``half-turn``).  No layout is
  exactly symmetric: every layout's :func:`~ergoloc.world.symmetry.self_overlap`
  (its best overlap with a rigidly moved copy of itself away from the
  identity) is at most ``1 - SYMMETRY_MARGIN``, and the value is stated in
  the description;
- sensor noise drawn from :data:`NOISE_FREE_PROBABILITY` (noise-free) and
  the ranges :data:`FALSE_POSITIVE_RANGE`, :data:`FALSE_NEGATIVE_RANGE`,
  unless fixed by the options;
- a stage-1 start and a stage-2 start at least :data:`START_CLEARANCE` (plus
  the robot's radius on the physics backend) from every object, and a true
  transform drawn from the uniform prior such that every object stays
  inside the search space W.

Recommended import::

    from ergoloc.experiments.generate import GenerateOptions, generate_scenario, layout_toml
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import TypeAdapter
from scipy.spatial import ConvexHull

from ergoloc.experiments.scenario import ObjectSpec, Scenario, scenario_from_dict
from ergoloc.experiments.streams import layout_streams
from ergoloc.experiments.tomlfile import dumps
from ergoloc.names import SENSOR_MODES, SIMULATED_BACKENDS
from ergoloc.validation import (
    check_choice,
    check_event_times,
    check_noise_rates,
    check_positive,
    check_rate,
)
from ergoloc.world.environment import Environment, MovedEnvironment, draw_contained_pose
from ergoloc.world.symmetry import self_overlap

#: Model frame P and search space W of every generated layout.
DOMAIN = ([0.0, 0.0], [1.0, 1.0])
SEARCH = ([0.0, 0.0], [1.2, 1.2])
#: Uniform prior box over theta = (t_x, t_y, phi).
PRIOR = ([0.0, 0.0, -math.pi], [1.2, 1.2, math.pi])
#: Distance of every object from the domain's edge.
EDGE_MARGIN = 0.02
#: Smallest width of an object (its thinnest part).
MIN_WIDTH = 0.03
#: Default smallest gap between two objects.
MIN_GAP = 0.03
#: Free distance between a start and every object.
START_CLEARANCE = 0.05
#: Every layout's self-overlap is at most 1 - SYMMETRY_MARGIN.
SYMMETRY_MARGIN = 0.1
#: Sensor noise: probability of a noise-free layout, else uniform rates in these ranges.
NOISE_FREE_PROBABILITY = 0.4
FALSE_POSITIVE_RANGE = (0.0, 0.03)
FALSE_NEGATIVE_RANGE = (0.0, 0.15)
#: Probabilities of the near-symmetric structures (the rest are independent objects).
STRUCTURES = {"independent": 0.55, "pair": 0.3, "half-turn": 0.15}
#: Object kinds and their relative frequencies.
KINDS = {"circle": 1.0, "ellipse": 1.0, "rectangle": 1.0, "convex": 1.0, "L": 0.6, "U": 0.6,
         "T": 0.6, "zigzag": 0.6, "star": 0.6}
#: Largest dimension of an object: uniform in [lo, hi - 0.03 n] for a layout of n objects.
SIZE_RANGE = (0.08, 0.36)
#: Smallest largest-dimension of the polygon kinds, so that their arms are MIN_WIDTH wide.
MIN_SIZE = {"L": 0.12, "U": 0.12, "T": 0.09, "zigzag": 0.125, "star": 0.1}
#: Sphero SPRK diameter, m (physics backend, one domain unit = 1 m).
ROBOT_DIAMETER = 0.073
#: Attempts at a whole layout, and at placing one object, before giving up.
LAYOUT_ATTEMPTS = 200
PLACEMENT_ATTEMPTS = 400

_OBJECT = TypeAdapter(ObjectSpec)


@dataclass(frozen=True)
class GenerateOptions:
    """What ``ergoloc generate`` may set; ``None`` means the default of the backend.

    Parameters
    ----------
    objects : (int, int)
        Smallest and largest number of objects, within 2..6.
    backend : {"kinematic", "mujoco"}
    mode : {"overlap", "collision"}, optional
        Default ``"overlap"`` on the kinematic backend, ``"collision"`` on mujoco.
    min_gap : float, optional
        Smallest distance between objects; default :data:`MIN_GAP`, and with
        mujoco at least the robot's diameter plus 1 cm.
    explore_duration, localize_duration : float, optional
        Default 60 s and 60 s (mujoco: 120 s and 130 s).
    false_positive, false_negative : float, optional
        Fixed sensor noise rates instead of drawn ones.
    move_times : tuple of float
        Times (s, increasing, within stage 2) at which the world moves during
        stage 2 (``[[localize.moves]]``), each to a new pose drawn from the
        prior like ``localize.theta`` (from the layout's own ``moves``
        stream, so the rest of the layout is the same with or without moves).
    """

    objects: tuple[int, int] = (2, 6)
    backend: str = "kinematic"
    mode: str | None = None
    min_gap: float | None = None
    explore_duration: float | None = None
    localize_duration: float | None = None
    false_positive: float | None = None
    false_negative: float | None = None
    move_times: tuple[float, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "move_times", tuple(self.move_times or ()))
        lo, hi = self.objects
        if not (int(lo) == lo and int(hi) == hi and 2 <= lo <= hi <= 6):
            raise ValueError(f"objects: must be two integers MIN MAX with 2 <= MIN <= MAX <= 6, "
                             f"got {lo} {hi}")
        check_choice("backend", self.backend, SIMULATED_BACKENDS)
        if self.mode is not None:
            check_choice("mode", self.mode, SENSOR_MODES)
        if self.backend == "kinematic" and self.mode == "collision":
            raise ValueError("mode: 'collision' needs the physics backend (--backend mujoco)")
        for name in ("min_gap", "explore_duration", "localize_duration"):
            if getattr(self, name) is not None:
                check_positive(name, getattr(self, name))
        if self.min_gap is not None and self.min_gap < self.smallest_gap:
            raise ValueError(f"min_gap: must be >= {self.smallest_gap:g} with the "
                             f"{self.backend} backend, got {self.min_gap}")
        for name in ("false_positive", "false_negative"):
            if getattr(self, name) is not None:
                check_rate(name, getattr(self, name))
        check_event_times("move_times", self.move_times, self.stage_durations[1])

    @property
    def stage_durations(self) -> tuple[float, float]:
        """Seconds of stage 1 and stage 2: the options', or the backend's defaults."""
        mujoco = self.backend == "mujoco"
        return (self.explore_duration or (120.0 if mujoco else 60.0),
                self.localize_duration or (130.0 if mujoco else 60.0))

    @property
    def smallest_gap(self) -> float:
        """The gap the backend needs: 0, or the robot's diameter plus 1 cm with mujoco."""
        return ROBOT_DIAMETER + 0.01 if self.backend == "mujoco" else 0.0

    @property
    def gap(self) -> float:
        """The gap used: ``min_gap``, or the default of the backend."""
        return self.min_gap if self.min_gap is not None else max(MIN_GAP, self.smallest_gap)


def _centre() -> np.ndarray:
    """Centre c_P of the model frame."""
    return 0.5 * (np.asarray(DOMAIN[0]) + np.asarray(DOMAIN[1]))


# --- shapes -----------------------------------------------------------------------------------
def _rot(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def _caliper_width(points: np.ndarray) -> float:
    """Smallest width of the convex hull of ``points`` (rotating calipers)."""
    hull = points[ConvexHull(points).vertices]
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.column_stack([-edges[:, 1], edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:,
                                                                                           None]
    spans = (hull @ normals.T).max(axis=0) - (hull @ normals.T).min(axis=0)
    return float(spans.min())


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _thickness(rng: np.random.Generator, upper: float) -> float:
    return _u(rng, MIN_WIDTH, max(MIN_WIDTH, upper))


def _outline_L(rng, size):
    a, b = size, size * _u(rng, 0.5, 1.0)
    w = _thickness(rng, min(a, b) / 2.0)
    return [[0, 0], [a, 0], [a, w], [w, w], [w, b], [0, b]]


def _outline_U(rng, size):
    a, b = size, size * _u(rng, 0.5, 0.9)
    w = _thickness(rng, min(a / 3.5, b / 2.0))
    return [[0, 0], [a, 0], [a, b], [a - w, b], [a - w, w], [w, w], [w, b], [0, b]]


def _outline_T(rng, size):
    a, b = size, size * _u(rng, 0.5, 0.9)
    w = _thickness(rng, min(a / 3.0, b / 1.5))
    return [[-w / 2, 0], [w / 2, 0], [w / 2, b - w], [a / 2, b - w], [a / 2, b], [-a / 2, b],
            [-a / 2, b - w], [-w / 2, b - w]]


def _outline_zigzag(rng, size):
    m = int(rng.integers(3, 5))
    step = size / m
    h = step * _u(rng, 0.4, 1.0)
    # Vertical band thickness; the perpendicular one is at least w / sqrt(2) (slopes <= 45 deg).
    w = _u(rng, MIN_WIDTH * math.sqrt(2), max(MIN_WIDTH * math.sqrt(2), 0.35 * size))
    lower = [[i * step, h * (i % 2)] for i in range(m + 1)]
    upper = [[x, y + w] for x, y in reversed(lower)]
    return lower + upper


def _outline_star(rng, size):
    points = int(rng.integers(4, 7))
    outer = size / 2
    inner = max(MIN_WIDTH, outer * _u(rng, 0.4, 0.6))
    angles = np.arange(2 * points) * math.pi / points
    radii = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]).tolist()


def _outline_convex(rng, size):
    for _ in range(100):
        k = int(rng.integers(3, 8))
        angles = np.sort(rng.uniform(0, 2 * math.pi, k))
        radii = size / 2 * rng.uniform(0.75, 1.0, k)
        pts = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        hull = pts[ConvexHull(pts).vertices]
        if len(hull) >= 3 and _caliper_width(hull) >= MIN_WIDTH:
            return hull.tolist()
    raise RuntimeError("convex polygon: no wide enough polygon in 100 draws")


_POLYGONS = {"L": _outline_L, "U": _outline_U, "T": _outline_T, "zigzag": _outline_zigzag,
             "star": _outline_star, "convex": _outline_convex}


def _draw_object(kind: str, size: float, rng: np.random.Generator) -> dict:
    """An object spec of ``kind`` centred at the origin, largest dimension about ``size``."""
    size = max(size, MIN_SIZE.get(kind, 0.0))
    angle = _u(rng, -math.pi, math.pi)
    if kind == "circle":
        return {"shape": "circle", "kind": kind, "center": [0.0, 0.0], "radius": size / 2}
    if kind == "ellipse":
        a = size / 2
        return {"shape": "ellipse", "kind": kind, "center": [0.0, 0.0],
                "radii": [a, max(MIN_WIDTH / 2, a / _u(rng, 1.3, 5.0))], "angle": angle}
    if kind == "rectangle":
        return {"shape": "rectangle", "kind": kind, "center": [0.0, 0.0],
                "size": [size, max(MIN_WIDTH, size / _u(rng, 1.0, 6.0))], "angle": angle}
    local = np.asarray(_POLYGONS[kind](rng, size), dtype=float)
    local -= 0.5 * (local.min(axis=0) + local.max(axis=0))
    return {"shape": "polygon", "kind": kind, "vertices": (local @ _rot(angle).T).tolist()}


def _moved(spec: dict, offset, angle: float = 0.0) -> dict:
    """``spec`` rotated by ``angle`` about the origin, then shifted by ``offset``."""
    rot, off = _rot(angle), np.asarray(offset, dtype=float)
    out = dict(spec)
    if "vertices" in spec:
        out["vertices"] = (np.asarray(spec["vertices"]) @ rot.T + off).tolist()
    else:
        out["center"] = (rot @ np.asarray(spec["center"]) + off).tolist()
        if "angle" in spec:
            out["angle"] = float((spec["angle"] + angle + math.pi) % (2 * math.pi) - math.pi)
    return out


def _rounded(value):
    """Drawn numbers rounded to 5 decimals before any check, so the file holds what was
    checked."""
    if isinstance(value, float):
        return round(value, 5)
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def _shape(spec: dict):
    """The world shape of one ``[[objects]]`` spec, built as the scenario loader builds it."""
    return _OBJECT.validate_python({k: v for k, v in spec.items() if k != "kind"}).build()


# --- placement --------------------------------------------------------------------------------
def _gap(a, b) -> float:
    """Smallest distance between two planar shapes (negative when they overlap)."""
    return float(min(b.signed_distance(a.outline(240)).min(),
                     a.signed_distance(b.outline(240)).min()))


def _fits(shape, placed: list, gap: float) -> bool:
    lo, hi = shape.bounds()
    if np.any(lo < np.asarray(DOMAIN[0]) + EDGE_MARGIN) or np.any(
            hi > np.asarray(DOMAIN[1]) - EDGE_MARGIN):
        return False
    return all(_gap(shape, other) >= gap for other in placed)


def _place(specs: list[dict], placed: list, gap: float, rng: np.random.Generator,
           half_turn: bool = False) -> list[dict] | None:
    """Positions for ``specs`` (moved together, and with their half-turn images if asked)."""
    centre = _centre()
    for _ in range(PLACEMENT_ATTEMPTS):
        offset = rng.uniform(DOMAIN[0], DOMAIN[1])
        new = [_moved(spec, offset) for spec in specs]
        if half_turn:
            new += [_moved(_moved(spec, -centre, 0.0), centre, math.pi) for spec in new]
        new = _rounded(new)
        shapes = [_shape(spec) for spec in new]
        if all(_fits(shape, placed + shapes[:i], gap) for i, shape in enumerate(shapes)):
            placed.extend(shapes)
            return new
    return None


def _sizes(n: int, rng: np.random.Generator) -> list[float]:
    return sorted((_u(rng, SIZE_RANGE[0], SIZE_RANGE[1] - 0.03 * n) for _ in range(n)),
                  reverse=True)


def _pick(weights: dict[str, float], rng: np.random.Generator, size: int | None = None):
    names = list(weights)
    p = np.array([weights[k] for k in names])
    idx = rng.choice(len(names), size=size, p=p / p.sum())
    return names[int(idx)] if size is None else [names[int(i)] for i in idx]


@dataclass(frozen=True)
class LayoutPlan:
    """What a layout holds before any geometry: object count, structure and kinds.

    The kinds are in the order of the layout's objects (largest first; a
    ``pair`` starts with its two congruent objects, a ``half-turn`` layout
    with each object followed by its image).
    """

    n: int
    structure: str
    kinds: tuple[str, ...]


def layout_plan(seed: int, options: GenerateOptions | None = None) -> LayoutPlan:
    """The plan of layout ``seed``, drawn from its own stream (cheap: no geometry)."""
    options = GenerateOptions() if options is None else options
    rng = layout_streams(seed)["plan"]
    lo, hi = options.objects
    n = int(rng.integers(lo, hi + 1))
    structure = _pick(STRUCTURES, rng) if n >= 3 else "independent"
    kinds = _pick(KINDS, rng, n)
    plan = LayoutPlan(n, structure, ())
    for j in range(_pairs(plan)):
        kinds[2 * j + 1] = kinds[2 * j]
    return LayoutPlan(n, structure, tuple(kinds))


def _pairs(plan: LayoutPlan) -> int:
    """Number of congruent pairs at the start of the plan's object list."""
    return {"pair": 1, "half-turn": (plan.n - 1) // 2}.get(plan.structure, 0)


def _draw_objects(plan: LayoutPlan, gap: float,
                  rng: np.random.Generator) -> list[dict] | None:
    """One attempt at placing the objects of a plan."""
    n, structure, kinds = plan.n, plan.structure, plan.kinds
    sizes = _sizes(n, rng)
    placed: list = []
    out: list[dict] = []
    pairs = _pairs(plan)
    if structure == "pair":
        first = _draw_object(kinds[0], sizes[0], rng)
        groups = [[first], [_moved(first, [0.0, 0.0], _u(rng, -math.pi, math.pi))]]
    else:
        groups = [[_draw_object(kinds[2 * j], sizes[2 * j], rng)] for j in range(pairs)]
    groups += [[_draw_object(k, size, rng)] for k, size in
               zip(kinds[2 * pairs:], sizes[2 * pairs:], strict=True)]
    for j, group in enumerate(groups):
        mirrored = structure == "half-turn" and j < pairs
        new = _place(group, placed, gap, rng, half_turn=mirrored)
        if new is None:
            return None
        out += new
    return out


def _start(env, lower, upper, clearance: float, rng: np.random.Generator) -> list[float]:
    lo = np.asarray(lower) + START_CLEARANCE
    hi = np.asarray(upper) - START_CLEARANCE
    for _ in range(10_000):
        x = np.asarray(_rounded(rng.uniform(lo, hi).tolist()))
        if env.signed_distance(x[None])[0] >= clearance:
            return [float(v) for v in x]
    raise RuntimeError("start: no free start found")


def _transform(env: Environment, rng: np.random.Generator) -> list[float]:
    theta = draw_contained_pose(env, _centre(), *PRIOR, *SEARCH, rng, 100_000, decimals=5)
    if theta is None:
        raise RuntimeError("theta: no transform keeps the layout inside W")
    return [float(v) for v in theta]


def _noise(options: GenerateOptions, rng: np.random.Generator) -> tuple[float, float]:
    noise_free = rng.random() < NOISE_FREE_PROBABILITY
    fp = 0.0 if noise_free else round(_u(rng, *FALSE_POSITIVE_RANGE), 3)
    fn = 0.0 if noise_free else round(_u(rng, *FALSE_NEGATIVE_RANGE), 3)
    if options.false_positive is not None:
        fp = options.false_positive
    if options.false_negative is not None:
        fn = options.false_negative
    return check_noise_rates(fp, fn)


def _layout_objects(plan: LayoutPlan, gap: float,
                    rng: np.random.Generator) -> tuple[list[dict], float]:
    """Placed objects of a plan and the layout's self-overlap."""
    for _ in range(LAYOUT_ATTEMPTS):
        specs = _draw_objects(plan, gap, rng)
        if specs is None:
            continue
        env = Environment([_shape(s) for s in specs])
        overlap = self_overlap(env)
        if overlap <= 1.0 - SYMMETRY_MARGIN:
            return specs, overlap
    raise ValueError(f"objects: no layout of {plan.n} objects ({plan.structure}) with gap "
                     f"{gap:g} found in {LAYOUT_ATTEMPTS} attempts")


def _robot_tables(options: GenerateOptions) -> dict:
    """``[robot]`` extras, ``[sensor]`` extras and ``[explore]`` of the backend."""
    duration = options.stage_durations[0]
    if options.backend == "kinematic":
        return {"robot": {}, "sensor": {}, "explore": {"duration": duration, "learner": "svm"}}
    # The physics robot (one domain unit = 1 m); collision sensing brings its own defaults.
    return {"robot": {"backend": "mujoco"}, "sensor": {},
            "explore": {"duration": duration, "learner": "kernel"}}


def _describe(seed: int, options: GenerateOptions, specs: list[dict], structure: str,
              overlap: float, fp: float, fn: float) -> str:
    kinds = ", ".join(s["kind"] for s in specs)
    noise = "noise-free sensor" if fp == 0 and fn == 0 else f"false positives {fp:g}, " \
                                                             f"false negatives {fn:g}"
    return (f"Generated by `ergoloc generate --seed {seed}` ({options.backend} backend): "
            f"{len(specs)} objects ({kinds}), {structure} placement, gaps >= {options.gap:g}, "
            f"{noise}; self-overlap {overlap:.3f} (at most {1 - SYMMETRY_MARGIN:g})"
            + "".join(f"; moves at {at:g} s" for at in options.move_times[:1])
            + "".join(f", {at:g} s" for at in options.move_times[1:]))


def generate_layout(seed: int, options: GenerateOptions | None = None) -> dict:
    """The scenario table of layout ``seed`` (plain dict, ready for TOML).

    Parameters
    ----------
    seed : int >= 0
        Layout seed; the same seed and options give the same table.
    options : GenerateOptions, optional

    Returns
    -------
    dict
        A scenario table that :func:`~ergoloc.experiments.scenario.scenario_from_dict`
        accepts.
    """
    options = GenerateOptions() if options is None else options
    plan = layout_plan(seed, options)
    streams = layout_streams(seed)
    specs, overlap = _layout_objects(plan, options.gap, streams["geometry"])
    structure, rng = plan.structure, streams["rest"]
    kinds = [s["kind"] for s in specs]
    specs = [{k: v for k, v in s.items() if k != "kind"} for s in specs]
    fp, fn = _noise(options, rng)
    env = Environment([_shape(s) for s in specs])
    clearance = START_CLEARANCE + (ROBOT_DIAMETER / 2 if options.backend == "mujoco" else 0.0)
    x0 = _start(env, *DOMAIN, clearance, rng)
    theta = _transform(env, rng)
    moved = MovedEnvironment(env, theta, _centre())
    x0_w = _start(moved, *SEARCH, clearance, rng)
    extras = _robot_tables(options)
    mode = options.mode or ("collision" if options.backend == "mujoco" else "overlap")
    described = [{**s, "kind": k} for s, k in zip(specs, kinds, strict=True)]
    return {
        "name": f"gen-{seed}" + ("-mujoco" if options.backend == "mujoco" else ""),
        "description": _describe(seed, options, described, structure, overlap, fp, fn),
        "domain": {"lower": DOMAIN[0], "upper": DOMAIN[1]},
        "objects": specs,
        "robot": {"dynamics": "double_integrator", "dt": 0.05, "u_max": 1.0, "x0": x0,
                  **extras["robot"]},
        "sensor": {"mode": mode, "rate_hz": 20.0, "false_positive": fp, "false_negative": fn,
                   **extras["sensor"]},
        "explore": extras["explore"],
        "localize": {"duration": options.stage_durations[1],
                     "theta": theta, "search_lower": SEARCH[0], "search_upper": SEARCH[1],
                     "prior_lower": PRIOR[0], "prior_upper": PRIOR[1], "particles": 1000,
                     "x0": x0_w, **_moves(env, options.move_times, streams["moves"])},
    }


def _moves(env: Environment, times, rng: np.random.Generator) -> dict:
    """``[[localize.moves]]`` at ``times``, each pose drawn from the prior like ``theta``."""
    if not times:
        return {}
    return {"moves": [{"at": float(at), "theta": _transform(env, rng)} for at in times]}


def generate(seed: int, options: GenerateOptions | None = None) -> tuple[Scenario, str]:
    """Layout ``seed`` as a validated scenario and as its TOML text.

    The text is the same bytes for the same seed and options, and reading it
    gives the same scenario.
    """
    options = GenerateOptions() if options is None else options
    table = generate_layout(seed, options)
    text = dumps(table, header=f"Layout {seed} made by ergoloc generate; edit freely.")
    return scenario_from_dict(table, f"<layout {seed}>"), text


def layout_toml(seed: int, options: GenerateOptions | None = None) -> str:
    """TOML text of layout ``seed``."""
    return generate(seed, options)[1]


def generate_scenario(seed: int, options: GenerateOptions | None = None) -> Scenario:
    """Layout ``seed`` as a validated :class:`~ergoloc.experiments.scenario.Scenario`."""
    return generate(seed, options)[0]


def write_layout(path, seed: int, options: GenerateOptions | None = None, *,
                 overwrite: bool = False) -> Path:
    """Write layout ``seed`` to a TOML file.

    An existing file is refused unless ``overwrite``; a directory always.
    The text is validated before anything is written, and the file appears
    complete or not at all.
    """
    target = Path(path)
    if target.is_dir():
        raise ValueError(f"out: {str(target)!r} is a directory; choose a file name")
    if target.exists() and not overwrite:
        raise ValueError(f"out: {str(target)!r} already exists; pass --overwrite or choose "
                         "another file")
    if not target.parent.is_dir():
        raise ValueError(f"out: parent directory {str(target.parent)!r} does not exist")
    if target.suffix != ".toml":
        raise ValueError(f"out: must end in .toml, got {str(target)!r}")
    text = generate(seed, options)[1]
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(text)
    tmp.replace(target)
    return target
