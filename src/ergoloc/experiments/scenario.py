"""Scenario files: the validated TOML description of an experiment.

A scenario fixes the model frame P (``[domain]``, explored in stage 1), the
objects sigma (``[[objects]]``, paper Sec. III), the robot and its sensor,
the stage 1 exploration (Sec. V, Algorithm 2) and, optionally, the stage 2
localization (Sec. VI, Algorithm 3): the true motion ``theta = (t_x, t_y, phi)``
with ``s_W = R(phi)(s_P - c_P) + t`` (``c_P`` the centre of the domain; in 3-D
``theta = (t, r)``, ``r`` a rotation vector, ``s_W = R(r)(s_P - c_P) + t``),
the search space W and the uniform prior over theta.

Each key is described by the docstring under its field in the section
classes below (:class:`DomainConfig`, the ``*Spec`` classes of
``[[objects]]``, :class:`RobotConfig`, :class:`SensorConfig`,
:class:`ExploreConfig`, :class:`LocalizeConfig`, :class:`FaultsConfig`,
:class:`ErgodicConfig`); the
same descriptions make the JSON schema of :func:`scenario_json_schema`
(``ergoloc schema``) and the scenario reference of the documentation.  The
free-form tables ``[robot.options]`` and ``[explore.learner_options]`` are
checked against the receiving class (:mod:`ergoloc.experiments.options`), ``[localize.filter]``
against :class:`~ergoloc.localization.filter_settings.FilterSettings`.

The default exploration floor of stage 1, ``[explore] uniform_weight``, mixes
the likelihood target with the uniform density so that the robot does not
circle the first objects it finds; under a planar overlap sensor with false
contacts it is lower, so that the robot revisits the blobs of its map; how
the defaults were measured is in the design notes of the documentation.

Every problem in a file -- TOML syntax, a missing or unknown key, a wrong
type, length or value, an unknown option, an object outside the domain, a
start inside an object, a ``theta`` that moves an object out of W -- is
reported by :class:`ScenarioError`, one line per problem naming the file,
the field path and the problem, e.g.
``x.toml: objects[1].radius: must be > 0, got -0.1``.  All the problems
found are listed, not only the first.

Recommended import::

    from ergoloc.experiments.scenario import Scenario, ScenarioError, load_scenario
"""

from __future__ import annotations

import inspect
import math
import re
import tomllib
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

from ergoloc.dynamics import ControlAffine, make_dynamics
from ergoloc.experiments.bundled import resolve_scenario
from ergoloc.experiments.options import (
    learner_option_problems,
    learner_value_problems,
    robot_option_problems,
)
from ergoloc.localization.filter_settings import FilterSettings
from ergoloc.names import BACKENDS, DYNAMICS, LEARNERS, SENSOR_MODES, SIMULATED_BACKENDS
from ergoloc.validation import (
    check_array,
    check_box,
    check_choice,
    check_event_times,
    check_integer,
    check_positive,
    check_positive_array,
)
from ergoloc.world.environment import Environment, MovedEnvironment
from ergoloc.world.faults import check_outages
from ergoloc.world.kinematic import KinematicRobot
from ergoloc.world.sensor import ContactSensor
from ergoloc.world.shapes import (
    SHAPES,
    Box,
    Circle,
    Ellipse,
    Ellipsoid,
    Polygon,
    Rectangle,
    Shape,
    Sphere,
    Torus,
)

DEFAULT_UNIFORM_WEIGHT = {2: 0.75, 3: 0.75}
"""Default exploration floor ``[explore] uniform_weight`` by dimension."""

NOISY_FLOOR = {"per_false_positive": 10.0, "lowest": 0.25}
"""Planar overlap sensing with false contacts lowers the default floor of stage 1 by
``per_false_positive`` times the false-positive rate, to no less than ``lowest``: a blob of
the map may be a false contact, and only a revisit tells (docs/design-notes.md)."""


def default_uniform_weight(dim: int, mode: str, false_positive: float) -> float:
    """The default ``[explore] uniform_weight`` of a ``dim``-D scenario with this sensor."""
    weight = DEFAULT_UNIFORM_WEIGHT[dim]
    if dim == 2 and mode == "overlap" and false_positive > 0.0:
        lowered = weight - NOISY_FLOOR["per_false_positive"] * false_positive
        weight = max(NOISY_FLOOR["lowest"], lowered)
    return weight

DEFAULT_GRID = {2: 64, 3: 24}
"""Default model grid cells per axis ``[explore] grid`` by dimension (overlap sensing)."""

COLLISION_DEFAULTS = {
    "min_travel": 0.02,
    "grid": 128,
    "learner_options": {"kernel": {"bandwidth": 0.03, "prior_a": 0.02, "prior_b": 0.98},
                        "svm": {}, "gp": {}},
}
"""Defaults of collision sensing (``[sensor] mode = "collision"``), in place of those of
overlap sensing: the travel gate (domain units), the model grid (cells per axis, 2-D) and
the learner options merged under the file's own.  The reasons and the measurements are in
docs/design-notes.md."""

OVERLAP_LEARNER_DEFAULTS = {"svm": {"sigma2": 0.0025}, "kernel": {}, "gp": {}}
"""Learner options of planar overlap sensing, merged under the file's own: the SVM's kernel
variance (sigma^2 in squared domain units; the paper's 0.01 blurs objects 3 cm wide).  The
scenarios of the paper set the paper's value; the measurements are in docs/design-notes.md."""

DEFAULT_LOCALIZE_UNIFORM_WEIGHT = 0.5
"""Default stage-2 exploration floor ``[localize] uniform_weight`` (see docs/design-notes.md)."""

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_MESSAGE_FIELD = re.compile(r"^([A-Za-z_][A-Za-z0-9_.\[\]]*): (.*)$", re.DOTALL)


