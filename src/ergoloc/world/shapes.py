"""Solid objects of the environment sigma (paper Sec. III, VII-A).

The environment is a finite set of solid objects in the search space
(``R^2`` or ``R^3``).  A contact sensor reads 1 while its sensing point lies
in an object, so every shape answers three queries on a batch of points
``(N, v)``:

- ``contains`` -- closed-set membership (boundary points count as inside,
  up to rounding for the polygon);
- ``signed_distance`` -- Euclidean distance to the boundary, negative inside;
- ``bounds`` -- the tight axis-aligned bounding box ``(lo, hi)``.

Shapes (``angle`` in radians, counter-clockwise, about the centre):

====================  ===================================================
``Circle``            ``|p - c| <= r``
``Ellipse``           ``(q_x / a)^2 + (q_y / b)^2 <= 1``, ``q = R(-angle)(p - c)``
``Rectangle``         ``|q_i| <= size_i / 2`` (``size`` = full side lengths)
``Polygon``           simple polygon (convex or not), even-odd rule
``Sphere``            ``|p - c| <= r``
``Ellipsoid``         ``sum_i (q_i / r_i)^2 <= 1``, axis-aligned
``Box``               ``|q_i| <= size_i / 2``, axis-aligned
``Torus``             ``(sqrt(q_x^2 + q_y^2) - R)^2 + q_z^2 <= r^2``, axis along z
====================  ===================================================

Signed distances are exact.  For the ellipse and ellipsoid the closest
boundary point ``x`` of a point ``y`` (in axis coordinates, first orthant)
is ``x_i = r_i^2 y_i / (t + r_i^2)``, where ``t`` is the largest root of

    F(t) = sum_i (r_i y_i / (t + r_i^2))^2 - 1,

which is bracketed by bisection and polished by monotone Newton steps to
machine precision (after D. Eberly, "Distance from a point to an ellipse,
an ellipsoid, or a hyperellipsoid"); the sign comes from the exact
quadratic-form test.

Planar shapes also give ``outline(n)``, a counter-clockwise closed polygon
(first vertex not repeated) for drawing and for extruding physics prisms;
corners of rectangles and polygons are always among its vertices.  They can
be moved rigidly into the search space with ``transformed(theta, centre)``
(``s_W = R(phi)(s_P - c_P) + t``, see :mod:`ergoloc.world.transform`).

Recommended import::

    from ergoloc.world.shapes import Circle, Ellipse, Polygon, Rectangle, Shape
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import (
    check_array,
    check_integer,
    check_number,
    check_positive,
    check_positive_array,
)
from ergoloc.world.transform import apply

_BISECTION_STEPS = 200
_NEWTON_RATIO = 1.1
_NEWTON_STEPS = 6
_FLUSH = 1e-100
_CHUNK = 4096


# --- input checks -----------------------------------------------------------------------------
def as_points(points, dim: int) -> np.ndarray:
    """Validate a batch of points and return it as a float array of shape ``(N, dim)``."""
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValueError(f"points: must have shape (N, {dim}), got {arr.shape}")
    return arr


def _rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def _to_frame(points: np.ndarray, center: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Coordinates ``R^T (p - c)`` of points ``(N, 2)`` in a rotated frame."""
    dx, dy = points[:, 0] - center[0], points[:, 1] - center[1]
    return np.stack([rot[0, 0] * dx + rot[1, 0] * dy, rot[0, 1] * dx + rot[1, 1] * dy], axis=1)


