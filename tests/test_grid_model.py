"""Frozen grid model: interpolation, outside handling, persistence and its errors."""

import json
import zipfile

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from ergoloc.grids import cell_centres, grid_points
from ergoloc.models import FORMAT_VERSION, GridModel, SVMContactModel
from ergoloc.models.interp import interpolate


class Bump:
    """Smooth analytic model p = 0.9 exp(-|s - c|^2 / (2 w^2)) with exact gradient."""

    def __init__(self, centre, width=0.15):
        self.c, self.w = np.asarray(centre, float), width

    def contact_likelihood(self, X):
        return 0.9 * np.exp(-np.sum((X - self.c) ** 2, axis=1) / (2 * self.w**2))

    def contact_likelihood_gradient(self, X):
        return -(X - self.c) / self.w**2 * self.contact_likelihood(X)[:, None]


def multilinear(points, lower, upper):
    """A function multilinear interpolation reproduces exactly, scaled to [0, 1] on the box."""

    def raw(x):
        out = 0.2 + 0.1 * x[:, 0] - 0.05 * x[:, 1] + 0.3 * x[:, 0] * x[:, 1]
        if x.shape[1] == 3:
            out = out + 0.1 * x[:, 2] * (1 - x[:, 0] * x[:, 1])
        return out

    # a multilinear function takes its extremes at the corners of the box
    corners = np.array(np.meshgrid(*zip(lower, upper, strict=True))).reshape(len(lower), -1).T
    low, high = raw(corners).min(), raw(corners).max()
    return (raw(points) - low) / (high - low)