class ScenarioError(ValueError):
    """A scenario file is missing, unreadable or invalid.

    Parameters
    ----------
    problems : str or sequence of str
        One line per problem, each ``"<source>: <field>: <problem>"``; the
        message is these lines joined by newlines.
    """

    def __init__(self, problems):
        self.problems = (problems,) if isinstance(problems, str) else tuple(problems)
        super().__init__("\n".join(self.problems))


class _Table(BaseModel):
    # The docstring under each field is its description (JSON schema, reference pages).
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False,
                              use_attribute_docstrings=True)


def _check_length(name: str, values: list[float], n: int) -> None:
    check_array(name, values, (n,))


def _check_box(lower_name: str, upper_name: str, lower: list[float], upper: list[float],
               n: int) -> None:
    check_box(lower, upper, names=(lower_name, upper_name), dim=n)


def _inside(point, lower, upper) -> bool:
    p, lo, hi = (np.asarray(a, dtype=float) for a in (point, lower, upper))
    return bool(np.all(p >= lo) and np.all(p <= hi))


def _box_inside(inner_lo, inner_hi, lower, upper) -> bool:
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    tol = 1e-9 * float(np.max(hi - lo))
    return bool(np.all(inner_lo >= lo - tol) and np.all(inner_hi <= hi + tol))


def _collision_2d(mode: str, dim: int) -> bool:
    """Whether the collision defaults apply: collision sensing in a planar domain."""
    return mode == "collision" and dim == 2


def _learner_defaults(learner: str, mode: str, dim: int) -> dict:
    """The options a learner gets under the file's own, by sensor mode and dimension."""
    if dim != 2:
        return {}
    table = (COLLISION_DEFAULTS["learner_options"] if _collision_2d(mode, dim)
             else OVERLAP_LEARNER_DEFAULTS)
    return dict(table[learner])


def _fmt(values) -> str:
    return "[" + ", ".join(f"{float(v):.4g}" for v in values) + "]"


# --- objects ----------------------------------------------------------------------------------
class _ShapeSpec(_Table):
    """An ``[[objects]]`` entry; values are checked by building the shape."""

    def build(self) -> Shape:
        """The world shape described by this entry."""
        raise NotImplementedError

    @model_validator(mode="after")
    def _buildable(self):
        self.build()
        return self


class CircleSpec(_ShapeSpec):
    """``shape = "circle"``: ``center`` [x, y], ``radius``."""

    shape: Literal["circle"]
    center: list[float]
    """Centre [x, y]."""
    radius: float
    """Radius (> 0)."""

    def build(self) -> Circle:
        return Circle(self.center, self.radius)


class EllipseSpec(_ShapeSpec):
    """``shape = "ellipse"``: ``center``, semi-axes ``radii``, ``angle`` (rad CCW, default 0)."""

    shape: Literal["ellipse"]
    center: list[float]
    """Centre [x, y]."""
    radii: list[float]
    """Semi-axes [a, b] (> 0), along x and y before the rotation."""
    angle: float = 0.0
    """Rotation counter-clockwise, in rad."""

    def build(self) -> Ellipse:
        return Ellipse(self.center, self.radii, self.angle)


class RectangleSpec(_ShapeSpec):
    """``shape = "rectangle"``: ``center``, full side lengths ``size``, ``angle`` (default 0)."""

    shape: Literal["rectangle"]
    center: list[float]
    """Centre [x, y]."""
    size: list[float]
    """Full side lengths [width, height] (> 0), along x and y before the rotation."""
    angle: float = 0.0
    """Rotation counter-clockwise, in rad."""

    def build(self) -> Rectangle:
        return Rectangle(self.center, self.size, self.angle)


class PolygonSpec(_ShapeSpec):
    """``shape = "polygon"``: ``vertices`` [[x, y], ...] of a simple polygon."""

    shape: Literal["polygon"]
    vertices: list[list[float]]
    """At least 3 corners [[x, y], ...] in order around a simple (not self-intersecting)
    polygon."""

    def build(self) -> Polygon:
        for i, v in enumerate(self.vertices):
            if len(v) != 2:
                raise ValueError(f"vertices[{i}]: must have 2 numbers [x, y], got {len(v)}")
        return Polygon(self.vertices)


class SphereSpec(_ShapeSpec):
    """``shape = "sphere"``: ``center`` [x, y, z], ``radius``."""

    shape: Literal["sphere"]
    center: list[float]
    """Centre [x, y, z]."""
    radius: float
    """Radius (> 0)."""

    def build(self) -> Sphere:
        return Sphere(self.center, self.radius)


class EllipsoidSpec(_ShapeSpec):
    """``shape = "ellipsoid"``: ``center``, axis-aligned semi-axes ``radii``."""

    shape: Literal["ellipsoid"]
    center: list[float]
    """Centre [x, y, z]."""
    radii: list[float]
    """Semi-axes [a, b, c] (> 0) along x, y and z."""

    def build(self) -> Ellipsoid:
        return Ellipsoid(self.center, self.radii)


class BoxSpec(_ShapeSpec):
    """``shape = "box"``: ``center``, axis-aligned full side lengths ``size``."""

    shape: Literal["box"]
    center: list[float]
    """Centre [x, y, z]."""
    size: list[float]
    """Full side lengths [x, y, z] (> 0)."""

    def build(self) -> Box:
        return Box(self.center, self.size)


class TorusSpec(_ShapeSpec):
    """``shape = "torus"``: ``center``, ``major_radius``, ``minor_radius``, axis along z."""

    shape: Literal["torus"]
    center: list[float]
    """Centre [x, y, z]."""
    major_radius: float
    """Distance from the centre to the middle of the tube (> minor_radius)."""
    minor_radius: float
    """Radius of the tube (> 0)."""

    def build(self) -> Torus:
        return Torus(self.center, self.major_radius, self.minor_radius)