# --- shared geometry --------------------------------------------------------------------------
def _box_excess(q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Per-axis excess ``|q_i| - half_i`` of local points over a centred box, ``(N, v)``."""
    return np.abs(q) - half


def _box_signed_distance(excess: np.ndarray) -> np.ndarray:
    """Exact signed distance to a centred box from the per-axis excess."""
    outside = np.linalg.norm(np.maximum(excess, 0.0), axis=1)
    inside = np.minimum(excess.max(axis=1), 0.0)
    return outside + inside


def _ellipsoid_inside(q: np.ndarray, radii: np.ndarray) -> np.ndarray:
    return np.sum((q / radii) ** 2, axis=1) <= 1.0


def ellipsoid_boundary_distance(q: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Distance from points to the boundary of an axis-aligned centred ellipsoid.

    Works in any dimension (an ellipse is the 2-D case).  With ``y = |q|``,
    ``d_i = r_i^2 - r_min^2`` and ``s = t + r_min^2 > 0``, the closest
    boundary point is ``x_i = r_i^2 y_i / (d_i + s)`` where ``s`` is the root
    of ``F(s) = sum_i (r_i y_i / (d_i + s))^2 - 1`` (decreasing in ``s``).
    The bracket is ``[max(0, max_i (r_i y_i - d_i)), r_max |y| + r_min^2]``
    (see :func:`_solve_root`).  When every shortest-axis coordinate is zero
    and ``F(0) <= 0`` the closest point leaves the hyperplane of the other
    axes: ``s = 0`` and the shortest-axis coordinate of ``x`` follows from
    ``sum (x_i / r_i)^2 = 1``.

    Parameters
    ----------
    q : ndarray, shape (N, v)
        Points in the ellipsoid's axis frame (centre at the origin).
    radii : ndarray, shape (v,)
        Semi-axes, all > 0.

    Returns
    -------
    ndarray, shape (N,)
        Unsigned distance to the boundary surface.
    """
    r_min = radii.min()
    # Coordinates this small are zero for the geometry; the distance is 1-Lipschitz in y,
    # so flushing them moves it by less than 1e-100 r_min and keeps every root normal.
    y = np.abs(q)
    y[y < _FLUSH * r_min] = 0.0
    d = radii**2 - r_min**2
    on_min = d == 0.0
    ry = radii * y
    unbounded = np.any(y[:, on_min] > 0.0, axis=1)
    d_safe = np.where(on_min, 1.0, d)
    f_zero = np.sum(np.where(on_min, 0.0, ry / d_safe) ** 2, axis=1) - 1.0
    has_root = unbounded | (f_zero > 0.0)

    # No root above s = 0: closest point has s = 0 and a non-zero shortest-axis coordinate.
    closest = np.where(on_min, 0.0, radii**2 * y / d_safe)
    first_min = int(np.flatnonzero(on_min)[0])
    rest = 1.0 - np.sum((closest / radii) ** 2, axis=1)
    closest[:, first_min] = r_min * np.sqrt(np.maximum(rest, 0.0))

    rows = np.flatnonzero(has_root)
    for start in range(0, rows.size, _CHUNK):
        r = rows[start:start + _CHUNK]
        lo = np.maximum(np.max(ry[r] - d, axis=1), 0.0)
        hi = radii.max() * np.linalg.norm(y[r], axis=1) + r_min**2
        s = _solve_root(ry[r], d, lo, hi)
        closest[r] = radii**2 * y[r] / (d + s[:, None])
    return np.linalg.norm(closest - y, axis=1)


def _solve_root(ry: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Root of ``F(s) = sum_i (ry_i / (d_i + s))^2 - 1`` in ``[lo, hi]`` per row.

    ``F(lo) >= 0 >= F(hi)``; ``F`` is convex and decreasing.  Bisection
    (geometric once ``lo > 0``, halving the logarithm of ``hi / lo``)
    narrows each bracket to ``hi <= 1.1 lo``; Newton steps from ``lo`` then
    increase monotonically to the root (convexity keeps them on its left) and
    converge quadratically, since ``|F'' / F'| <= 3 / s`` on the bracket.
    Rows whose bracket keeps ``lo = 0`` are bisected to machine precision.
    """
    for _ in range(_BISECTION_STEPS):
        mid = np.where(lo > 0.0, np.sqrt(lo) * np.sqrt(hi), 0.5 * hi)
        narrow = (lo > 0.0) & (hi <= _NEWTON_RATIO * lo)
        if not np.any((mid > lo) & (mid < hi) & ~narrow):
            break
        above = np.sum((ry / (d + mid[:, None])) ** 2, axis=1) > 1.0
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    s = np.where(lo > 0.0, lo, 0.5 * hi)
    newton = lo > 0.0
    for _ in range(_NEWTON_STEPS):
        ratio2 = (ry / (d + s[:, None])) ** 2
        f = ratio2.sum(axis=1) - 1.0
        # Newton step -F/F' = F s / (2 sum ratio2 s / (d + s)), scaled to avoid overflow.
        slope_s = 2.0 * np.sum(ratio2 * (s[:, None] / (d + s[:, None])), axis=1)
        ok = newton & (f > 0.0) & (slope_s > 0.0)
        step = np.where(ok, f * s / np.where(ok, slope_s, 1.0), 0.0)
        s = np.minimum(s + step, hi)
    return s


def _polygon_area(vertices: np.ndarray) -> float:
    """Signed shoelace area (positive for counter-clockwise vertices)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return float(np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])))