def interior(lower, upper, shape, n, seed):
    """Random points between the outermost cell centres."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    half = 0.5 * (upper - lower) / np.array(shape[::-1])
    return np.random.default_rng(seed).uniform(lower + half, upper - half, (n, lower.size))


@pytest.mark.parametrize(("lower", "upper", "shape"), [
    ([0.0, 0.0], [1.0, 1.0], (8, 8)),
    ([-1.0, 0.5], [2.0, 1.5], (5, 11)),
    ([0.0, 0.0, 0.0], [1.0, 2.0, 1.0], (4, 6, 5)),
])
def test_interpolation_is_exact_for_multilinear_functions(lower, upper, shape):
    values = multilinear(grid_points(lower, upper, shape), lower, upper).reshape(shape)
    model = GridModel(values, np.zeros(shape + (len(lower),)), lower, upper)
    pts = interior(lower, upper, shape, 500, seed=0)
    np.testing.assert_allclose(model.contact_likelihood(pts), multilinear(pts, lower, upper),
                               atol=1e-13)


def test_matches_scipy_regular_grid_interpolator():
    shape = (9, 13)
    values = np.random.default_rng(1).random(shape)
    lower, upper = np.array([0.0, -1.0]), np.array([2.0, 1.0])
    axes = [cell_centres(lower[1], upper[1], 9), cell_centres(lower[0], upper[0], 13)]
    reference = RegularGridInterpolator(axes, values)
    pts = interior(lower, upper, shape, 1000, seed=2)
    np.testing.assert_allclose(interpolate(values, lower, upper, pts), reference(pts[:, ::-1]),
                               atol=1e-13)


def test_edge_half_cells_hold_the_edge_values():
    values = np.arange(12, dtype=float).reshape(3, 4) / 12
    model = GridModel(values, np.zeros((3, 4, 2)), [0, 0], [4, 3])
    # x in the outer half cell, y on a centre row: exactly the edge cell's value
    pts = np.array([[0.0, 0.5], [0.2, 1.5], [4.0, 2.5], [3.8, 0.5]])
    np.testing.assert_allclose(model.contact_likelihood(pts),
                               [values[0, 0], values[1, 0], values[2, 3], values[0, 3]])


def test_outside_the_box_is_free_space():
    model = GridModel.from_estimator(Bump([0.5, 0.5]), [0, 0], [1, 1], (16, 16))
    pts = np.array([[-0.01, 0.5], [0.5, 1.2], [2.0, 2.0]])
    np.testing.assert_array_equal(model.contact_likelihood(pts), 0.0)
    np.testing.assert_array_equal(model.contact_likelihood_gradient(pts), np.zeros((3, 2)))
    assert model.contact_likelihood([[1.0, 1.0]])[0] > 0  # the closed box is inside
    custom = GridModel(model.values, model.gradient, [0, 0], [1, 1], outside_value=0.25)
    np.testing.assert_array_equal(custom.contact_likelihood(pts), 0.25)


def test_stored_gradient_is_the_estimator_gradient_at_centres():
    bump = Bump([0.4, 0.55])
    model = GridModel.from_estimator(bump, [0, 0], [1, 1], (20, 30))
    centres = grid_points([0, 0], [1, 1], (20, 30))
    np.testing.assert_allclose(model.contact_likelihood_gradient(centres),
                               bump.contact_likelihood_gradient(centres), atol=1e-13)
    np.testing.assert_allclose(model.values.reshape(-1), bump.contact_likelihood(centres))


@pytest.mark.parametrize("dim", [2, 3])
def test_gradient_agrees_with_finite_differences(dim):
    shape = (48,) * dim
    lower, upper = np.zeros(dim), np.ones(dim)
    bump = Bump(np.full(dim, 0.5), 0.2)
    model = GridModel.from_estimator(bump, lower, upper, shape)
    pts = interior(lower, upper, shape, 300, seed=3) * 0.7 + 0.15
    h = 1e-4

    def differences(fn):
        return np.column_stack([(fn(pts + h * e) - fn(pts - h * e)) / (2 * h)
                                for e in np.eye(dim)])

    grad = model.contact_likelihood_gradient(pts)
    # of the smooth model that was frozen: equal up to interpolation error O(cell^2)
    smooth = differences(bump.contact_likelihood)
    np.testing.assert_allclose(grad, smooth, atol=0.01 * np.abs(smooth).max())
    # of the interpolated p (a cell-wise slope): equal up to cell / 2 * max|p''|, and
    # max|p''| = 0.9 / w^2 for the bump
    slope = differences(model.contact_likelihood)
    np.testing.assert_allclose(grad, slope, atol=0.5 / 48 * 0.9 / bump.w**2)
    assert np.abs(slope).max() > 1.0


def test_properties():
    model = GridModel.from_estimator(Bump([0.5, 0.5]), [0, -1], [2, 1], (10, 20),
                                     metadata={"seed": 3}, scenario="discs", learner="test")
    assert model.shape == (10, 20) and model.dim == 2
    np.testing.assert_array_equal(model.centre, [1.0, 0.0])
    np.testing.assert_array_equal(model.lower, [0, -1])
    assert model.values.shape == (10, 20) and model.gradient.shape == (10, 20, 2)
    assert model.metadata == {"seed": 3}
    assert (model.scenario, model.learner, model.format_version) == ("discs", "test",
                                                                      FORMAT_VERSION)
    with pytest.raises(ValueError):
        model.values[0, 0] = 1.0  # read-only


def test_round_trip_is_exact(tmp_path):
    svm = SVMContactModel().fit(*_disc_data())
    model = GridModel.from_estimator(svm, [0, 0], [1, 1], (24, 32),
                                     metadata={"run": "a", "auc": 0.97}, scenario="disc",
                                     outside_value=0.05)
    assert model.learner == "svm"
    path = model.save(tmp_path / "model.npz")
    assert path == tmp_path / "model.npz"
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]  # no temporary left over
    loaded = GridModel.load(path)
    np.testing.assert_array_equal(loaded.values, model.values)
    np.testing.assert_array_equal(loaded.gradient, model.gradient)
    np.testing.assert_array_equal(loaded.lower, model.lower)
    np.testing.assert_array_equal(loaded.upper, model.upper)
    assert loaded.metadata == model.metadata
    assert (loaded.scenario, loaded.learner, loaded.outside_value) == ("disc", "svm", 0.05)
    pts = np.random.default_rng(4).random((100, 2)) * 1.2 - 0.1
    np.testing.assert_array_equal(loaded.contact_likelihood(pts), model.contact_likelihood(pts))


def test_save_overwrites(tmp_path):
    path = tmp_path / "model.npz"
    GridModel(np.zeros((2, 2)), np.zeros((2, 2, 2)), [0, 0], [1, 1]).save(path)
    GridModel(np.ones((3, 3)), np.zeros((3, 3, 2)), [0, 0], [1, 1]).save(path)
    assert GridModel.load(path).shape == (3, 3)


def _disc_data():
    rng = np.random.default_rng(0)
    X = rng.random((800, 2))
    return X, (np.linalg.norm(X - 0.5, axis=1) < 0.25).astype(int)


def _write_npz(path, header, **arrays):
    base = {"values": np.zeros((2, 2)), "gradient": np.zeros((2, 2, 2)),
            "lower": np.zeros(2), "upper": np.ones(2), "outside_value": np.array(0.0)}
    base.update(arrays)
    if header is not None:
        base["header"] = np.array(json.dumps(header))
    np.savez(path, **base)


def _header(**changes):
    header = {"format": "ergoloc.GridModel", "format_version": FORMAT_VERSION,
              "scenario": "", "learner": "", "metadata": {}}
    header.update(changes)
    return header


def _assert_one_line_error(path, match):
    with pytest.raises(ValueError, match=match) as info:
        GridModel.load(path)
    message = str(info.value)
    assert message.startswith("path:") and "\n" not in message


def test_load_errors_are_one_line(tmp_path):
    _assert_one_line_error(tmp_path / "missing.npz", "no model file")
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip archive at all\n" * 10)
    _assert_one_line_error(garbage, "not a readable model file")
    truncated = tmp_path / "truncated.npz"
    GridModel(np.zeros((4, 4)), np.zeros((4, 4, 2)), [0, 0], [1, 1]).save(truncated)
    truncated.write_bytes(truncated.read_bytes()[:200])
    _assert_one_line_error(truncated, "not a readable model file")
    no_header = tmp_path / "no_header.npz"
    _write_npz(no_header, None)
    _assert_one_line_error(no_header, "not a readable model file")
    other = tmp_path / "other.npz"
    _write_npz(other, {"format": "something else"})
    _assert_one_line_error(other, "not an ergoloc grid model")
    future = tmp_path / "future.npz"
    _write_npz(future, _header(format_version=FORMAT_VERSION + 1))
    _assert_one_line_error(future, "format version")
    inconsistent = tmp_path / "inconsistent.npz"
    _write_npz(inconsistent, _header(), gradient=np.zeros((2, 2, 3)))
    _assert_one_line_error(inconsistent, "invalid model .*gradient")
    assert zipfile.is_zipfile(inconsistent)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"values": np.full((2, 2), 1.5)}, "values:"),
    ({"values": np.zeros(4)}, "values:"),
    ({"gradient": np.zeros((2, 2))}, "gradient:"),
    ({"gradient": np.full((2, 2, 2), np.nan)}, "gradient:"),
    ({"lower": [1, 0]}, "bounds:"),
    ({"metadata": {"f": object()}}, "metadata:"),
    ({"metadata": [1, 2]}, "metadata:"),
    ({"outside_value": 2.0}, "outside_value:"),
    ({"scenario": 3}, "scenario:"),
])
def test_invalid_construction_names_the_field(kwargs, field):
    args = {"values": np.zeros((2, 2)), "gradient": np.zeros((2, 2, 2)),
            "lower": [0, 0], "upper": [1, 1]}
    args.update(kwargs)
    values, gradient, lower, upper = (args.pop(k) for k in ("values", "gradient", "lower",
                                                            "upper"))
    with pytest.raises(ValueError, match=f"^{field}"):
        GridModel(values, gradient, lower, upper, **args)


def test_query_shape_errors():
    model = GridModel(np.zeros((2, 2)), np.zeros((2, 2, 2)), [0, 0], [1, 1])
    with pytest.raises(ValueError, match="^X:"):
        model.contact_likelihood(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="^X:"):
        model.contact_likelihood_gradient([[np.inf, 0.0]])


def test_saved_model_is_an_ordinary_readable_file(tmp_path):
    import stat

    values = np.zeros((4, 4))
    model = GridModel(values, np.zeros((4, 4, 2)), [0, 0], [1, 1])
    path = model.save(tmp_path / "model.npz")
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_denoised_model_inverts_the_sensor_noise():
    values = np.array([[0.02, 0.1], [0.5, 0.9]])
    gradient = np.ones((2, 2, 2))
    model = GridModel(values, gradient, [0, 0], [1, 1])
    clean = model.denoised(0.05, 0.15)
    np.testing.assert_allclose(clean.values, np.clip((values - 0.05) / 0.8, 0, 1))
    # Clipped cells lose their gradient, the others are scaled by 1 / (1 - fp - fn).
    np.testing.assert_allclose(clean.gradient[0, 0], [0.0, 0.0])
    np.testing.assert_allclose(clean.gradient[1, 0], [1 / 0.8, 1 / 0.8])
    assert clean.metadata["denoised"] == {"false_positive": 0.05, "false_negative": 0.15}
    assert model.denoised(0.0, 0.0) is model
    with pytest.raises(ValueError, match="^false_positive:"):
        model.denoised(0.6, 0.5)