ObjectSpec = Annotated[
    CircleSpec | EllipseSpec | RectangleSpec | PolygonSpec | SphereSpec | EllipsoidSpec | BoxSpec
    | TorusSpec,
    Field(discriminator="shape"),
]


# --- sections ---------------------------------------------------------------------------------
def _raise_option_problems(table: str, problems: list, value: dict) -> None:
    """Raise every problem of a free-form option table at once (one error per key)."""
    if not problems:
        return
    errors = []
    for loc, message in problems:
        got = value
        for key in loc:
            got = got[key]
        errors.append(InitErrorDetails(
            type=PydanticCustomError("unknown_option", "{message}", {"message": message}),
            loc=loc, input=got))
    raise ValidationError.from_exception_data(table, errors)


class DomainConfig(_Table):
    """``[domain]``: the model frame P, a box in 2-D or 3-D."""

    lower: list[float]
    """Lower corner, 2 or 3 numbers (the domain's dimension v)."""
    upper: list[float]
    """Upper corner, v numbers, each above the lower one."""

    @model_validator(mode="after")
    def _box(self):
        if len(self.lower) not in (2, 3):
            raise ValueError(f"lower: must have 2 or 3 numbers, got {len(self.lower)}")
        _check_box("lower", "upper", self.lower, self.upper, len(self.lower))
        return self

    @property
    def dim(self) -> int:
        """Dimension ``v`` of the search space (2 or 3)."""
        return len(self.lower)

    @property
    def centre(self) -> np.ndarray:
        """Centre ``c_P`` of the domain, shape ``(v,)``."""
        return 0.5 * (np.asarray(self.lower) + np.asarray(self.upper))


class RobotConfig(_Table):
    """``[robot]``: dynamics, control step, input bound, start and backend."""

    dynamics: Literal[DYNAMICS]
    """Robot model the controller plans with (``unicycle`` is planar only)."""
    dt: float = Field(gt=0)
    """Control step in s: the controller's sampling time."""
    u_max: float | list[float]
    """Input bound: one number for every input, or one per input (kinematic backend only)."""
    x0: list[float]
    """Stage 1 start position in the domain (v numbers, outside every object), at rest."""
    backend: Literal[BACKENDS] = "kinematic"
    """Robot that runs the stage: ``kinematic`` (the simulator), ``mujoco`` (the Sphero
    simulation, optional extra ``physics``), or the hardware adapters ``sphero`` and ``ros``."""
    options: dict[str, Any] = Field(default_factory=dict)
    """Parameters of the backend's robot, checked against its constructor when the file is
    loaded (the kinematic robot takes none)."""

    @field_validator("options")
    @classmethod
    def _known_options(cls, value: dict, info: ValidationInfo) -> dict:
        backend = info.data.get("backend")
        if backend is not None:
            _raise_option_problems("options", robot_option_problems(backend, value), value)
        return value


class SensorConfig(_Table):
    """``[sensor]``: contact mode, sample rate, noise rates and travel gate."""

    mode: Literal[SENSOR_MODES]
    """``overlap``: the sensing point is inside an object (kinematic); ``collision``: the robot
    bumped into one (physics and hardware backends)."""
    rate_hz: float
    """Samples per second (> 0)."""
    false_positive: float
    """Probability of a contact reading in free space, in [0, 1]."""
    false_negative: float
    """Probability of a free reading on an object, in [0, 1]; the two rates sum to less
    than 1."""
    min_travel: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    """Report a free reading only after the sensing point has moved this far (domain units)
    from the last reported reading; every contact is reported (0: every sample).  If absent
    0 with overlap sensing, 0.02 with collision sensing (``COLLISION_DEFAULTS``)."""

    @model_validator(mode="before")
    @classmethod
    def _mode_defaults(cls, data):
        if isinstance(data, dict) and data.get("min_travel") is None:
            collision = data.get("mode") == "collision"
            data = {**data, "min_travel": COLLISION_DEFAULTS["min_travel"] if collision else 0.0}
        return data

    @model_validator(mode="after")
    def _buildable(self):
        self.build()
        return self

    def build(self) -> ContactSensor:
        """The :class:`~ergoloc.world.sensor.ContactSensor` described here."""
        return ContactSensor(self.mode, self.rate_hz, self.false_positive, self.false_negative)


class FaultsConfig(_Table):
    """``[faults]``: faults injected into the simulated backends, in both stages.

    Tracker noise and latency are options of the robot (``[robot.options]``),
    false contacts and misses rates of the sensor (``[sensor]``).
    """

    dropout: float = 0.0
    """Probability that a sensor sample is lost (reading and position), in [0, 1);
    independent per sample."""
    tracker_outages: list[list[float]] = Field(default_factory=list)
    """Intervals ``[start, end]`` (s since the start of a stage, ``0 <= start < end``)
    without a pose from the tracker; physics backend only.  An outage stops the robot
    once the pose is older than its ``pose_timeout``, and the run resumes when frames
    are back, as on hardware."""

    @field_validator("dropout")
    @classmethod
    def _probability(cls, value: float) -> float:
        if not 0.0 <= value < 1.0:
            raise ValueError(f"must be in [0, 1), got {value!r}")
        return value

    @model_validator(mode="after")
    def _intervals(self):
        check_outages(self.tracker_outages)
        return self

    @property
    def any(self) -> bool:
        """Whether any fault is configured."""
        return self.dropout > 0 or bool(self.tracker_outages)