def _on_segment(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> bool:
    return bool(min(a[0], b[0]) <= p[0] <= max(a[0], b[0])
                and min(a[1], b[1]) <= p[1] <= max(a[1], b[1]))


def _segments_touch(a, b, c, d) -> bool:
    """Whether closed segments ``ab`` and ``cd`` share at least one point.

    Segments whose bounding boxes are disjoint never touch; testing that
    first (exactly) keeps rounding in the orientation signs from making two
    separate pieces of one line cross, as rotated collinear edges would.
    """
    if (max(a[0], b[0]) < min(c[0], d[0]) or max(c[0], d[0]) < min(a[0], b[0])
            or max(a[1], b[1]) < min(c[1], d[1]) or max(c[1], d[1]) < min(a[1], b[1])):
        return False
    o1, o2, o3, o4 = _orient(a, b, c), _orient(a, b, d), _orient(c, d, a), _orient(c, d, b)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and _on_segment(a, b, c)) or (o2 == 0 and _on_segment(a, b, d))
            or (o3 == 0 and _on_segment(c, d, a)) or (o4 == 0 and _on_segment(c, d, b)))


def _check_simple(vertices: np.ndarray) -> None:
    """Raise ``ValueError`` unless the closed polygon is simple."""
    m = len(vertices)
    nxt = np.roll(vertices, -1, axis=0)
    for i in range(m):
        if np.array_equal(vertices[i], nxt[i]):
            raise ValueError(f"vertices: vertices {i} and {(i + 1) % m} coincide")
    for i in range(m):
        a, b = vertices[i], nxt[i]
        c = nxt[(i + 1) % m]
        # Adjacent edges ab, bc meet only at b unless bc folds back along ab.
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1])
        if cross == 0 and dot < 0:
            raise ValueError(f"vertices: edges {i} and {(i + 1) % m} overlap "
                             "(the polygon folds back on itself)")
        for j in range(i + 2, m):
            if i == 0 and j == m - 1:
                continue
            if _segments_touch(a, b, vertices[j], nxt[j]):
                raise ValueError(f"vertices: edges {i} and {j} intersect, the polygon must be "
                                 "simple")


def _resample_closed(vertices: np.ndarray, n: int) -> np.ndarray:
    """``n`` points along a closed polygon, every vertex included, spaced by arc length."""
    m = len(vertices)
    if n < m:
        raise ValueError(f"n: must be >= {m} (the number of corners), got {n}")
    edges = np.roll(vertices, -1, axis=0) - vertices
    length = np.linalg.norm(edges, axis=1)
    share = (n - m) * length / length.sum()
    extra = np.floor(share).astype(int)
    left = (n - m) - int(extra.sum())
    extra[np.argsort(extra - share, kind="stable")[:left]] += 1
    pieces = []
    for i in range(m):
        frac = np.arange(1 + extra[i]) / (1 + extra[i])
        pieces.append(vertices[i] + frac[:, None] * edges[i])
    return np.concatenate(pieces)


def _check_outline_n(n) -> int:
    return check_integer("n", n, 3)


