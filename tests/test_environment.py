import numpy as np
import pytest

from ergoloc.grids import grid_points
from ergoloc.world import transform3
from ergoloc.world.environment import Environment, MovedEnvironment
from ergoloc.world.shapes import Box, Circle, Ellipse, Polygon, Rectangle, Sphere
from ergoloc.world.transform import apply

CENTRE = np.array([0.5, 0.5])
THETA = np.array([0.5, 0.6, -1.1])


def paper_env():
    return Environment([
        Circle([0.25, 0.70], 0.10),
        Rectangle([0.72, 0.68], [0.18, 0.18], 0.4),
        Ellipse([0.45, 0.28], [0.16, 0.07], -0.3),
    ])


def test_queries_combine_the_shapes():
    env = paper_env()
    rng = np.random.default_rng(0)
    pts = rng.random((4000, 2))
    per_shape = np.array([s.contains(pts) for s in env])
    np.testing.assert_array_equal(env.contains(pts), per_shape.any(axis=0))
    np.testing.assert_allclose(env.signed_distance(pts),
                               np.min([s.signed_distance(pts) for s in env], axis=0))
    idx = env.object_index(pts)
    assert set(np.unique(idx)) == {-1, 0, 1, 2}
    for i in range(3):
        assert np.all(per_shape[i, idx == i])
    assert not per_shape[:, idx == -1].any()


def test_object_index_of_overlap_is_first_shape():
    env = Environment([Circle([0.5, 0.5], 0.2), Circle([0.6, 0.5], 0.2)])
    np.testing.assert_array_equal(env.object_index([[0.55, 0.5], [0.75, 0.5], [0.1, 0.1]]),
                                  [0, 1, -1])


def test_known_points():
    env = paper_env()
    np.testing.assert_array_equal(env.object_index([[0.25, 0.70], [0.72, 0.68], [0.45, 0.28],
                                                    [0.1, 0.1]]), [0, 1, 2, -1])
    assert env.signed_distance([[0.25, 0.95]])[0] == pytest.approx(0.15)


def test_occupancy_uses_image_convention():
    env = Environment([Rectangle([0.25, 0.75], [0.5, 0.5])])  # top-left quadrant
    occ = env.occupancy([0.0, 0.0], [1.0, 1.0], (4, 6))  # 4 rows along y, 6 columns along x
    assert occ.shape == (4, 6) and occ.dtype == bool
    expected = np.zeros((4, 6), dtype=bool)
    expected[2:, :3] = True  # rows = high y, columns = low x
    np.testing.assert_array_equal(occ, expected)
    shape3 = (3, 4, 5)
    env3 = Environment([Box([0.5, 0.5, 0.5], [0.4, 0.4, 0.4]), Sphere([0.1, 0.1, 0.1], 0.05)])
    occ3 = env3.occupancy([0, 0, 0], [1, 1, 1], shape3)
    np.testing.assert_array_equal(occ3.reshape(-1), env3.contains(grid_points([0, 0, 0],
                                                                              [1, 1, 1], shape3)))


def test_moved_environment_equals_moved_shapes():
    env = paper_env()
    moved = MovedEnvironment(env, THETA, CENTRE)
    direct = Environment([s.transformed(THETA, CENTRE) for s in env])
    rng = np.random.default_rng(1)
    w = rng.uniform(0, 1.2, (5000, 2))
    np.testing.assert_array_equal(moved.contains(w), direct.contains(w))
    np.testing.assert_array_equal(moved.object_index(w), direct.object_index(w))
    np.testing.assert_allclose(moved.signed_distance(w), direct.signed_distance(w), atol=1e-12)
    assert moved.contains(w).any()
    # A model-frame point and its image agree.
    p = rng.random((500, 2))
    np.testing.assert_array_equal(moved.contains(apply(THETA, p, CENTRE)), env.contains(p))
    for mine, ref in zip(moved.outlines(64), env.outlines(64), strict=True):
        np.testing.assert_allclose(mine, apply(THETA, ref, CENTRE))
    lo, hi = moved.bounds()
    outline_pts = np.vstack(moved.outlines(2000))
    assert np.all(outline_pts >= lo - 1e-12) and np.all(outline_pts <= hi + 1e-12)
    np.testing.assert_allclose(outline_pts.min(axis=0), lo, atol=1e-5)
    occ = moved.occupancy([0, 0], [1.2, 1.2], (30, 30))
    np.testing.assert_array_equal(occ, direct.occupancy([0, 0], [1.2, 1.2], (30, 30)))


