import warnings

import numpy as np
import pytest
from PIL import Image

from ergoloc.grids import grid_points
from ergoloc.viz import plot_likelihood_map, plot_likelihood_slices
from ergoloc.viz.model_maps import in_band, slice_planes

LO2, HI2 = np.zeros(2), np.ones(2)
LO3, HI3 = np.zeros(3), np.ones(3)


def _circle(c, r, n=40):
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)], axis=1)


def _scene():
    pts = grid_points(LO2, HI2, (30, 30))
    lik = (np.linalg.norm(pts - [0.3, 0.6], axis=1) < 0.15).astype(float).reshape(30, 30) * 0.8
    s = np.linspace(0.0, 20.0, 200)
    traj = np.stack([0.5 + 0.4 * np.sin(s), 0.5 + 0.4 * np.sin(0.7 * s)], axis=1)
    return lik, [_circle((0.3, 0.6), 0.15)], traj, traj[::20]


def _scene3():
    pts = grid_points(LO3, HI3, (8, 12, 12))
    occ = (np.linalg.norm(pts - 0.5, axis=1) < 0.3).reshape(8, 12, 12)
    s = np.linspace(0.0, 30.0, 300)
    traj = np.stack([0.5 + 0.4 * np.sin(s), 0.5 + 0.4 * np.sin(0.7 * s),
                     0.5 + 0.45 * np.sin(0.3 * s)], axis=1)
    return 0.9 * occ.astype(float), traj, occ


def _pixels(path):
    with Image.open(path) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGB"), dtype=float)


def test_likelihood_map_writes_non_blank_png(tmp_path):
    lik, outlines, traj, contacts = _scene()
    out = plot_likelihood_map(tmp_path / "m.png", lik, LO2, HI2, outlines, traj, contacts,
                              title="t = 20 s")
    assert out == tmp_path / "m.png"
    assert out.stat().st_size > 0
    px = _pixels(out)
    assert px.var() > 0
    red = (px[..., 0] > 180) & (px[..., 1] < 90) & (px[..., 2] < 90)
    assert red.sum() > 50
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.png"]


def test_likelihood_map_follows_image_convention(tmp_path):
    # High likelihood only for y > 0.5 (rows of axis 0 with large index): the top
    # half of the plotted box must be dark and the bottom half white.
    lik = np.zeros((20, 20))
    lik[10:] = 1.0
    out = plot_likelihood_map(tmp_path / "m.png", lik, LO2, HI2, [], np.zeros((0, 2)))
    grey = _pixels(out).mean(axis=2)
    h, w = grey.shape
    col = slice(int(0.3 * w), int(0.45 * w))
    upper = grey[int(0.25 * h):int(0.4 * h), col].mean()
    lower = grey[int(0.55 * h):int(0.7 * h), col].mean()
    assert upper < 60
    assert lower > 200


@pytest.mark.parametrize("suffix,magic", [(".pdf", b"%PDF"), (".svg", b"<?xml")])
def test_likelihood_map_other_formats(tmp_path, suffix, magic):
    lik, outlines, traj, _ = _scene()
    out = plot_likelihood_map(tmp_path / f"m{suffix}", lik, LO2, HI2, outlines, traj)
    assert out.read_bytes().startswith(magic)


def test_likelihood_map_degenerate_inputs(tmp_path):
    # All-zero field, no objects, a one-point trajectory, no contacts.
    out = plot_likelihood_map(tmp_path / "z.png", np.zeros((1, 1)), LO2, HI2, [],
                              np.array([[0.5, 0.5]]), np.zeros((0, 2)))
    assert _pixels(out).var() > 0