# --- base classes -----------------------------------------------------------------------------
class Shape:
    """A solid object in ``R^dim`` (abstract).

    Subclasses implement :meth:`contains`, :meth:`signed_distance` and
    :meth:`bounds`; all take points of shape ``(N, dim)``.
    """

    dim: int
    kind: str

    def contains(self, points) -> np.ndarray:
        """Membership of points ``(N, dim)`` in the closed shape, bool ``(N,)``."""
        raise NotImplementedError

    def signed_distance(self, points) -> np.ndarray:
        """Distance of points ``(N, dim)`` to the boundary, negative inside, ``(N,)``."""
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Tight axis-aligned bounding box ``(lo, hi)``, each of shape ``(dim,)``."""
        raise NotImplementedError


class PlanarShape(Shape):
    """A shape in the plane: adds :meth:`outline`, :meth:`area`, :meth:`transformed`."""

    dim = 2

    def outline(self, n: int = 200) -> np.ndarray:
        """Counter-clockwise boundary polygon, shape ``(n, 2)`` (first vertex not repeated)."""
        raise NotImplementedError

    def area(self) -> float:
        """Area in squared length units."""
        raise NotImplementedError

    def transformed(self, theta, centre) -> PlanarShape:
        """The shape moved by ``g(theta)``: ``s_W = R(phi)(s_P - c_P) + t``.

        Parameters
        ----------
        theta : array_like, shape (3,)
            ``(t_x, t_y, phi)``.
        centre : array_like, shape (2,)
            Centre ``c_P`` of the model domain.
        """
        raise NotImplementedError


def _pose(theta, centre) -> tuple[np.ndarray, np.ndarray, float]:
    th = check_array("theta", theta, (3,))
    ctr = check_array("centre", centre, (2,))
    return th, ctr, float(th[2])


# --- planar shapes ----------------------------------------------------------------------------
class Circle(PlanarShape):
    """Disc of ``radius`` around ``center`` (2,)."""

    kind = "circle"

    def __init__(self, center, radius):
        self.center = check_array("center", center, (2,))
        self.radius = check_positive("radius", radius)

    def __repr__(self) -> str:
        return f"Circle(center={self.center.tolist()}, radius={self.radius})"

    def signed_distance(self, points) -> np.ndarray:
        p = as_points(points, 2)
        return np.linalg.norm(p - self.center, axis=1) - self.radius

    def contains(self, points) -> np.ndarray:
        return self.signed_distance(points) <= 0.0

    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    def area(self) -> float:
        return float(np.pi * self.radius**2)

    def outline(self, n: int = 200) -> np.ndarray:
        n = _check_outline_n(n)
        t = 2.0 * np.pi * np.arange(n) / n
        return self.center + self.radius * np.stack([np.cos(t), np.sin(t)], axis=1)

    def transformed(self, theta, centre) -> Circle:
        th, ctr, _ = _pose(theta, centre)
        return Circle(apply(th, self.center[None], ctr)[0], self.radius)


class Ellipse(PlanarShape):
    """Ellipse with semi-axes ``radii = (a, b)`` along its own x and y axes.

    Parameters
    ----------
    center : array_like, shape (2,)
    radii : array_like, shape (2,)
        Semi-axes ``(a, b)``, > 0.
    angle : float
        Rotation of the ``a`` axis from the x axis, radians CCW.
    """

    kind = "ellipse"

    def __init__(self, center, radii, angle: float = 0.0):
        self.center = check_array("center", center, (2,))
        self.radii = check_positive_array("radii", radii, (2,))
        self.angle = check_number("angle", angle)
        self._rot = _rotation(self.angle)

    def __repr__(self) -> str:
        return (f"Ellipse(center={self.center.tolist()}, radii={self.radii.tolist()}, "
                f"angle={self.angle})")

    def _local(self, points) -> np.ndarray:
        return _to_frame(as_points(points, 2), self.center, self._rot)

    def contains(self, points) -> np.ndarray:
        return _ellipsoid_inside(self._local(points), self.radii)

    def signed_distance(self, points) -> np.ndarray:
        q = self._local(points)
        dist = ellipsoid_boundary_distance(q, self.radii)
        return np.where(_ellipsoid_inside(q, self.radii), -dist, dist)

    def bounds(self):
        a, b = self.radii
        c, s = np.cos(self.angle), np.sin(self.angle)
        half = np.array([np.hypot(a * c, b * s), np.hypot(a * s, b * c)])
        return self.center - half, self.center + half

    def area(self) -> float:
        return float(np.pi * self.radii[0] * self.radii[1])

    def outline(self, n: int = 200) -> np.ndarray:
        n = _check_outline_n(n)
        t = 2.0 * np.pi * np.arange(n) / n
        local = self.radii * np.stack([np.cos(t), np.sin(t)], axis=1)
        return self.center + local @ self._rot.T

    def transformed(self, theta, centre) -> Ellipse:
        th, ctr, phi = _pose(theta, centre)
        return Ellipse(apply(th, self.center[None], ctr)[0], self.radii, self.angle + phi)


class Rectangle(PlanarShape):
    """Rectangle with full side lengths ``size = (w, h)``, rotated by ``angle`` (rad CCW)."""

    kind = "rectangle"

    def __init__(self, center, size, angle: float = 0.0):
        self.center = check_array("center", center, (2,))
        self.size = check_positive_array("size", size, (2,))
        self.angle = check_number("angle", angle)
        self._rot = _rotation(self.angle)

    def __repr__(self) -> str:
        return (f"Rectangle(center={self.center.tolist()}, size={self.size.tolist()}, "
                f"angle={self.angle})")

    def _excess(self, points) -> np.ndarray:
        q = _to_frame(as_points(points, 2), self.center, self._rot)
        return _box_excess(q, 0.5 * self.size)

    def contains(self, points) -> np.ndarray:
        return np.all(self._excess(points) <= 0.0, axis=1)

    def signed_distance(self, points) -> np.ndarray:
        return _box_signed_distance(self._excess(points))

    def corners(self) -> np.ndarray:
        """The four corners, counter-clockwise, shape ``(4, 2)``."""
        half = 0.5 * self.size
        local = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * half
        return self.center + local @ self._rot.T

    def bounds(self):
        corners = self.corners()
        return corners.min(axis=0), corners.max(axis=0)

    def area(self) -> float:
        return float(self.size[0] * self.size[1])

    def outline(self, n: int = 200) -> np.ndarray:
        return _resample_closed(self.corners(), _check_outline_n(n))

    def transformed(self, theta, centre) -> Rectangle:
        th, ctr, phi = _pose(theta, centre)
        return Rectangle(apply(th, self.center[None], ctr)[0], self.size, self.angle + phi)


class Polygon(PlanarShape):
    """Simple polygon (convex or not) given by its vertices.

    Parameters
    ----------
    vertices : array_like, shape (M, 2)
        ``M >= 3`` corners in order (either orientation; stored
        counter-clockwise).  Edges join consecutive vertices and the last to
        the first; no two edges may cross or touch except neighbours at their
        shared vertex.
    """

    kind = "polygon"

    def __init__(self, vertices):
        v = check_array("vertices", vertices, (None, 2))
        if v.shape[0] < 3:
            raise ValueError(f"vertices: must be at least 3 points [x, y], got {v.shape[0]}")
        _check_simple(v)
        signed = _polygon_area(v)
        if signed == 0.0:
            raise ValueError("vertices: the polygon has zero area")
        self.vertices = v if signed > 0 else v[::-1].copy()

    def __repr__(self) -> str:
        return f"Polygon(vertices={self.vertices.tolist()})"

    def _parity_and_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        p = as_points(points, 2)
        px, py = p[:, 0], p[:, 1]
        inside = np.zeros(len(p), dtype=bool)
        dist2 = np.full(len(p), np.inf)
        for a, b in zip(self.vertices, np.roll(self.vertices, -1, axis=0), strict=True):
            straddles = (a[1] > py) != (b[1] > py)
            if a[1] != b[1]:
                x_cross = a[0] + (py - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                inside ^= straddles & (px < x_cross)
            e = b - a
            t = np.clip(((px - a[0]) * e[0] + (py - a[1]) * e[1]) / (e @ e), 0.0, 1.0)
            dist2 = np.minimum(dist2, (px - a[0] - t * e[0]) ** 2 + (py - a[1] - t * e[1]) ** 2)
        return inside, np.sqrt(dist2)

    def contains(self, points) -> np.ndarray:
        return self._parity_and_distance(points)[0]

    def signed_distance(self, points) -> np.ndarray:
        inside, dist = self._parity_and_distance(points)
        return np.where(inside, -dist, dist)

    def bounds(self):
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def area(self) -> float:
        return _polygon_area(self.vertices)

    def outline(self, n: int = 200) -> np.ndarray:
        return _resample_closed(self.vertices, _check_outline_n(n))

    def transformed(self, theta, centre) -> Polygon:
        th, ctr, _ = _pose(theta, centre)
        return Polygon(apply(th, self.vertices, ctr))


# --- solid shapes -----------------------------------------------------------------------------
class SolidShape(Shape):
    """A shape in space: adds :meth:`volume`."""

    dim = 3

    def volume(self) -> float:
        """Volume in cubed length units."""
        raise NotImplementedError


class Sphere(SolidShape):
    """Ball of ``radius`` around ``center`` (3,)."""

    kind = "sphere"

    def __init__(self, center, radius):
        self.center = check_array("center", center, (3,))
        self.radius = check_positive("radius", radius)

    def __repr__(self) -> str:
        return f"Sphere(center={self.center.tolist()}, radius={self.radius})"

    def signed_distance(self, points) -> np.ndarray:
        return np.linalg.norm(as_points(points, 3) - self.center, axis=1) - self.radius

    def contains(self, points) -> np.ndarray:
        return self.signed_distance(points) <= 0.0

    def bounds(self):
        return self.center - self.radius, self.center + self.radius

    def volume(self) -> float:
        return float(4.0 / 3.0 * np.pi * self.radius**3)


class Ellipsoid(SolidShape):
    """Axis-aligned ellipsoid with semi-axes ``radii`` (3,) around ``center`` (3,)."""

    kind = "ellipsoid"

    def __init__(self, center, radii):
        self.center = check_array("center", center, (3,))
        self.radii = check_positive_array("radii", radii, (3,))

    def __repr__(self) -> str:
        return f"Ellipsoid(center={self.center.tolist()}, radii={self.radii.tolist()})"

    def contains(self, points) -> np.ndarray:
        return _ellipsoid_inside(as_points(points, 3) - self.center, self.radii)

    def signed_distance(self, points) -> np.ndarray:
        q = as_points(points, 3) - self.center
        dist = ellipsoid_boundary_distance(q, self.radii)
        return np.where(_ellipsoid_inside(q, self.radii), -dist, dist)

    def bounds(self):
        return self.center - self.radii, self.center + self.radii

    def volume(self) -> float:
        return float(4.0 / 3.0 * np.pi * np.prod(self.radii))


class Box(SolidShape):
    """Axis-aligned box with full side lengths ``size`` (3,) around ``center`` (3,)."""

    kind = "box"

    def __init__(self, center, size):
        self.center = check_array("center", center, (3,))
        self.size = check_positive_array("size", size, (3,))

    def __repr__(self) -> str:
        return f"Box(center={self.center.tolist()}, size={self.size.tolist()})"

    def _excess(self, points) -> np.ndarray:
        return _box_excess(as_points(points, 3) - self.center, 0.5 * self.size)

    def contains(self, points) -> np.ndarray:
        return np.all(self._excess(points) <= 0.0, axis=1)

    def signed_distance(self, points) -> np.ndarray:
        return _box_signed_distance(self._excess(points))

    def bounds(self):
        return self.center - 0.5 * self.size, self.center + 0.5 * self.size

    def volume(self) -> float:
        return float(np.prod(self.size))


class Torus(SolidShape):
    """Ring torus around the z axis through ``center``.

    Parameters
    ----------
    center : array_like, shape (3,)
    major_radius : float
        Distance ``R`` from the centre to the tube's centre circle.
    minor_radius : float
        Tube radius ``r``, ``0 < r < R``.
    """

    kind = "torus"

    def __init__(self, center, major_radius, minor_radius):
        self.center = check_array("center", center, (3,))
        self.major_radius = check_positive("major_radius", major_radius)
        self.minor_radius = check_positive("minor_radius", minor_radius)
        if self.minor_radius >= self.major_radius:
            raise ValueError(f"minor_radius: must be < major_radius = {self.major_radius}, got "
                             f"{minor_radius!r}")

    def __repr__(self) -> str:
        return (f"Torus(center={self.center.tolist()}, major_radius={self.major_radius}, "
                f"minor_radius={self.minor_radius})")

    def signed_distance(self, points) -> np.ndarray:
        q = as_points(points, 3) - self.center
        ring = np.hypot(q[:, 0], q[:, 1]) - self.major_radius
        return np.hypot(ring, q[:, 2]) - self.minor_radius

    def contains(self, points) -> np.ndarray:
        return self.signed_distance(points) <= 0.0

    def bounds(self):
        reach = self.major_radius + self.minor_radius
        half = np.array([reach, reach, self.minor_radius])
        return self.center - half, self.center + half

    def volume(self) -> float:
        return float(2.0 * np.pi**2 * self.major_radius * self.minor_radius**2)


SHAPES: dict[str, type[Shape]] = {
    cls.kind: cls
    for cls in (Circle, Ellipse, Rectangle, Polygon, Sphere, Ellipsoid, Box, Torus)
}
"""Shape classes by their ``kind`` name (the ``shape`` key of a scenario file)."""
