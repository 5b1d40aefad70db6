"""MJCF scene of a Sphero on a floor among static 2-D objects (paper Sec. VIII).

Every 2-D object becomes static prisms of height ``object_height`` standing
on the floor plane ``z = 0``:

- a rectangle becomes a ``box`` geom and a circle a ``cylinder`` geom
  (exact);
- any other convex polygon becomes a convex prism ``mesh``;
- a non-convex polygon is cut into convex parts
  (:func:`~ergoloc.world.physics.polygons.convex_decomposition`), one geom
  each, because MuJoCo collides meshes through their convex hulls.

Objects are given either as ``(n, 2)`` vertex arrays or as shapes with an
``outline(n) -> (n, 2)`` method (``ergoloc.world.shapes``); a shape whose
outline points all lie on one circle is taken as that circle, any other
shape as the polygon of its outline with ``n_outline`` points.

With ``movable`` the objects' prisms hang from one mocap body
(:data:`OBJECTS_BODY`) at the origin instead of the world body, so that
setting that body's pose moves every object rigidly during a run (a world
that moves); its bounding volumes stay those of the body's own frame.

Arena walls (boxes ``wall_thickness`` thick) have their inner faces at the
domain bounds.  The robot is a sphere of a Sphero SPRK's size and mass
(diameter 73 mm, 185 g) on a free joint, with an accelerometer site at its
centre.

Units: the domain's length unit is mapped to ``length_scale`` metres
(``x_world = length_scale * x_domain``); physics runs in SI units.  With the
default ``length_scale = 1`` the domain ``[0, 1]^2`` is a 1 m x 1 m arena,
close to the paper's 1.2 m x 1 m one.

Contact parameters: the floor's friction (0.8) governs rolling; objects and
walls have low friction (0.2) and a soft, under-damped contact
(``solref = (0.01, 0.3)``) so that the robot bumps and rebounds instead of
sticking.  Their geoms have a higher ``priority`` than the robot's, so these
parameters apply to a robot-obstacle contact as they are, not mixed with the
robot's (the same scene loads in MuJoCo 3.1 to 4.2; 4.1 no longer accepts
the ``solmix`` weights an earlier scene used for this).

Recommended import::

    from ergoloc.world.physics.scene import Scene, SpheroBody, build_scene
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ergoloc.validation import (
    check_array,
    check_box,
    check_integer,
    check_non_negative,
    check_positive,
)
from ergoloc.world.physics.polygons import (
    circle_params,
    convex_decomposition,
    is_convex,
    normalize_polygon,
    polygon_signed_distance,
    rectangle_params,
)

ROBOT_GEOM = "robot"
ROBOT_BODY = "robot"
OBJECTS_BODY = "objects"
IMU_SITE = "imu"
IMU_SENSOR = "imu_accel"


@dataclass(frozen=True)
class SpheroBody:
    """Physical parameters of the robot and its contacts (SI units).

    Attributes
    ----------
    radius : float
        Shell radius (m); a SPRK is 73 mm across.
    mass : float
        Mass (kg); a SPRK weighs about 185 g.
    floor_friction : float
        Sliding friction of the floor.
    obstacle_friction : float
        Sliding friction of objects and walls.
    bump_timeconst, bump_dampratio : float
        MuJoCo ``solref`` of object and wall contacts; a damping ratio below
        one lets the robot rebound.
    """

    radius: float = 0.0365
    mass: float = 0.185
    floor_friction: float = 0.8
    obstacle_friction: float = 0.2
    bump_timeconst: float = 0.01
    bump_dampratio: float = 0.3

    def __post_init__(self):
        for name in ("radius", "mass", "floor_friction", "bump_timeconst", "bump_dampratio"):
            check_positive(f"body.{name}", getattr(self, name))
        check_non_negative("body.obstacle_friction", self.obstacle_friction)


@dataclass(frozen=True)
class Piece:
    """One static geom of an object, in domain units.

    Attributes
    ----------
    kind : {"box", "cylinder", "mesh"}
    centre : ndarray, shape (2,)
    half_size : ndarray, shape (2,)
        Box half-sizes; ``(r, r)`` for a cylinder; unused for meshes.
    angle : float
        Box rotation about z (rad).
    vertices : ndarray, shape (m, 2)
        Convex counter-clockwise outline of the piece (all kinds).
    """

    kind: str
    centre: np.ndarray
    half_size: np.ndarray
    angle: float
    vertices: np.ndarray


def object_outline(obj, n_outline: int = 64) -> tuple[np.ndarray, tuple | None]:
    """Outline polygon of an object and, when it is a circle, its centre and radius.

    Parameters
    ----------
    obj : shape with ``outline(n)`` or array_like, shape (n, 2)
    n_outline : int
        Number of outline points asked from a shape.

    Returns
    -------
    polygon : ndarray, shape (m, 2)
        Normalized counter-clockwise vertices.
    circle : (centre (2,), radius) or None
    """
    if hasattr(obj, "outline"):
        pts = np.asarray(obj.outline(n_outline), dtype=float)
        if pts.ndim == 2 and pts.shape[1] == 2 and len(pts) > 1 and np.allclose(pts[0], pts[-1]):
            pts = pts[:-1]
        circle = circle_params(pts)
    else:
        pts = np.asarray(obj, dtype=float)
        circle = None
    return normalize_polygon(pts, name="objects"), circle


def object_pieces(obj, n_outline: int = 64) -> list[Piece]:
    """Static geoms of one object (see the module docstring).

    Parameters
    ----------
    obj : shape with ``outline(n)`` or array_like, shape (n, 2)
    n_outline : int

    Returns
    -------
    list of Piece
    """
    poly, circle = object_outline(obj, n_outline)
    if circle is not None:
        centre, r = circle
        return [Piece("cylinder", centre, np.array([r, r]), 0.0, poly)]
    pieces = []
    for part in [poly] if is_convex(poly) else convex_decomposition(poly):
        rect = rectangle_params(part)
        if rect is not None:
            pieces.append(Piece("box", rect[0], rect[1], rect[2], part))
        else:
            pieces.append(Piece("mesh", part.mean(axis=0), np.zeros(2), 0.0, part))
    return pieces


@dataclass(frozen=True)
class Scene:
    """A compiled-ready MJCF scene and the bookkeeping to read it.

    Attributes
    ----------
    xml : str
        MJCF text.
    polygons : tuple of ndarray, each shape (m_i, 2)
        Object outlines in domain units (for ground-truth distances).
    geom_object : dict
        Geom name -> object index (``-2`` for arena walls).
    lower, upper : ndarray, shape (2,)
        Domain bounds (domain units).
    length_scale : float
        Metres per domain unit.
    body : SpheroBody
    """

    xml: str
    polygons: tuple
    geom_object: dict
    lower: np.ndarray
    upper: np.ndarray
    length_scale: float
    body: SpheroBody

    def clearance(self, points) -> np.ndarray:
        """Distance (domain units) from points to the nearest object, shape (N,).

        Negative inside an object; ``inf`` when there are no objects.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if not self.polygons:
            return np.full(len(pts), np.inf)
        return np.min([polygon_signed_distance(p, pts) for p in self.polygons], axis=0)


