import warnings

import numpy as np
import pytest

from ergoloc.world.shapes import (
    Box,
    Circle,
    Ellipse,
    Ellipsoid,
    Polygon,
    Rectangle,
    Sphere,
    Torus,
)
from ergoloc.world.transform import apply

L_SHAPE = [[0.15, 0.35], [0.45, 0.35], [0.45, 0.47], [0.27, 0.47], [0.27, 0.80], [0.15, 0.80]]

PLANAR = {
    "circle": Circle([0.3, 0.6], 0.12),
    "ellipse": Ellipse([0.45, 0.28], [0.16, 0.07], -0.3),
    "rectangle": Rectangle([0.72, 0.68], [0.18, 0.1], 0.4),
    "triangle": Polygon([[0.1, 0.1], [0.5, 0.2], [0.2, 0.45]]),
    "l_polygon": Polygon(L_SHAPE),
}
AREAS = {
    "circle": np.pi * 0.12**2,
    "ellipse": np.pi * 0.16 * 0.07,
    "rectangle": 0.18 * 0.1,
    "triangle": 0.5 * abs(0.4 * 0.35 - 0.1 * 0.1),
    "l_polygon": 0.30 * 0.12 + 0.12 * 0.33,
}
SOLID = {
    "sphere": Sphere([0.5, 0.4, 0.6], 0.2),
    "ellipsoid": Ellipsoid([0.5, 0.5, 0.5], [0.3, 0.15, 0.1]),
    "box": Box([0.4, 0.5, 0.6], [0.3, 0.2, 0.1]),
    "torus": Torus([0.5, 0.5, 0.5], 0.25, 0.08),
}
VOLUMES = {
    "sphere": 4 / 3 * np.pi * 0.2**3,
    "ellipsoid": 4 / 3 * np.pi * 0.3 * 0.15 * 0.1,
    "box": 0.3 * 0.2 * 0.1,
    "torus": 2 * np.pi**2 * 0.25 * 0.08**2,
}
ALL = {**PLANAR, **SOLID}


def _monte_carlo(shape, n, seed):
    """Measure estimate over a padded bounding box and its binomial standard deviation."""
    lo, hi = shape.bounds()
    lo, hi = lo - 0.25 * (hi - lo), hi + 0.25 * (hi - lo)
    rng = np.random.default_rng(seed)
    pts = lo + (hi - lo) * rng.random((n, shape.dim))
    frac = shape.contains(pts).mean()
    box = float(np.prod(hi - lo))
    return box * frac, box * np.sqrt(frac * (1 - frac) / n)


@pytest.mark.parametrize("name", sorted(PLANAR))
def test_area_monte_carlo_matches_closed_form(name):
    shape = PLANAR[name]
    assert shape.area() == pytest.approx(AREAS[name], rel=1e-12)
    estimate, sd = _monte_carlo(shape, 200_000, seed=3)
    assert abs(estimate - AREAS[name]) < 4 * sd


@pytest.mark.parametrize("name", sorted(SOLID))
def test_volume_monte_carlo_matches_closed_form(name):
    shape = SOLID[name]
    assert shape.volume() == pytest.approx(VOLUMES[name], rel=1e-12)
    estimate, sd = _monte_carlo(shape, 200_000, seed=4)
    assert abs(estimate - VOLUMES[name]) < 4 * sd


@pytest.mark.parametrize("name", sorted(ALL))
def test_signed_distance_sign_agrees_with_contains(name):
    shape = ALL[name]
    lo, hi = shape.bounds()
    rng = np.random.default_rng(5)
    pts = lo - 0.1 + (hi - lo + 0.2) * rng.random((5000, shape.dim))
    inside = shape.contains(pts)
    sd = shape.signed_distance(pts)
    assert sd.shape == inside.shape == (5000,)
    assert inside.any() and (~inside).any()
    assert np.all(sd[inside] <= 0) and np.all(sd[~inside] >= 0)


@pytest.mark.parametrize("name", sorted(ALL))
def test_bounds_are_tight(name):
    shape = ALL[name]
    lo, hi = shape.bounds()
    rng = np.random.default_rng(6)
    pts = lo - 0.05 + (hi - lo + 0.1) * rng.random((400_000, shape.dim))
    inner = pts[shape.contains(pts)]
    assert np.all(inner >= lo) and np.all(inner <= hi)
    # Sampled interior points come within a few percent of every face of the box.
    np.testing.assert_allclose(inner.min(axis=0), lo, atol=0.02 * np.max(hi - lo))
    np.testing.assert_allclose(inner.max(axis=0), hi, atol=0.02 * np.max(hi - lo))