class ErgodicConfig(_Table):
    """``[ergodic]``: the ergodic controller of both stages (paper Sec. III)."""

    basis: int = Field(default=10, ge=2, le=64)
    """Cosine basis functions per axis of the target's and the trajectory's coefficients
    (paper Eq. 2-3): ``basis ** dim`` coefficients; more resolve finer targets at a cost
    linear in their number."""


class ExploreConfig(_Table):
    """``[explore]``: stage 1 (measurement model construction)."""

    duration: float = Field(gt=0)
    """Simulated (or real) seconds of exploration."""
    learner: Literal[LEARNERS]
    """Measurement model learned from the readings: ``svm`` (the paper's), ``gp`` or
    ``kernel``."""
    uniform_weight: float | None = Field(default=None, ge=0, le=1)
    """Exploration floor: weight of the uniform density mixed with the normalized likelihood
    in the target, in [0, 1]; if absent 0.75 in 2-D and 3-D (``DEFAULT_UNIFORM_WEIGHT``),
    lowered by 10 per unit false-positive rate (to no less than 0.25) for planar overlap
    sensing (``NOISY_FLOOR``)."""
    refit_period: float = Field(default=1.0, gt=0)
    """Seconds between refits of the model."""
    grid: int | None = Field(default=None, ge=2)
    """Cells per axis of the frozen model's grid; if absent 64 in 2-D, 24 in 3-D
    (``DEFAULT_GRID``), 128 with collision sensing in 2-D (``COLLISION_DEFAULTS``)."""
    learner_options: dict[str, Any] = Field(default_factory=dict)
    """Parameters of the learner, their names and values checked when the file is loaded
    (the values by the estimator's ``check_params``); merged over the learner's defaults of
    the sensor mode in 2-D (``COLLISION_DEFAULTS``, ``OVERLAP_LEARNER_DEFAULTS``)."""

    @field_validator("learner_options")
    @classmethod
    def _known_options(cls, value: dict, info: ValidationInfo) -> dict:
        learner = info.data.get("learner")
        if learner is not None:
            _raise_option_problems("learner_options", learner_option_problems(learner, value),
                                   value)
        return value


def _parameter_descriptions(doc: str) -> dict[str, str]:
    """The entries of a numpydoc ``Parameters`` section, each description on one line."""
    lines = inspect.cleandoc(doc).splitlines()
    described: dict[str, str] = {}
    name = None
    for line in lines[lines.index("Parameters") + 2:]:
        if not line.strip():
            break
        if line[0].isspace():
            described[name] = f"{described[name]} {line.strip()}".strip()
        else:
            name = line.split(" : ")[0].strip()
            described[name] = ""
    return described


def _filter_table_schema(schema: dict) -> None:
    """Describe ``[localize.filter]`` in the JSON schema: the fields of ``FilterSettings``."""
    fields = TypeAdapter(FilterSettings).json_schema()["properties"]
    for name, description in _parameter_descriptions(FilterSettings.__doc__).items():
        fields[name]["description"] = description
    schema.update(properties=fields, additionalProperties=False)


DEFAULT_EID_GRID = {2: 48, 3: 24}
"""Default cells per axis of the stage-2 information density's grid, by dimension."""
DEFAULT_EID_PERIOD = {2: 0.5, 3: 1.0}
"""Default seconds between the stage-2 information density's updates, by dimension (in 3-D
one update costs tens of times a planar one; docs/design-notes.md)."""


class MoveSpec(_Table):
    """A ``[[localize.moves]]`` entry: the world moves to a new pose during stage 2 (2-D
    only)."""

    at: float
    """Seconds since the start of stage 2, in (0, duration), later than the previous move."""
    theta: list[float]
    """The new transform [t_x, t_y, phi], like ``localize.theta``: inside the prior box, and
    it keeps every object in W."""


def _check_pose_in_prior(name: str, theta, lower, upper) -> None:
    """``theta`` inside the prior box, the angle modulo 2 pi."""
    tx, ty, phi = theta
    # The angle is periodic: some phi + 2 pi k must fall in [lo_phi, hi_phi].
    phi_k = phi + 2.0 * math.pi * math.ceil((lower[2] - phi) / (2.0 * math.pi) - 1e-12)
    if not (lower[0] <= tx <= upper[0] and lower[1] <= ty <= upper[1]
            and phi_k <= upper[2] + 1e-12):
        raise ValueError(f"{name}: must lie inside the prior box {lower} - {upper} (the angle "
                         f"modulo 2 pi), got {theta}")