CAMERA = "top"
CAMERA_FOVY = 45.0
_CAMERA_MARGIN = 1.08


def camera_height(half, aspect: float, fovy_deg: float = CAMERA_FOVY) -> float:
    """Height (m) at which a down-looking camera sees the arena half-extents.

    Parameters
    ----------
    half : array_like, shape (2,)
        Half-extents of the arena (m).
    aspect : float
        Image width over height.
    fovy_deg : float
        Vertical field of view (degrees).
    """
    tan_half = math.tan(math.radians(fovy_deg) / 2.0)
    return _CAMERA_MARGIN * max(float(half[1]), float(half[0]) / aspect) / tan_half


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _piece_xml(piece: Piece, name: str, scale: float, height: float, attrs: str) -> tuple[str, str]:
    """(asset xml, geom xml) of one piece in metres."""
    z = 0.5 * height
    c = piece.centre * scale
    if piece.kind == "box":
        hx, hy = piece.half_size * scale
        geom = (
            f'<geom name="{name}" type="box" pos="{_fmt([c[0], c[1], z])}" '
            f'size="{_fmt([hx, hy, z])}" euler="0 0 {piece.angle:.12g}" {attrs}/>'
        )
        return "", geom
    if piece.kind == "cylinder":
        r = piece.half_size[0] * scale
        geom = (
            f'<geom name="{name}" type="cylinder" pos="{_fmt([c[0], c[1], z])}" '
            f'size="{_fmt([r, z])}" {attrs}/>'
        )
        return "", geom
    v = piece.vertices * scale - c
    m = len(v)
    verts = np.concatenate([np.c_[v, np.zeros(m)], np.c_[v, np.full(m, height)]])
    asset = f'<mesh name="{name}" vertex="{_fmt(verts)}"/>'
    geom = f'<geom name="{name}" type="mesh" mesh="{name}" pos="{_fmt([c[0], c[1], 0])}" {attrs}/>'
    return asset, geom


