import numpy as np
import pytest
from PIL import Image

from ergoloc.grids import grid_points
from ergoloc.viz import plot_error_vs_time, plot_localization_snapshots
from ergoloc.viz._checks import alphas
from ergoloc.viz._layers import belief_style, scaled_to_percentile

LO, HI = np.zeros(2), np.ones(2)


def _square(c, h=0.08):
    return np.array([[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h],
                     [c[0] - h, c[1] + h]])


def _data(n_snap=3, n_particles=6):
    rng = np.random.default_rng(3)
    centres = np.array([[0.3, 0.4], [0.7, 0.6]])
    truth = [_square(c) for c in centres]
    pts = grid_points(LO, HI, (25, 25))
    snaps = []
    for i in range(n_snap):
        shift = rng.normal(scale=0.1 / (i + 1), size=(n_particles, 2))
        belief = [[_square(c + d) for c in centres] for d in shift]
        eid = np.exp(-np.min(np.linalg.norm(pts[:, None] - centres, axis=2), axis=1) / 0.1)
        snaps.append({"t": 1.25 * i, "eid": eid.reshape(25, 25), "belief_outlines": belief})
    s = np.linspace(0.0, 1.25 * n_snap, 150)
    traj = np.stack([0.5 + 0.4 * np.cos(2 * s), 0.5 + 0.4 * np.sin(3 * s)], axis=1)
    return snaps, truth, traj, s


def _pixels(path):
    with Image.open(path) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGB"), dtype=float)


def test_snapshots_write_non_blank_png(tmp_path):
    snaps, truth, traj, s = _data()
    out = plot_localization_snapshots(tmp_path / "f5.png", snaps, LO, HI, truth, traj, s,
                                      title="seed 0")
    assert out.stat().st_size > 0
    px = _pixels(out)
    assert px.var() > 0
    green = (px[..., 1] > 100) & (px[..., 0] < px[..., 1] - 40) & (px[..., 2] < px[..., 1] - 40)
    assert green.sum() > 100
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f5.png"]


def test_snapshots_without_eid_or_particles_and_wrapping_rows(tmp_path):
    snaps, truth, traj, s = _data(n_snap=7)
    for snap in snaps:
        snap["eid"] = None
    snaps[0]["belief_outlines"] = []
    snaps[1]["belief_alpha"] = np.linspace(0.0, 1.0, 6)
    out = plot_localization_snapshots(tmp_path / "f5.png", snaps, LO, HI, truth, traj, s)
    assert _pixels(out).var() > 0


def test_trajectory_is_cut_at_snapshot_time(tmp_path):
    snaps, truth, traj, s = _data(n_snap=1)
    blue_counts = []
    for t in (0.2, 1.0):
        snaps[0]["t"] = t
        snaps[0]["eid"] = None
        px = _pixels(plot_localization_snapshots(tmp_path / "f.png", snaps, LO, HI, [], traj, s))
        blue = (px[..., 2] > 150) & (px[..., 0] < 90) & (px[..., 1] < 120)
        blue_counts.append(blue.sum())
    assert blue_counts[0] < blue_counts[1]