class LocalizeConfig(_Table):
    """``[localize]``: stage 2 (localization of the moved environment), in the domain's
    dimension: SE(2) motions of a planar domain, SE(3) motions of a spatial one."""

    duration: float = Field(gt=0)
    """Simulated (or real) seconds of localization."""
    theta: list[float]
    """True transform of the simulation, ``s_W = R (s_P - c_P) + t`` (``c_P`` the domain's
    centre): [t_x, t_y, phi] in 2-D; [t_x, t_y, t_z, r_x, r_y, r_z] in 3-D, ``r`` a rotation
    vector (axis times angle, ``R = exp([r]x)``); inside the prior, and it keeps every object
    in W."""
    search_lower: list[float]
    """Lower corner of the search space W ([x, y] or [x, y, z])."""
    search_upper: list[float]
    """Upper corner of W."""
    prior_lower: list[float]
    """Lower corner of the uniform prior box over theta: [t_x, t_y, phi] in 2-D; the
    translation box [t_x, t_y, t_z] in 3-D."""
    prior_upper: list[float]
    """Upper corner of the prior box."""
    prior_max_angle: float | None = Field(default=None, gt=0, le=math.pi)
    """3-D only: rotations within this geodesic angle (rad) of the identity; default uniform
    over SO(3)."""
    particles: int = Field(ge=2)
    """Particles of the filter."""
    x0: list[float]
    """Stage 2 start position in W, outside every moved object."""
    eid_period: float | None = Field(default=None, gt=0)
    """Seconds between recomputations of the expected information density; default 0.5 in
    2-D, 1.0 in 3-D."""
    eid_grid: int | None = Field(default=None, ge=2)
    """Cells per axis of the information density's grid over W; default 48 in 2-D, 24 in
    3-D."""
    eid_modes: bool = True
    """Make the information density the mixture of the belief's modes' own densities, each
    weighted by its probability (``expected_information_density`` with ``mode_window`` the
    filter's ``estimate_window``); false: the paper's expectation over the whole belief."""
    eid_disagreement: float = Field(default=0.0, ge=0, le=1)
    """Share of the information density given to the places where the belief's modes predict
    different readings (the information a reading carries about which mode holds,
    ``expected_information_density`` with ``disagreement``), in [0, 1]; a positive share
    needs ``eid_modes``.  Default 0: measured faster, not more often right
    (docs/design-notes.md)."""
    environment_inside: bool = True
    """Use the premise that W contains the whole environment as prior knowledge: poses that
    move the learned environment out of W have zero prior probability."""
    uniform_weight: float = Field(default=DEFAULT_LOCALIZE_UNIFORM_WEIGHT, ge=0, le=1)
    """Stage 2 exploration floor: weight of the uniform density mixed with the normalized
    information density, in [0, 1]; 0 is the paper's pure EID target."""
    moves: list[MoveSpec] = Field(default_factory=list)
    """The world moves during the run (``[[localize.moves]]``; a 2-D domain and a simulated
    backend only, a real world is moved by hand): at each entry's ``at`` the objects jump to
    its ``theta``; the errors are then measured against the newest pose.  Default none: the
    world stays at ``theta``."""
    filter: dict[str, Any] = Field(default_factory=dict, json_schema_extra=_filter_table_schema)
    """Particle filter settings: the fields of ``FilterSettings`` (unknown keys are refused
    when the file is loaded)."""

    @field_validator("filter")
    @classmethod
    def _filter_settings(cls, value: dict) -> dict:
        try:
            FilterSettings.from_mapping(value)
        except (TypeError, ValueError) as err:
            raise ValueError(str(err)) from None
        return value

    def poses(self) -> list[tuple[float, list[float]]]:
        """The true pose over time: ``(0, theta)``, then ``(at, theta)`` of every move."""
        return [(0.0, self.theta), *((m.at, m.theta) for m in self.moves)]

    @property
    def final_theta(self) -> list[float]:
        """The true pose at the end of the run: after the last move, else ``theta``."""
        return self.poses()[-1][1]

    def theta_at(self, t) -> np.ndarray:
        """The true pose at times ``t`` (s), shape ``t.shape + (q,)`` (``q`` the length of
        ``theta``); a move counts from its ``at`` on."""
        starts = np.array([at for at, _ in self.poses()])
        thetas = np.array([theta for _, theta in self.poses()], dtype=float)
        return thetas[np.searchsorted(starts, np.asarray(t, dtype=float), side="right") - 1]

    def filter_settings(self) -> FilterSettings:
        """The particle filter's settings of ``[localize.filter]`` (defaults elsewhere)."""
        return FilterSettings.from_mapping(self.filter)

    def for_dimension(self, dim: int) -> LocalizeConfig:
        """The section checked against a domain of dimension ``dim`` (2 or 3), with the
        dimension's defaults filled in; raises ``ValueError`` naming the field."""
        if dim == 2:
            self._check_planar()
        else:
            self._check_spatial()
        _check_length("x0", self.x0, dim)
        if not _inside(self.x0, self.search_lower, self.search_upper):
            raise ValueError(f"x0: must lie in the search space {self.search_lower} - "
                             f"{self.search_upper}, got {self.x0}")
        if self.eid_disagreement and not self.eid_modes:
            raise ValueError("eid_disagreement: needs eid_modes = true (the modes it compares), "
                             f"got {self.eid_disagreement}")
        defaults = {"eid_grid": DEFAULT_EID_GRID[dim], "eid_period": DEFAULT_EID_PERIOD[dim]}
        missing = {k: v for k, v in defaults.items() if getattr(self, k) is None}
        return self.model_copy(update=missing) if missing else self

    def _check_planar(self) -> None:
        _check_length("theta", self.theta, 3)
        _check_box("search_lower", "search_upper", self.search_lower, self.search_upper, 2)
        _check_box("prior_lower", "prior_upper", self.prior_lower, self.prior_upper, 3)
        if self.prior_max_angle is not None:
            raise ValueError("prior_max_angle: only for a 3-D domain (SE(3) motions)")
        _check_pose_in_prior("theta", self.theta, self.prior_lower, self.prior_upper)
        check_event_times("moves", [m.at for m in self.moves], self.duration, ".at")
        for i, move in enumerate(self.moves):
            _check_length(f"moves[{i}].theta", move.theta, 3)
            _check_pose_in_prior(f"moves[{i}].theta", move.theta, self.prior_lower,
                                 self.prior_upper)

    def _check_spatial(self) -> None:
        if self.moves:
            raise ValueError("moves: only for a 2-D domain (SE(2) motions), the domain is 3-D")
        _check_length("theta", self.theta, 6)
        _check_box("search_lower", "search_upper", self.search_lower, self.search_upper, 3)
        _check_box("prior_lower", "prior_upper", self.prior_lower, self.prior_upper, 3)
        angle = math.sqrt(sum(r * r for r in self.theta[3:]))
        top = math.pi if self.prior_max_angle is None else self.prior_max_angle
        if not _inside(self.theta[:3], self.prior_lower, self.prior_upper) or angle > top + 1e-12:
            raise ValueError(f"theta: its translation must lie inside the prior box "
                             f"{self.prior_lower} - {self.prior_upper} and its rotation angle "
                             f"be at most {top:g}, got {self.theta}")