def build_scene(
    objects,
    lower,
    upper,
    x0,
    *,
    dt_physics: float = 0.002,
    length_scale: float = 1.0,
    body: SpheroBody | None = None,
    walls: bool = True,
    object_height: float = 0.1,
    wall_height: float = 0.1,
    wall_thickness: float = 0.05,
    n_outline: int = 64,
    render_size: tuple[int, int] = (640, 480),
    movable: bool = False,
) -> Scene:
    """Build the MJCF scene of the robot at ``x0`` among ``objects``.

    Parameters
    ----------
    objects : sequence
        Shapes with ``outline(n)`` or ``(n, 2)`` polygons, domain units.
    lower, upper : array_like, shape (2,)
        Domain bounds (domain units), ``lower < upper``.
    x0 : array_like, shape (2,)
        Start position of the robot centre (domain units); it must be at
        least one robot radius away from every object and wall.
    dt_physics : float
        Physics time step (s).
    length_scale : float
        Metres per domain unit.
    body : SpheroBody, optional
    walls : bool
        Put walls at the domain bounds.
    object_height, wall_height, wall_thickness : float
        Prism dimensions (m).
    n_outline : int
        Outline points asked from shapes.
    render_size : (width, height)
        Largest offscreen image size (pixels) the scene can be rendered at;
        its aspect ratio sets the height of the ``top`` camera.
    movable : bool
        Put the objects on the mocap body :data:`OBJECTS_BODY` (see the
        module docstring).

    Returns
    -------
    Scene
    """
    body = body or SpheroBody()
    lo, hi = check_box(lower, upper, names="lower, upper", dim=2)
    for name, value in (
        ("dt_physics", dt_physics),
        ("length_scale", length_scale),
        ("object_height", object_height),
        ("wall_height", wall_height),
        ("wall_thickness", wall_thickness),
    ):
        check_positive(name, value)
    check_integer("n_outline", n_outline, 3)
    start = check_array("x0", x0, (2,))
    radius = body.radius / length_scale
    margin = np.min(np.r_[start - lo, hi - start])
    if margin < radius:
        raise ValueError(f"x0: must be at least the robot radius {radius:.4g} inside the domain")

    pieces = [object_pieces(obj, int(n_outline)) for obj in objects]
    polygons = tuple(object_outline(obj, int(n_outline))[0] for obj in objects)
    scene = Scene("", polygons, {}, lo, hi, float(length_scale), body)
    if polygons and float(scene.clearance(start[None])[0]) < radius:
        raise ValueError(f"x0: must be at least the robot radius {radius:.4g} away from objects")

    s = float(length_scale)
    obstacle = (
        f'friction="{body.obstacle_friction:.6g} 0.005 0.0001" '
        f'solref="{body.bump_timeconst:.6g} {body.bump_dampratio:.6g}" priority="1" '
        'material="object"'
    )
    assets, geoms, geom_object = _object_geoms(pieces, s, object_height, obstacle)
    if movable:
        geoms = [f'<body name="{OBJECTS_BODY}" mocap="true">{"".join(geoms)}</body>']
    if walls:
        wall_attrs = obstacle.replace('material="object"', 'material="wall"')
        for k, geom in enumerate(_wall_geoms(lo * s, hi * s, wall_thickness, wall_height,
                                              wall_attrs)):
            geoms.append(geom)
            geom_object[f"wall{k}"] = -2
    xml = _scene_xml(lo, hi, s, start, body, dt_physics, render_size, assets, geoms)
    return Scene(xml, polygons, geom_object, lo, hi, s, body)