def test_moved_non_convex_polygon():
    env = Environment([Polygon([[0.1, 0.1], [0.6, 0.1], [0.6, 0.3], [0.3, 0.3], [0.3, 0.8],
                                [0.1, 0.8]])])
    theta = np.array([0.6, 0.6, np.pi / 2])
    moved = MovedEnvironment(env, theta, CENTRE)
    # The notch point (0.45, 0.55) maps to R(pi/2)(-0.05, 0.05) + t = (0.55, 0.55).
    notch, arm = apply(theta, [[0.45, 0.55], [0.2, 0.5]], CENTRE)
    np.testing.assert_allclose(notch, [0.55, 0.55])
    np.testing.assert_array_equal(moved.contains([notch, arm]), [False, True])


def test_empty_environment():
    env = Environment([], dim=2)
    pts = np.random.default_rng(2).random((10, 2))
    assert not env.contains(pts).any()
    assert np.all(np.isinf(env.signed_distance(pts)))
    np.testing.assert_array_equal(env.object_index(pts), -1)
    assert not env.occupancy([0, 0], [1, 1], (3, 3)).any()
    with pytest.raises(ValueError, match="^dim:"):
        Environment([])
    with pytest.raises(ValueError, match="^shapes: an empty environment has no bounds"):
        env.bounds()


@pytest.mark.parametrize("make, message", [
    (lambda: Environment([Circle([0, 0], 1), Sphere([0, 0, 0], 1)]), "^shapes: must all have"),
    (lambda: Environment([Circle([0, 0], 1)], dim=3), "^dim:"),
    (lambda: Environment(["circle"]), "^shapes: entry 0 must be a Shape"),
    (lambda: MovedEnvironment(Environment([Sphere([0, 0, 0], 1)]), THETA, CENTRE),
     r"^theta: must have shape \(6,\)"),
    (lambda: MovedEnvironment(paper_env(), [0.1, 0.2], CENTRE), "^theta:"),
    (lambda: MovedEnvironment(paper_env(), THETA, [0.5, np.nan]), "^centre:"),
    (lambda: paper_env().contains(np.zeros((3, 3))), "^points:"),
    (lambda: paper_env().occupancy([0, 0, 0], [1, 1, 1], (2, 2, 2)), "^lower:"),
    (lambda: Environment([Sphere([0, 0, 0], 1)]).outlines(), "^dim:"),
])
def test_bad_input_raises(make, message):
    with pytest.raises(ValueError, match=message):
        make()


@pytest.mark.parametrize("dim", [2, 3])
def test_object_distances_are_each_objects_signed_distance_and_survive_a_move(dim):
    shapes = ([Circle([0.3, 0.3], 0.1), Rectangle([0.7, 0.6], [0.2, 0.1], 0.4)] if dim == 2
              else [Sphere([0.3, 0.3, 0.3], 0.1), Box([0.7, 0.6, 0.5], [0.2, 0.1, 0.3])])
    env = Environment(shapes)
    rng = np.random.default_rng(4)
    pts = rng.uniform(0.0, 1.0, (50, dim))
    d = env.object_distances(pts)
    assert d.shape == (2, 50)
    np.testing.assert_allclose(d[1], shapes[1].signed_distance(pts))
    np.testing.assert_allclose(d.min(axis=0), env.signed_distance(pts))
    theta = [0.1, -0.05, 0.7] if dim == 2 else [0.1, -0.05, 0.02, 0.3, -0.2, 0.5]
    moved = MovedEnvironment(env, theta, np.full(dim, 0.5)).object_distances(pts)
    if dim == 2:  # against the shapes moved into W
        reference = env.transformed(theta, [0.5, 0.5]).object_distances(pts)
    else:  # the distance to the moved sphere's centre, less its radius
        centre = transform3.apply(theta, np.array([[0.3, 0.3, 0.3]]), np.full(3, 0.5))[0]
        reference = np.linalg.norm(pts - centre, axis=1) - 0.1
        moved = moved[0]
    np.testing.assert_allclose(moved, reference, atol=1e-12)
    assert Environment([], dim=dim).object_distances(pts).shape == (0, 50)
