"""Planar polygon geometry for building physics scenes (paper Sec. VIII).

The MuJoCo scene represents every 2-D object as static prisms standing on the
floor.  MuJoCo collides meshes through their convex hulls, so a non-convex
object must be cut into convex pieces first.  This module does that, with
numpy only:

1. :func:`normalize_polygon` drops repeated and collinear vertices, checks that
   the polygon is simple (no two non-adjacent edges meet) and orders it
   counter-clockwise (positive signed area ``A = 1/2 sum_i x_i y_{i+1} -
   x_{i+1} y_i``).
2. :func:`triangulate` cuts a simple polygon into ``n - 2`` triangles by ear
   clipping: a vertex is an *ear* when its corner is convex and no other
   vertex lies in the triangle it spans with its two neighbours.
3. :func:`convex_decomposition` merges those triangles greedily into convex
   parts (Hertel-Mehlhorn): a shared diagonal is removed whenever the union
   of its two parts stays convex.  The result has at most four times the
   optimal number of parts.

:func:`polygon_signed_distance` gives the exact signed Euclidean distance of
points to a polygon (negative inside, crossing-number parity for the sign);
it is what the tests and the contact metrics measure penetration with.

Recommended import::

    from ergoloc.world.physics.polygons import (
        convex_decomposition, normalize_polygon, polygon_signed_distance)
"""

from __future__ import annotations

import numpy as np

_REL_TOL = 1e-9


def signed_area(poly) -> float:
    """Signed area of a polygon, positive when counter-clockwise.

    Parameters
    ----------
    poly : array_like, shape (n, 2)

    Returns
    -------
    float
    """
    p = np.asarray(poly, dtype=float)
    q = np.roll(p, -1, axis=0)
    return 0.5 * float(np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]))


def _scale(p: np.ndarray) -> float:
    return float(np.max(np.ptp(p, axis=0))) if len(p) else 0.0


def _corner_cross(p: np.ndarray) -> np.ndarray:
    """Cross product of the incoming and outgoing edge at every vertex, shape (n,)."""
    e_in = p - np.roll(p, 1, axis=0)
    e_out = np.roll(p, -1, axis=0) - p
    return e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]


def _segments_cross(a0, a1, b0, b1, tol) -> np.ndarray:
    """Whether segments ``a0-a1`` and ``b0-b1`` touch; broadcasting arrays (..., 2)."""

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
            r[..., 0] - p[..., 0]
        )

    def on_segment(p, q, r):
        lo = np.minimum(p, q) - tol
        hi = np.maximum(p, q) + tol
        return np.all((r >= lo) & (r <= hi), axis=-1)

    d1 = orient(b0, b1, a0)
    d2 = orient(b0, b1, a1)
    d3 = orient(a0, a1, b0)
    d4 = orient(a0, a1, b1)
    proper = (((d1 > tol) & (d2 < -tol)) | ((d1 < -tol) & (d2 > tol))) & (
        ((d3 > tol) & (d4 < -tol)) | ((d3 < -tol) & (d4 > tol))
    )
    touch = (
        ((np.abs(d1) <= tol) & on_segment(b0, b1, a0))
        | ((np.abs(d2) <= tol) & on_segment(b0, b1, a1))
        | ((np.abs(d3) <= tol) & on_segment(a0, a1, b0))
        | ((np.abs(d4) <= tol) & on_segment(a0, a1, b1))
    )
    return proper | touch