class Scenario(_Table):
    """A validated scenario file (see the module docstring for the keys).

    Build the world objects with :meth:`environment`, :meth:`contact_sensor`,
    :meth:`moved_environment`, :meth:`dynamics` and :meth:`kinematic_robot`;
    the sections are the typed attributes ``domain``, ``objects``, ``robot``,
    ``sensor``, ``explore`` and ``localize`` (``None`` when absent).
    """

    name: str
    """Short name: letters, digits, ``-``, ``_`` and ``.``."""
    description: str = ""
    """One line shown by ``ergoloc scenarios``."""
    domain: DomainConfig
    """The model frame P explored in stage 1."""
    objects: list[ObjectSpec] = Field(min_length=1)
    """The objects, inside the domain, in the domain's dimension (at least one)."""
    robot: RobotConfig
    """The robot: dynamics, control step, input bound, start and backend."""
    sensor: SensorConfig
    """The binary contact sensor."""
    explore: ExploreConfig
    """Stage 1, measurement model construction."""
    localize: LocalizeConfig | None = None
    """Stage 2, localization of the moved environment (SE(2) in 2-D, SE(3) in 3-D; optional)."""
    faults: FaultsConfig = Field(default_factory=FaultsConfig)
    """Faults injected into the simulated backends (optional; none by default)."""
    ergodic: ErgodicConfig = Field(default_factory=ErgodicConfig)
    """The ergodic controller (optional; the defaults are those of the paper's figures)."""

    _source: str = PrivateAttr(default="<scenario>")

    @field_validator("name")
    @classmethod
    def _slug(cls, value: str) -> str:
        if not _NAME.match(value):
            raise ValueError(f"must be non-empty and contain only letters, digits, '-', '_' and "
                             f"'.', got {value!r}")
        return value

    @field_validator("localize")
    @classmethod
    def _localize_dimension(cls, value: LocalizeConfig | None,
                            info: ValidationInfo) -> LocalizeConfig | None:
        domain = info.data.get("domain")
        if value is None:
            return None
        return value.for_dimension(2 if domain is None else domain.dim)

    @field_validator("explore")
    @classmethod
    def _dimension_defaults(cls, value: ExploreConfig, info: ValidationInfo) -> ExploreConfig:
        domain = info.data.get("domain")
        if domain is None:
            return value
        sensor = info.data.get("sensor")
        collision = sensor is not None and _collision_2d(sensor.mode, domain.dim)
        update = {}
        if value.uniform_weight is None:
            mode, fp = ("overlap", 0.0) if sensor is None else (sensor.mode, sensor.false_positive)
            update["uniform_weight"] = default_uniform_weight(domain.dim, mode, fp)
        if value.grid is None:
            update["grid"] = COLLISION_DEFAULTS["grid"] if collision else DEFAULT_GRID[domain.dim]
        if sensor is not None:
            defaults = _learner_defaults(value.learner, sensor.mode, domain.dim)
            update["learner_options"] = {**defaults, **value.learner_options}
            options = update["learner_options"]
            problems = learner_value_problems(value.learner, domain.lower, domain.upper, options)
            _raise_option_problems("explore", [(("learner_options", *loc), message)
                                               for loc, message in problems],
                                   {"learner_options": options})
        return value.model_copy(update=update)

    def learner_defaults(self, learner: str) -> dict:
        """The options a learner gets when the file sets none: in 2-D those of the sensor
        mode (:data:`COLLISION_DEFAULTS`, :data:`OVERLAP_LEARNER_DEFAULTS`), in 3-D none."""
        return _learner_defaults(learner, self.sensor.mode, self.dim)

    @model_validator(mode="after")
    def _consistent(self):
        dim, lower, upper = self.domain.dim, self.domain.lower, self.domain.upper
        shapes = [spec.build() for spec in self.objects]
        for i, s in enumerate(shapes):
            if s.dim != dim:
                raise ValueError(f"objects[{i}].shape: {s.kind!r} is a {s.dim}-D shape but the "
                                 f"domain is {dim}-D")
            lo, hi = s.bounds()
            if not _box_inside(lo, hi, lower, upper):
                raise ValueError(f"objects[{i}]: must lie inside the domain {lower} - {upper}, "
                                 f"its bounding box is {_fmt(lo)} - {_fmt(hi)}")
        env = Environment(shapes, dim=dim)
        _check_start("robot.x0", self.robot.x0, lower, upper, env, "the domain")
        if self.robot.dynamics == "unicycle" and dim != 2:
            raise ValueError(f"robot.dynamics: 'unicycle' is planar, the domain is {dim}-D")
        self._check_input_bound()
        if self.sensor.mode == "collision" and self.robot.backend == "kinematic":
            raise ValueError("sensor.mode: 'collision' readings need a physics or hardware "
                             "backend (robot.backend = 'mujoco', 'sphero' or 'ros'), got "
                             "robot.backend = 'kinematic'")
        if self.localize is not None:
            self._check_localize(env)
        self._check_faults()
        return self

    def _check_faults(self) -> None:
        backend = self.robot.backend
        if self.faults.any and backend not in SIMULATED_BACKENDS:
            raise ValueError(f"faults: injected faults are for the simulated backends "
                             f"({', '.join(SIMULATED_BACKENDS)}), got robot.backend = "
                             f"{backend!r}")
        if self.faults.tracker_outages and backend != "mujoco":
            raise ValueError(f"faults.tracker_outages: needs the physics backend's tracker "
                             f"(robot.backend = 'mujoco'), got robot.backend = {backend!r}")

    def _check_input_bound(self) -> None:
        u_max = self.robot.u_max
        values = u_max if isinstance(u_max, list) else [u_max]
        check_positive_array("robot.u_max", values, (len(values) or 1,))
        if isinstance(u_max, list) and self.robot.backend != "kinematic":
            raise ValueError(f"robot.u_max: the {self.robot.backend} backend takes one number, "
                             f"got {u_max}")
        try:
            self.dynamics()
        except ValueError as err:
            raise ValueError(f"robot.{err}") from None

    def _check_localize(self, env: Environment) -> None:
        loc = self.localize
        for name, theta in (("localize.theta", loc.theta),
                            *((f"localize.moves[{i}].theta", m.theta)
                              for i, m in enumerate(loc.moves))):
            moved = MovedEnvironment(env, theta, self.domain.centre)
            for i in range(len(moved)):
                lo, hi = moved.shape_bounds(i)
                if not _box_inside(lo, hi, loc.search_lower, loc.search_upper):
                    raise ValueError(f"{name}: moves objects[{i}] out of the search space "
                                     f"{loc.search_lower} - {loc.search_upper} (moved bounding "
                                     f"box {_fmt(lo)} - {_fmt(hi)})")
        _check_start("localize.x0", loc.x0, loc.search_lower, loc.search_upper,
                     MovedEnvironment(env, loc.theta, self.domain.centre), "the search space")
        backend = self.robot.backend
        if loc.moves and backend not in SIMULATED_BACKENDS:
            raise ValueError(f"localize.moves: the world can be moved only in simulation "
                             f"(robot.backend = {' or '.join(map(repr, SIMULATED_BACKENDS))}), "
                             f"got robot.backend = {backend!r}")

    # --- access -------------------------------------------------------------------------------
    @property
    def source(self) -> str:
        """Where the scenario was read from (the file path as given)."""
        return self._source

    @property
    def dim(self) -> int:
        """Dimension of the domain (2 or 3)."""
        return self.domain.dim

    def shapes(self) -> list[Shape]:
        """The objects as world shapes, in file order."""
        return [spec.build() for spec in self.objects]

    def environment(self) -> Environment:
        """The objects in the model frame P."""
        return Environment(self.shapes(), dim=self.dim)

    def contact_sensor(self) -> ContactSensor:
        """The contact sensor of ``[sensor]``."""
        return self.sensor.build()

    def moved_environment(self, theta=None) -> MovedEnvironment:
        """The environment moved by ``theta`` (default the true ``localize.theta``; queried
        in W)."""
        loc = self.require_localize()
        return MovedEnvironment(self.environment(), loc.theta if theta is None else theta,
                                self.domain.centre)

    def world_moves(self) -> list[tuple[float, MovedEnvironment]]:
        """``(at, environment moved to that move's pose)`` of every ``[[localize.moves]]``."""
        return [(m.at, self.moved_environment(m.theta)) for m in self.require_localize().moves]

    def dynamics(self) -> ControlAffine:
        """The robot model of ``[robot]`` in the domain's dimension."""
        return make_dynamics(self.robot.dynamics, self.dim, self.robot.u_max)

    def kinematic_robot(self, stage: str = "explore",
                        rng: np.random.Generator | None = None) -> KinematicRobot:
        """A kinematic simulated robot for a stage.

        Parameters
        ----------
        stage : {"explore", "localize"}
            ``"explore"``: the environment in P, walls at the domain, start
            ``robot.x0``.  ``"localize"``: the moved environment, walls at W,
            start ``localize.x0``.
        rng : numpy.random.Generator, optional
            Sensor-noise generator.
        """
        environment, lower, upper, x0 = self.stage_world(stage)
        moves = self.world_moves() if stage == "localize" else []
        return KinematicRobot(self.dynamics(), environment, self.contact_sensor(), lower, upper,
                              x0, rng=rng, moves=moves)

    def stage_world(self, stage: str) -> tuple[Environment | MovedEnvironment, list[float],
                                               list[float], list[float]]:
        """Where a stage runs: ``(environment, lower, upper, x0)``.

        Parameters
        ----------
        stage : {"explore", "localize"}
            ``"explore"``: the environment in P, the domain and ``robot.x0``.
            ``"localize"``: the moved environment, the search space W and
            ``localize.x0``.

        Raises
        ------
        ScenarioError
            For ``"localize"`` when the scenario has no ``[localize]`` section.
        """
        check_choice("stage", stage, ("explore", "localize"))
        if stage == "explore":
            return self.environment(), self.domain.lower, self.domain.upper, self.robot.x0
        loc = self.require_localize()
        return self.moved_environment(), loc.search_lower, loc.search_upper, loc.x0

    def with_overrides(self, *, explore_duration: float | None = None,
                       localize_duration: float | None = None, particles: int | None = None,
                       learner: str | None = None) -> Scenario:
        """A copy with some run settings replaced; ``None`` keeps the scenario's value.

        The one place where the command line's and the callers' overrides
        meet the scenario: the stages then read every setting from it.

        Parameters
        ----------
        explore_duration : float, optional
            ``explore.duration`` (s, > 0).
        localize_duration : float, optional
            ``localize.duration`` (s, > 0).
        particles : int, optional
            ``localize.particles`` (>= 2).
        learner : {"svm", "gp", "kernel"}, optional
            ``explore.learner``.

        Raises
        ------
        ValueError
            Naming the field of a bad value (``duration``, also when it
            ends before the last of ``localize.moves``, ``particles``,
            ``learner``); a :class:`ScenarioError` for a localization
            setting of a scenario without ``[localize]``.
        """
        explore, localize = {}, {}
        if explore_duration is not None:
            explore["duration"] = check_positive("duration", explore_duration)
        if learner is not None and learner != self.explore.learner:
            explore["learner"] = str(check_choice("learner", learner, LEARNERS))
            explore["learner_options"] = self.learner_defaults(explore["learner"])
        if localize_duration is not None:
            localize["duration"] = check_positive("duration", localize_duration)
            moves = self.require_localize().moves
            if moves and localize["duration"] <= moves[-1].at:
                raise ValueError(f"duration: must be > {moves[-1].at:g} s, the time of the "
                                 f"last of localize.moves, got {localize_duration}")
        if particles is not None:
            localize["particles"] = check_integer("particles", particles, 2)
        update = {}
        if explore:
            update["explore"] = self.explore.model_copy(update=explore)
        if localize:
            update["localize"] = self.require_localize().model_copy(update=localize)
        return self.model_copy(update=update) if update else self

    def require_localize(self) -> LocalizeConfig:
        """The ``[localize]`` section.

        Raises
        ------
        ScenarioError
            ``"<source>: localize: the scenario has no [localize] section"``.
        """
        if self.localize is None:
            raise ScenarioError(f"{self.source}: localize: the scenario has no [localize] "
                                "section")
        return self.localize