def test_known_distances_planar():
    c = Circle([0.2, 0.3], 0.1)
    np.testing.assert_allclose(c.signed_distance([[0.6, 0.3], [0.2, 0.3], [0.2, 0.35]]),
                               [0.3, -0.1, -0.05])
    r = Rectangle([0.0, 0.0], [2.0, 1.0], np.pi / 2)  # long side along y after rotation
    np.testing.assert_allclose(r.signed_distance([[0.0, 1.5], [1.0, 0.0], [0.0, 0.0],
                                                  [1.5, 2.0]]),
                               [0.5, 0.5, -0.5, np.hypot(1.0, 1.0)], atol=1e-12)
    e = Ellipse([1.0, 1.0], [0.4, 0.2], np.pi / 2)  # major axis along y
    np.testing.assert_allclose(e.signed_distance([[1.0, 1.5], [1.3, 1.0], [1.0, 1.0]]),
                               [0.1, 0.1, -0.2], atol=1e-12)
    poly = Polygon(L_SHAPE)
    np.testing.assert_allclose(poly.signed_distance([[0.35, 0.6], [0.21, 0.6], [0.0, 0.35],
                                                     [0.5, 0.5]]),
                               [0.08, -0.06, 0.15, np.hypot(0.05, 0.03)], atol=1e-12)


def test_known_distances_solid():
    t = Torus([0.0, 0.0, 0.0], 0.3, 0.1)
    np.testing.assert_allclose(t.signed_distance([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0],
                                                  [0.0, 0.3, 0.5], [0.0, 0.55, 0.0]]),
                               [0.2, -0.1, 0.4, 0.15], atol=1e-12)
    b = Box([0.0, 0.0, 0.0], [0.2, 0.4, 0.6])
    np.testing.assert_allclose(b.signed_distance([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0],
                                                  [0.2, 0.3, 0.3]]),
                               [-0.1, 0.2, np.sqrt(0.01 + 0.01)], atol=1e-12)
    s = Sphere([1.0, 1.0, 1.0], 0.5)
    np.testing.assert_allclose(s.signed_distance([[1.0, 1.0, 2.0], [1.0, 1.0, 1.0]]),
                               [0.5, -0.5])
    el = Ellipsoid([0.0, 0.0, 0.0], [0.3, 0.2, 0.1])
    np.testing.assert_allclose(el.signed_distance([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0],
                                                   [0.0, 0.0, 0.25]]),
                               [-0.1, 0.2, 0.15], atol=1e-12)


def test_ellipse_distance_matches_dense_outline():
    e = Ellipse([0.0, 0.0], [2.0, 1.0], 0.0)
    rng = np.random.default_rng(7)
    pts = np.vstack([
        rng.uniform(-3, 3, (40, 2)),
        [[0.5, 0.0], [0.5, 1e-12], [0.0, 0.0], [0.0, 0.5], [1.9, 0.0], [2.5, 0.0],
         [0.0, 1.4], [1.5, 1e-300]],
    ])
    outline = e.outline(400_000)
    brute = np.array([np.min(np.hypot(*(outline - p).T)) for p in pts])
    np.testing.assert_allclose(np.abs(e.signed_distance(pts)), brute, atol=1e-8)
    # Inside on the major axis the nearest point leaves the axis (Eberly's special case).
    x0 = 4 * 0.5 / 3
    expected = np.hypot(x0 - 0.5, np.sqrt(1 - (x0 / 2) ** 2))
    assert e.signed_distance([[0.5, 0.0]])[0] == pytest.approx(-expected, rel=1e-12)


def test_ellipsoid_distance_matches_dense_surface():
    radii = np.array([0.3, 0.2, 0.1])
    el = Ellipsoid([0.0, 0.0, 0.0], radii)
    rng = np.random.default_rng(8)
    pts = np.vstack([rng.normal(scale=0.2, size=(12, 3)), [[0.05, 0.0, 0.0], [0.1, 0.05, 0.0],
                                                           [0.0, 0.0, 0.02]]])
    u, v = np.meshgrid(np.linspace(0, np.pi, 500), np.linspace(0, 2 * np.pi, 1000))
    surface = radii * np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)],
                               axis=-1).reshape(-1, 3)
    exact = np.abs(el.signed_distance(pts))
    brute = np.array([np.min(np.linalg.norm(surface - p, axis=1)) for p in pts])
    # Surface samples can only be farther than the true closest point.
    assert np.all(exact <= brute + 1e-12)
    assert np.max(brute - exact) < 1e-3


def test_extreme_coordinates_stay_accurate_without_overflow():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        near_round = Ellipse([0.0, 0.0], [1.0, 1.0 + 1e-9])
        pts = np.array([[5e-310, 9.9e-10], [1e-200, 0.5], [0.5, 1e-300], [1e-8, 1e-8]])
        np.testing.assert_allclose(near_round.signed_distance(pts),
                                   np.linalg.norm(pts, axis=1) - 1.0, atol=2e-9)
        prolate = Ellipsoid([0.0, 0.0, 0.0], [0.3, 0.1, 0.1])
        d = prolate.signed_distance([[2.4e-9, 1.2e-309, 4.4e-310], [0.0, 0.0, 0.0]])
        np.testing.assert_allclose(d, [-0.1, -0.1], atol=1e-9)
        far = Ellipse([0.0, 0.0], [0.16, 0.07]).signed_distance([[1e6, 1e-250]])
        assert far[0] == pytest.approx(1e6 - 0.16, rel=1e-14)