@pytest.mark.parametrize("field,change", [
    ("snapshots", lambda sn: []),
    (r"snapshots\[0\]", lambda sn: [{**sn[0], "particles": 3}, *sn[1:]]),
    (r"snapshots\[1\]", lambda sn: [sn[0], {"t": 1.0}, *sn[2:]]),
    (r"snapshots\[0\]\['t'\]", lambda sn: [{**sn[0], "t": np.nan}, *sn[1:]]),
    (r"snapshots\[0\]\['eid'\]", lambda sn: [{**sn[0], "eid": np.zeros(4)}, *sn[1:]]),
    (r"snapshots\[0\]\['belief_outlines'\]\[0\]\[1\]",
     lambda sn: [{**sn[0], "belief_outlines": [[_square((0.5, 0.5)), np.zeros((4, 3))]]},
                 *sn[1:]]),
    (r"snapshots\[0\]\['belief_alpha'\]", lambda sn: [{**sn[0], "belief_alpha": [0.5, 0.5]},
                                                      *sn[1:]]),
    (r"snapshots\[0\]\['belief_alpha'\]", lambda sn: [{**sn[0], "belief_alpha": 1.5}, *sn[1:]]),
    ("snapshots", lambda sn: sn[::-1]),
    ("snapshots", lambda sn: [{**sn[0], "eid": np.ones((3, 3))}, *sn[1:]]),
])
def test_snapshots_bad_records(tmp_path, field, change):
    snaps, truth, traj, s = _data()
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_localization_snapshots(tmp_path / "f.png", change(snaps), LO, HI, truth, traj, s)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("field,kwargs", [
    ("search_lower", {"search_lower": [0.0]}),
    ("search_upper", {"search_upper": [0.0, 0.0]}),
    ("true_outlines", {"true_outlines": np.zeros((4, 2))}),
    ("trajectory", {"trajectory": np.zeros(4)}),
    ("traj_t", {"traj_t": np.zeros(3)}),
    ("traj_t", {"traj_t": -np.linspace(0.0, 1.0, 150)}),
])
def test_snapshots_bad_arguments(tmp_path, field, kwargs):
    snaps, truth, traj, s = _data()
    args = {"search_lower": LO, "search_upper": HI, "true_outlines": truth, "trajectory": traj,
            "traj_t": s, **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_localization_snapshots(tmp_path / "f.png", snaps, **args)
    assert list(tmp_path.iterdir()) == []


def test_default_alpha_depends_on_particle_count():
    np.testing.assert_allclose(alphas("a", None, 2), [0.5, 0.5])
    np.testing.assert_allclose(alphas("a", None, 10), np.full(10, 0.2))
    np.testing.assert_allclose(alphas("a", None, 1000), np.full(1000, 0.04))
    np.testing.assert_allclose(alphas("a", 0.3, 3), [0.3, 0.3, 0.3])


def test_belief_style_repeats_particle_alpha_per_object():
    belief = [[_square((0.2, 0.2)), _square((0.5, 0.5))], [_square((0.7, 0.7))]]
    polys, face, edge = belief_style(belief, np.array([0.2, 0.6]), "green")
    assert len(polys) == 3
    np.testing.assert_allclose(face[:, 3], [0.2, 0.2, 0.6])
    np.testing.assert_allclose(edge[:, 3], [0.4, 0.4, 1.0])
    _, face, _ = belief_style([], np.zeros(0), "green")
    assert face.shape == (0, 4)


def test_error_vs_time_png(tmp_path):
    t = np.linspace(0.0, 10.0, 50)
    out = plot_error_vs_time(tmp_path / "e.png", t, 0.3 * np.exp(-t), 0.5 * np.cos(t),
                             title="seed 0")
    assert _pixels(out).var() > 0


@pytest.mark.parametrize("thresholds", [None, (None, 0.1), (0.05, None)])
def test_error_vs_time_optional_thresholds_and_single_sample(tmp_path, thresholds):
    out = plot_error_vs_time(tmp_path / "e.png", [0.0], [0.1], [0.2], thresholds)
    assert _pixels(out).var() > 0


@pytest.mark.parametrize("field,kwargs", [
    ("t", {"t": np.zeros((5, 1))}),
    ("t", {"t": []}),
    ("t", {"t": [0.0, 2.0, 1.0, 3.0, 4.0]}),
    ("translation_error", {"translation_error": np.zeros(4)}),
    ("translation_error", {"translation_error": -np.ones(5)}),
    ("rotation_error", {"rotation_error": np.full(5, np.inf)}),
    ("thresholds", {"thresholds": (0.1,)}),
    (r"thresholds\[1\]", {"thresholds": (0.1, -1.0)}),
])
def test_error_vs_time_bad_input(tmp_path, field, kwargs):
    args = {"t": np.arange(5.0), "translation_error": np.ones(5), "rotation_error": np.ones(5),
            **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_error_vs_time(tmp_path / "e.png", **args)
    assert list(tmp_path.iterdir()) == []


def _broad_with_peak(peak=40.0):
    pts = grid_points(LO, HI, (25, 25))
    eid = np.exp(-np.sum((pts - [0.6, 0.4]) ** 2, axis=1) / 0.05).reshape(25, 25)
    eid[12, 15] = peak
    return eid


def test_eid_scaling_by_percentile_of_nonzero_cells():
    eid = _broad_with_peak()
    scaled = scaled_to_percentile(eid, 99.0)
    broad = np.delete(scaled.ravel(), 12 * 25 + 15)
    assert scaled[12, 15] > 10.0
    assert 0.9 < broad.max() < 1.1  # the broad part spans the colour range
    assert np.mean(scaled >= 1.0) < 0.02  # only the top cells saturate
    sparse = np.zeros((20, 20))
    sparse[0, :5] = [1.0, 2.0, 3.0, 4.0, 5.0]
    np.testing.assert_allclose(scaled_to_percentile(sparse, 99.0)[0, :5],
                               np.arange(1.0, 6.0) / 4.96)
    assert not scaled_to_percentile(sparse, 99.0)[1:].any()
    np.testing.assert_array_equal(scaled_to_percentile(np.zeros((3, 4)), 99.0), 0.0)


def test_sharp_eid_peak_leaves_the_rest_of_the_density_coloured(tmp_path):
    snaps = [{"t": 0.0, "eid": _broad_with_peak(), "belief_outlines": []}]
    px = _pixels(plot_localization_snapshots(tmp_path / "f.png", snaps, LO, HI, [],
                                             np.zeros((0, 2)), np.zeros(0)))
    panel = px[:, : int(0.7 * px.shape[1])]  # left of the colour bar
    orange = (panel[..., 0] > 200) & (panel[..., 2] < 80) & (panel[..., 1] < 160)
    # Scaled by the maximum, only the peak cell would be orange (about 60 pixels).
    assert orange.sum() > 2000