def _check_start(name: str, x0, lower, upper, env, where: str) -> None:
    check_array(name, x0, (len(lower),))
    if not _inside(x0, lower, upper):
        raise ValueError(f"{name}: must lie in {where} {lower} - {upper}, got {x0}")
    hit = int(env.object_index(np.asarray([x0], dtype=float))[0])
    if hit >= 0:
        raise ValueError(f"{name}: must not start inside objects[{hit}], got {x0}")


def scenario_json_schema() -> dict:
    """The JSON schema of a scenario file, for editors that check a TOML file against one.

    Every key has its description, type, bounds and default; ``[localize.filter]``
    lists the fields of ``FilterSettings``.  Checks that involve several keys (an
    object outside the domain, the options of a backend) are made only by
    :func:`load_scenario`.
    """
    schema = Scenario.model_json_schema()
    schema.update(title="ergoloc scenario",
                  description="One ergoloc experiment (TOML): the domain and its objects, "
                              "the robot and its sensor, stage 1 and, optionally, stage 2.")
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema}


# --- loading and error messages ---------------------------------------------------------------
def load_scenario(ref) -> Scenario:
    """Read and validate a scenario: a bundled one by name, or a TOML file.

    Parameters
    ----------
    ref : str or pathlib.Path
        A bundled scenario name (e.g. ``"paper-2d"``) or the path of a TOML
        file (see :func:`~ergoloc.experiments.bundled.resolve_scenario`).

    Raises
    ------
    ValueError
        ``scenario: ...`` for a name that is not bundled.
    ScenarioError
        ``"<ref>: <field>: <problem>"`` for a missing or unreadable file, a
        TOML syntax error or invalid content (one line per problem).
    """
    source = str(ref)
    try:
        with resolve_scenario(ref).open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ScenarioError(f"{source}: file not found") from None
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{source}: TOML syntax error: {_one_line(str(err))}") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{source}: not a UTF-8 text file") from None
    except OSError as err:
        raise ScenarioError(f"{source}: cannot read the file: {err.strerror}") from None
    return scenario_from_dict(data, source)