@pytest.mark.parametrize("field,kwargs", [
    ("likelihood", {"likelihood": np.zeros(5)}),
    ("likelihood", {"likelihood": -np.ones((4, 4))}),
    ("likelihood", {"likelihood": np.full((4, 4), np.nan)}),
    ("lower", {"lower": np.zeros(3)}),
    ("upper", {"upper": np.array([1.0, -1.0])}),
    ("outlines", {"outlines": np.zeros((5, 2))}),
    (r"outlines\[0\]", {"outlines": [np.zeros((5, 3))]}),
    (r"outlines\[0\]", {"outlines": [np.zeros((2, 2))]}),
    ("trajectory", {"trajectory": np.zeros((4, 3))}),
    ("contacts", {"contacts": np.zeros(2)}),
    ("vmax", {"vmax": 0.0}),
    ("dpi", {"dpi": -5}),
])
def test_likelihood_map_bad_input_names_field_and_writes_nothing(tmp_path, field, kwargs):
    lik, outlines, traj, contacts = _scene()
    args = {"likelihood": lik, "lower": LO2, "upper": HI2, "outlines": outlines,
            "trajectory": traj, "contacts": contacts, **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_likelihood_map(tmp_path / "m.png", **args)
    assert list(tmp_path.iterdir()) == []


def test_slice_planes_pick_layer_containing_band_centre():
    layer, edges = slice_planes(0.0, 1.0, 10, 4)
    np.testing.assert_array_equal(layer, [1, 3, 6, 8])
    np.testing.assert_allclose(edges, [0.0, 0.25, 0.5, 0.75, 1.0])
    centres = (np.arange(10) + 0.5) / 10
    for k in range(4):
        mid = 0.5 * (edges[k] + edges[k + 1])
        assert abs(centres[layer[k]] - mid) <= 0.05 + 1e-12
    layer, edges = slice_planes(-2.0, 2.0, 5, 5)
    np.testing.assert_array_equal(layer, np.arange(5))


def test_bands_partition_the_z_range():
    _, edges = slice_planes(0.0, 1.0, 10, 3)
    z = np.concatenate([np.linspace(0.0, 1.0, 101), edges])
    counts = sum(in_band(z, edges, k).astype(int) for k in range(3))
    np.testing.assert_array_equal(counts, 1)
    assert not in_band(np.array([1.01, -0.01]), edges, 2).any()


def test_likelihood_slices_write_png(tmp_path):
    lik, traj, occ = _scene3()
    fine_occ = np.repeat(np.repeat(np.repeat(occ, 2, 0), 2, 1), 2, 2)
    out = plot_likelihood_slices(tmp_path / "s.png", lik, LO3, HI3, traj, n_slices=4,
                                 true_occupancy=fine_occ, title="3-D model")
    assert _pixels(out).var() > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.png"]


@pytest.mark.parametrize("n_slices", [1, 5, 8])
def test_likelihood_slices_any_count_up_to_nz(tmp_path, n_slices):
    lik, traj, _ = _scene3()
    out = plot_likelihood_slices(tmp_path / "s.png", lik, LO3, HI3, traj, n_slices=n_slices)
    assert _pixels(out).var() > 0


def test_likelihood_slices_constant_occupancy_draws_without_warning(tmp_path):
    lik, traj, _ = _scene3()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plot_likelihood_slices(tmp_path / "s.png", lik, LO3, HI3, traj, n_slices=2,
                               true_occupancy=np.zeros((3, 1, 4)))


@pytest.mark.parametrize("field,kwargs", [
    ("likelihood", {"likelihood": np.zeros((4, 4))}),
    ("lower", {"lower": np.zeros(2)}),
    ("trajectory", {"trajectory": np.zeros((4, 2))}),
    ("n_slices", {"n_slices": 9}),
    ("n_slices", {"n_slices": 0}),
    ("n_slices", {"n_slices": 2.0}),
    ("true_occupancy", {"true_occupancy": np.zeros((4, 4))}),
])
def test_likelihood_slices_bad_input(tmp_path, field, kwargs):
    lik, traj, _ = _scene3()
    args = {"likelihood": lik, "lower": LO3, "upper": HI3, "trajectory": traj, **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_likelihood_slices(tmp_path / "s.png", **args)
    assert list(tmp_path.iterdir()) == []