def is_simple(poly) -> bool:
    """Whether no two non-adjacent edges of the closed polygon touch.

    Parameters
    ----------
    poly : array_like, shape (n, 2), n >= 3

    Returns
    -------
    bool
    """
    p = np.asarray(poly, dtype=float)
    n = len(p)
    if n < 3:
        return False
    tol = _REL_TOL * max(_scale(p), 1.0) ** 2
    q = np.roll(p, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    return not bool(np.any(_segments_cross(p[i], q[i], p[j], q[j], tol)))


def normalize_polygon(poly, name: str = "polygon") -> np.ndarray:
    """Clean a polygon: drop repeated/collinear vertices, check it, make it CCW.

    Parameters
    ----------
    poly : array_like, shape (n, 2)
        Vertices in order (either orientation); a closing vertex equal to the
        first one is allowed.
    name : str
        Field name used in error messages.

    Returns
    -------
    ndarray, shape (m, 2)
        Counter-clockwise vertices, ``3 <= m <= n``.

    Raises
    ------
    ValueError
        If the array is not ``(n, 2)`` finite, has zero area or self-intersects.
    """
    p = np.asarray(poly, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
        raise ValueError(f"{name}: must be an (n, 2) vertex array with n >= 3, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: vertices must be finite")
    scale = _scale(p)
    if scale == 0.0:
        raise ValueError(f"{name}: must have non-zero area, all vertices coincide")
    step = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    p = p[step > _REL_TOL * scale]
    while len(p) >= 3:
        cross = _corner_cross(p)
        e_in = np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1)
        e_out = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
        flat = np.abs(cross) <= 1e-12 * e_in * e_out
        if not np.any(flat):
            break
        p = np.delete(p, int(np.argmax(flat)), axis=0)
    if len(p) < 3 or abs(signed_area(p)) <= _REL_TOL * scale**2:
        raise ValueError(f"{name}: must have non-zero area")
    if not is_simple(p):
        raise ValueError(f"{name}: must be a simple polygon (edges may not cross)")
    return p if signed_area(p) > 0 else p[::-1].copy()


def is_convex(poly) -> bool:
    """Whether a counter-clockwise polygon is convex (all corners turn left).

    Parameters
    ----------
    poly : array_like, shape (n, 2)
    """
    p = np.asarray(poly, dtype=float)
    return bool(np.all(_corner_cross(p) >= -_REL_TOL * max(_scale(p), 1.0) ** 2))


def _in_triangle(pts: np.ndarray, a, b, c, tol: float) -> np.ndarray:
    def cross(o, u, v):
        return (u[0] - o[0]) * (v[:, 1] - o[1]) - (u[1] - o[1]) * (v[:, 0] - o[0])

    return (cross(a, b, pts) >= -tol) & (cross(b, c, pts) >= -tol) & (cross(c, a, pts) >= -tol)


def triangulate(poly) -> list[tuple[int, int, int]]:
    """Ear-clipping triangulation of a simple counter-clockwise polygon.

    Parameters
    ----------
    poly : array_like, shape (n, 2)
        Output of :func:`normalize_polygon`.

    Returns
    -------
    list of (i, j, k)
        ``n - 2`` counter-clockwise triangles as vertex indices.
    """
    p = np.asarray(poly, dtype=float)
    tol = _REL_TOL * max(_scale(p), 1.0) ** 2
    idx = list(range(len(p)))
    tris: list[tuple[int, int, int]] = []
    while len(idx) > 3:
        m = len(idx)
        for k in range(m):
            i, j, l_ = idx[k - 1], idx[k], idx[(k + 1) % m]
            a, b, c = p[i], p[j], p[l_]
            if (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= tol:
                continue
            others = [v for v in idx if v not in (i, j, l_)]
            if np.any(_in_triangle(p[others], a, b, c, tol)):
                continue
            tris.append((i, j, l_))
            del idx[k]
            break
        else:
            raise ValueError("polygon: ear clipping found no ear; polygon is not simple")
    tris.append((idx[0], idx[1], idx[2]))
    return tris


def _merge(a: list[int], b: list[int], u: int, v: int) -> list[int]:
    """Union of CCW index loops ``a`` (with edge u->v) and ``b`` (with edge v->u)."""
    ia = a.index(v)
    ib = b.index(u)
    walk_a = [a[(ia + s) % len(a)] for s in range(len(a) - 1)]
    walk_b = [b[(ib + s) % len(b)] for s in range(len(b) - 1)]
    return walk_a + walk_b


def convex_decomposition(poly) -> list[np.ndarray]:
    """Cut a simple polygon into convex counter-clockwise parts.

    Ear-clipping triangulation followed by Hertel-Mehlhorn merging (see the
    module docstring).  A convex input comes back as one part.

    Parameters
    ----------
    poly : array_like, shape (n, 2)
        Any simple polygon; it is normalized first.

    Returns
    -------
    list of ndarray, each shape (m_i, 2)
        Convex parts whose union is the polygon and whose interiors are
        disjoint.
    """
    p = normalize_polygon(poly)
    if is_convex(p):
        return [p]
    parts = [list(t) for t in triangulate(p)]
    merged = True
    while merged:
        merged = False
        for a_i in range(len(parts)):
            a = parts[a_i]
            edges = {(a[s], a[(s + 1) % len(a)]) for s in range(len(a))}
            for b_i in range(a_i + 1, len(parts)):
                b = parts[b_i]
                shared = [(b[(s + 1) % len(b)], b[s]) for s in range(len(b))]
                hit = [e for e in shared if e in edges]
                if not hit:
                    continue
                u, v = hit[0]
                candidate = _merge(a, b, u, v)
                if is_convex(p[candidate]):
                    parts[a_i] = candidate
                    del parts[b_i]
                    merged = True
                    break
            if merged:
                break
    return [normalize_polygon(p[part]) for part in parts]


def polygon_signed_distance(poly, points) -> np.ndarray:
    """Signed Euclidean distance from points to a polygon's boundary.

    Parameters
    ----------
    poly : array_like, shape (n, 2)
        Simple polygon, either orientation.
    points : array_like, shape (N, 2)

    Returns
    -------
    ndarray, shape (N,)
        Negative inside the polygon, positive outside.
    """
    p = np.asarray(poly, dtype=float)
    x = np.atleast_2d(np.asarray(points, dtype=float))
    a = p[None, :, :]
    e = (np.roll(p, -1, axis=0) - p)[None, :, :]
    d = x[:, None, :] - a
    t = np.clip(np.sum(d * e, axis=2) / np.maximum(np.sum(e * e, axis=2), 1e-300), 0.0, 1.0)
    dist = np.min(np.linalg.norm(d - t[..., None] * e, axis=2), axis=1)
    y = x[:, 1:2]
    y0 = a[..., 1]
    y1 = y0 + e[..., 1]
    straddle = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (y - y0) / (y1 - y0) * e[..., 0]
    inside = np.sum(straddle & (x[:, 0:1] < x_cross), axis=1) % 2 == 1
    return np.where(inside, -dist, dist)


def rectangle_params(poly) -> tuple[np.ndarray, np.ndarray, float] | None:
    """Centre, half-sizes and angle of a polygon that is a rectangle.

    Parameters
    ----------
    poly : array_like, shape (n, 2)
        Output of :func:`normalize_polygon`.

    Returns
    -------
    (centre (2,), half_size (2,), angle) or None
        ``angle`` (radians) is the direction of the first edge; ``None`` when
        the polygon is not a rectangle.
    """
    p = np.asarray(poly, dtype=float)
    if len(p) != 4:
        return None
    e = np.roll(p, -1, axis=0) - p
    lengths = np.linalg.norm(e, axis=1)
    dots = np.abs(np.sum(e * np.roll(e, -1, axis=0), axis=1))
    if np.any(dots > 1e-9 * lengths * np.roll(lengths, -1)):
        return None
    angle = float(np.arctan2(e[0, 1], e[0, 0]))
    return p.mean(axis=0), 0.5 * lengths[:2], angle


def circle_params(points, rel_tol: float = 1e-6) -> tuple[np.ndarray, float] | None:
    """Centre and radius when all points lie on one circle around their mean.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Points sampled evenly on a closed curve (e.g. a shape's outline).
    rel_tol : float
        Allowed relative spread of the distances to the mean.

    Returns
    -------
    (centre (2,), radius) or None
    """
    p = np.asarray(points, dtype=float)
    if len(p) < 8:
        return None
    centre = p.mean(axis=0)
    r = np.linalg.norm(p - centre, axis=1)
    if r.mean() <= 0 or np.ptp(r) > rel_tol * r.mean():
        return None
    return centre, float(r.mean())