def scenario_from_dict(data: dict, source: str = "<scenario>") -> Scenario:
    """Validate an already parsed scenario table.

    Raises
    ------
    ScenarioError
        Every problem found, one line each, starting with ``source``.
    """
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise ScenarioError([f"{source}: {_describe(e)}" for e in err.errors()]) from None
    scenario._source = source
    return scenario


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _format_loc(loc: tuple) -> str:
    out = ""
    for i, item in enumerate(loc):
        if isinstance(item, int):
            out += f"[{item}]"
        elif i > 0 and isinstance(loc[i - 1], int) and item in SHAPES:
            continue  # discriminator tag pydantic inserts after objects[i]
        else:
            out += f".{item}" if out else str(item)
    return out


def _describe(error: dict) -> str:
    """``"<field path>: <problem>"`` for one pydantic error."""
    path = _format_loc(tuple(error["loc"]))
    kind = error["type"]
    ctx = error.get("ctx") or {}
    got = error.get("input")
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        path += ".shape"
        message = ("missing required key" if kind == "union_tag_not_found" else
                   f"unknown shape {ctx.get('tag')!r}, must be one of {', '.join(SHAPES)}")
    elif kind in ("value_error", "assertion_error"):
        message = _one_line(str(ctx.get("error", error["msg"])))
        match = _MESSAGE_FIELD.match(message)
        if match:
            path = f"{path}.{match.group(1)}" if path else match.group(1)
            message = match.group(2)
    else:
        message = _simple_message(kind, ctx, got, error["msg"])
    return f"{path}: {message}" if path else message


def _simple_message(kind: str, ctx: dict, got, fallback: str) -> str:
    bounds = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="),
              "less_than": ("lt", "<"), "less_than_equal": ("le", "<=")}
    if kind in bounds:
        key, op = bounds[kind]
        bound = ctx[key]
        return f"must be {op} {bound:g}, got {got!r}"
    messages = {
        "missing": "missing required key",
        "extra_forbidden": "unknown key",
        "float_type": f"must be a number, got {got!r}",
        "finite_number": f"must be finite, got {got!r}",
        "int_type": f"must be an integer, got {got!r}",
        "string_type": f"must be a string, got {got!r}",
        "list_type": f"must be a list, got {got!r}",
        "dict_type": f"must be a table, got {got!r}",
        "model_type": f"must be a table, got {got!r}",
        "literal_error": f"must be one of {ctx.get('expected')}, got {got!r}",
        "too_short": f"must have at least {ctx.get('min_length')} entries, got "
                     f"{ctx.get('actual_length')}",
    }
    return messages.get(kind, _one_line(fallback))