def _object_geoms(pieces, scale: float, height: float,
                  attrs: str) -> tuple[list[str], list[str], dict[str, int]]:
    """Assets, geoms and the geom-to-object map of the objects' convex pieces."""
    assets, geoms, geom_object = [], [], {}
    for i, obj_pieces in enumerate(pieces):
        for j, piece in enumerate(obj_pieces):
            name = f"object{i}_{j}"
            asset, geom = _piece_xml(piece, name, scale, height, attrs)
            assets.append(asset)
            geoms.append(geom)
            geom_object[name] = i
    return assets, geoms, geom_object


def _wall_geoms(blo, bhi, thickness: float, height: float, attrs: str) -> list[str]:
    """The four wall boxes ``wall0`` to ``wall3`` around the box ``[blo, bhi]`` (metres)."""
    t = thickness
    cx, cy = 0.5 * (blo + bhi)
    hx, hy = 0.5 * (bhi - blo)
    zw = 0.5 * height
    boxes = [
        ([blo[0] - 0.5 * t, cy, zw], [0.5 * t, hy + t, zw]),
        ([bhi[0] + 0.5 * t, cy, zw], [0.5 * t, hy + t, zw]),
        ([cx, blo[1] - 0.5 * t, zw], [hx + t, 0.5 * t, zw]),
        ([cx, bhi[1] + 0.5 * t, zw], [hx + t, 0.5 * t, zw]),
    ]
    return [f'<geom name="wall{k}" type="box" pos="{_fmt(pos)}" size="{_fmt(size)}" '
            f"{attrs}/>" for k, (pos, size) in enumerate(boxes)]


def _scene_xml(lo, hi, s: float, start, body: SpheroBody, dt_physics: float, render_size,
               assets: list[str], geoms: list[str]) -> str:
    """The MJCF document: floor, camera, light, the given geoms (metres) and the robot at
    ``start``, with the domain ``[lo, hi]`` and ``start`` in domain units of ``s`` metres."""
    centre = 0.5 * (lo + hi) * s
    half = 0.5 * (hi - lo) * s
    floor_size = _fmt([half[0] + 1.0, half[1] + 1.0, 0.05])
    r = body.radius
    w, h = (int(v) for v in render_size)
    cam_h = camera_height(half, w / h)
    return f"""<mujoco model="sphero_arena">
  <compiler angle="radian"/>
  <option timestep="{dt_physics:.9g}" integrator="implicitfast"/>
  <visual>
    <global offwidth="{w}" offheight="{h}"/>
    <headlight ambient=".25 .25 .25" diffuse=".35 .35 .35"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".82 .82 .80" rgb2=".74 .74 .72"
      width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="object" rgba=".25 .40 .80 1"/>
    <material name="wall" rgba=".45 .45 .45 1"/>
    <material name="robot" rgba=".15 .75 .30 1"/>
    {"".join(assets)}
  </asset>
  <worldbody>
    <light pos="{_fmt([centre[0], centre[1], 3.0])}" dir="0 0 -1" directional="true"
      diffuse=".5 .5 .5"/>
    <camera name="{CAMERA}" pos="{_fmt([centre[0], centre[1], cam_h])}" xyaxes="1 0 0 0 1 0"
      fovy="{CAMERA_FOVY}"/>
    <geom name="floor" type="plane" pos="{_fmt([centre[0], centre[1], 0])}" size="{floor_size}"
      friction="{body.floor_friction:.6g} 0.005 0.0001" material="floor"/>
    {"".join(geoms)}
    <body name="{ROBOT_BODY}" pos="{_fmt([start[0] * s, start[1] * s, r])}">
      <freejoint name="{ROBOT_BODY}"/>
      <geom name="{ROBOT_GEOM}" type="sphere" size="{r:.9g}" mass="{body.mass:.9g}"
        friction="0.2 0.005 0.0001" material="robot"/>
      <site name="{IMU_SITE}" size="{0.2 * r:.9g}"/>
    </body>
  </worldbody>
  <sensor><accelerometer name="{IMU_SENSOR}" site="{IMU_SITE}"/></sensor>
</mujoco>
"""