def test_round_ellipse_and_ellipsoid_match_circle_and_sphere():
    rng = np.random.default_rng(9)
    p2 = rng.uniform(-1, 1, (500, 2))
    np.testing.assert_allclose(Ellipse([0.1, 0.2], [0.4, 0.4], 0.7).signed_distance(p2),
                               Circle([0.1, 0.2], 0.4).signed_distance(p2), atol=1e-12)
    p3 = rng.uniform(-1, 1, (500, 3))
    np.testing.assert_allclose(Ellipsoid([0.1, 0.2, 0.3], [0.4, 0.4, 0.4]).signed_distance(p3),
                               Sphere([0.1, 0.2, 0.3], 0.4).signed_distance(p3), atol=1e-12)


def test_polygon_non_convex_containment_and_orientation():
    ccw, cw = Polygon(L_SHAPE), Polygon(L_SHAPE[::-1])
    pts = np.array([[0.2, 0.6], [0.4, 0.4], [0.35, 0.6], [0.44, 0.7], [0.1, 0.5], [0.21, 0.36]])
    expected = [True, True, False, False, False, True]
    np.testing.assert_array_equal(ccw.contains(pts), expected)
    np.testing.assert_array_equal(cw.contains(pts), expected)
    np.testing.assert_allclose(cw.signed_distance(pts), ccw.signed_distance(pts))
    assert cw.area() == pytest.approx(ccw.area()) and cw.area() > 0


@pytest.mark.parametrize("vertices, message", [
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "intersect"),            # bow tie
    ([[0, 0], [1, 0]], "at least 3"),
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "coincide"),
    ([[0, 0], [2, 0], [1, 0], [1, 1]], "overlap"),              # edge folds back
    ([[0, 0], [1, 0], [2, 0]], "overlap"),                      # collinear, no area
    ([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], "intersect"),    # vertex touches an edge
    ([[0, 0], [1, 0], [np.nan, 1]], "finite"),
])
def test_polygon_rejects_non_simple(vertices, message):
    with pytest.raises(ValueError, match=rf"^vertices: .*{message}"):
        Polygon(vertices)


@pytest.mark.parametrize("name", sorted(PLANAR))
def test_outline_is_ccw_on_boundary(name):
    shape = PLANAR[name]
    outline = shape.outline(200)
    assert outline.shape == (200, 2)
    x, y = outline[:, 0], outline[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
    np.testing.assert_allclose(shape.signed_distance(outline), 0.0, atol=1e-12)
    assert not np.any(np.all(outline[0] == outline[1:], axis=1))  # not closed by repetition


def test_polygon_and_rectangle_outline_keep_corners():
    poly = Polygon(L_SHAPE)
    outline = poly.outline(50)
    for v in poly.vertices:
        assert np.min(np.linalg.norm(outline - v, axis=1)) == 0.0
    rect = Rectangle([0.5, 0.5], [0.2, 0.1], 0.3)
    outline = rect.outline(17)
    for v in rect.corners():
        assert np.min(np.linalg.norm(outline - v, axis=1)) < 1e-15
    with pytest.raises(ValueError, match="^n: must be >= 6"):
        poly.outline(5)


@pytest.mark.parametrize("name", sorted(PLANAR))
def test_transformed_shape_is_the_moved_shape(name):
    shape = PLANAR[name]
    theta, centre = np.array([0.7, 0.4, 2.1]), np.array([0.5, 0.5])
    moved = shape.transformed(theta, centre)
    rng = np.random.default_rng(10)
    pts = rng.uniform(-0.2, 1.2, (3000, 2))
    w = apply(theta, pts, centre)
    np.testing.assert_array_equal(moved.contains(w), shape.contains(pts))
    np.testing.assert_allclose(moved.signed_distance(w), shape.signed_distance(pts), atol=1e-12)
    np.testing.assert_allclose(moved.area(), shape.area())


@pytest.mark.parametrize("make, message", [
    (lambda: Circle([0, 0], -0.1), "^radius: must be > 0, got -0.1"),
    (lambda: Circle([0, 0, 0], 0.1), r"^center: must have shape \(2,\)"),
    (lambda: Ellipse([0, 0], [0.1, 0.0]), "^radii: every entry must be > 0"),
    (lambda: Rectangle([0, 0], [0.1, 0.1], np.inf), "^angle: must be finite"),
    (lambda: Sphere([0, 0, np.nan], 0.1), "^center: must be finite"),
    (lambda: Box([0, 0, 0], [0.1, 0.1]), r"^size: must have shape \(3,\)"),
    (lambda: Torus([0, 0, 0], 0.1, 0.1), "^minor_radius: must be < major_radius"),
    (lambda: Circle([0, 0], 0.1).contains([0.0, 0.0]), r"^points: must have shape \(N, 2\)"),
    (lambda: Sphere([0, 0, 0], 0.1).signed_distance(np.zeros((4, 2))), "^points:"),
    (lambda: Circle([0, 0], 0.1).outline(2), "^n: must be an integer >= 3"),
])
def test_bad_parameters_raise(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_empty_batch():
    for shape in ALL.values():
        empty = np.zeros((0, shape.dim))
        assert shape.contains(empty).shape == (0,)
        assert shape.signed_distance(empty).shape == (0,)
