import numpy as np
import pytest

from ergoloc.world.physics.polygons import (
    circle_params,
    convex_decomposition,
    is_convex,
    is_simple,
    normalize_polygon,
    polygon_signed_distance,
    rectangle_params,
    signed_area,
    triangulate,
)
from ergoloc.world.physics.scene import build_scene, object_pieces

L_SHAPE = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], dtype=float)
COMB = np.array(
    [[0, 0], [5, 0], [5, 3], [4, 3], [4, 1], [3, 1], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3],
     [0, 3]],
    dtype=float,
)


def _star(n=5, r_in=0.4):
    t = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    r = np.where(np.arange(2 * n) % 2 == 0, 1.0, r_in)
    return np.c_[r * np.cos(t), r * np.sin(t)]


class CircleShape:
    def __init__(self, centre, radius):
        self.centre, self.radius = np.asarray(centre, float), radius

    def outline(self, n):
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return self.centre + self.radius * np.c_[np.cos(t), np.sin(t)]


@pytest.mark.parametrize("poly", [L_SHAPE, COMB, _star(), _star(7, 0.2)[::-1]])
def test_convex_decomposition_tiles_the_polygon(poly):
    parts = convex_decomposition(poly)
    assert len(parts) >= 2
    assert all(is_convex(p) and signed_area(p) > 0 for p in parts)
    np.testing.assert_allclose(sum(signed_area(p) for p in parts), abs(signed_area(poly)))
    rng = np.random.default_rng(0)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    x = rng.uniform(lo, hi, size=(3000, 2))
    sd = polygon_signed_distance(poly, x)
    x = x[np.abs(sd) > 1e-6]
    inside_parts = np.array([polygon_signed_distance(p, x) < 0 for p in parts])
    np.testing.assert_array_equal(inside_parts.any(axis=0), polygon_signed_distance(poly, x) < 0)
    assert inside_parts.sum(axis=0).max() == 1


def test_convex_polygon_is_one_part_and_triangulation_count():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert len(convex_decomposition(square)) == 1
    assert len(triangulate(normalize_polygon(COMB))) == len(COMB) - 2


def test_normalize_cleans_and_orients():
    cw_with_extras = np.array([[0, 0], [0, 1], [0.5, 1], [1, 1], [1, 0], [1, 0], [0, 0]], float)
    p = normalize_polygon(cw_with_extras)
    assert len(p) == 4
    assert signed_area(p) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("poly", "msg"),
    [
        ([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], "simple"),
        ([[0, 0], [1, 1], [1, 0], [0, 1]], "area"),
        ([[0, 0], [1, 0], [2, 0]], "area"),
        ([[0, 0], [1, 0]], "shape"),
        ([[0, 0], [1, np.nan], [0, 1]], "finite"),
    ],
)
def test_normalize_rejects_bad_polygons(poly, msg):
    with pytest.raises(ValueError, match=msg):
        normalize_polygon(poly)


def test_is_simple_detects_touching_edges():
    assert is_simple(L_SHAPE)
    assert not is_simple([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]])


def test_signed_distance_of_unit_square():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    pts = np.array([[0.5, 0.5], [2.0, 0.5], [0.5, -0.25], [2.0, 2.0], [0.1, 0.5]])
    expected = [-0.5, 1.0, 0.25, np.sqrt(2.0), -0.1]
    np.testing.assert_allclose(polygon_signed_distance(square, pts), expected)
    np.testing.assert_allclose(polygon_signed_distance(square[::-1], pts), expected)


def test_rectangle_and_circle_detection():
    a = 0.3
    rot = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    rect = np.array([[-1, -0.5], [1, -0.5], [1, 0.5], [-1, 0.5]]) @ rot + [2.0, 3.0]
    centre, half, angle = rectangle_params(normalize_polygon(rect))
    np.testing.assert_allclose(centre, [2.0, 3.0])
    np.testing.assert_allclose(sorted(half), [0.5, 1.0])
    assert np.isclose(np.cos(2 * (angle - a)), 1.0)
    assert rectangle_params(normalize_polygon(L_SHAPE)) is None
    c, r = circle_params(CircleShape([1, 2], 0.3).outline(32))
    np.testing.assert_allclose(c, [1, 2])
    assert r == pytest.approx(0.3)
    assert circle_params(_star(8, 0.9)) is None


def test_object_pieces_use_exact_primitives():
    square = np.array([[0.1, 0.1], [0.3, 0.1], [0.3, 0.2], [0.1, 0.2]])
    assert [p.kind for p in object_pieces(square)] == ["box"]
    assert [p.kind for p in object_pieces(CircleShape([0.5, 0.5], 0.1))] == ["cylinder"]
    ring = CircleShape([0.5, 0.5], 0.1).outline(48)
    assert [p.kind for p in object_pieces(ring)] == ["mesh"]
    pieces = object_pieces(L_SHAPE * 0.1)
    assert len(pieces) == 2
    assert all(is_convex(p.vertices) for p in pieces)


def test_build_scene_checks_start_and_bounds():
    box = np.array([[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]])
    scene = build_scene([box], [0, 0], [1, 1], [0.2, 0.2])
    assert set(scene.geom_object.values()) == {0, -2}
    assert "<accelerometer" in scene.xml
    with pytest.raises(ValueError, match="x0"):
        build_scene([box], [0, 0], [1, 1], [0.5, 0.5])
    with pytest.raises(ValueError, match="x0"):
        build_scene([box], [0, 0], [1, 1], [0.4 - 0.03, 0.5])
    with pytest.raises(ValueError, match="x0"):
        build_scene([box], [0, 0], [1, 1], [0.01, 0.5])
    with pytest.raises(ValueError, match="lower, upper"):
        build_scene([box], [1, 0], [0, 1], [0.5, 0.5])
    with pytest.raises(ValueError, match="length_scale"):
        build_scene([box], [0, 0], [1, 1], [0.2, 0.2], length_scale=0.0)
    empty = build_scene([], [0, 0], [1, 1], [0.5, 0.5], walls=False)
    assert empty.geom_object == {}
    assert np.isinf(empty.clearance([[0.5, 0.5]])[0])
