import numpy as np
import pytest
from PIL import Image

from ergoloc.viz import plot_comparison_fig6, plot_median_error_bands
from ergoloc.viz.comparison import median_and_quartiles

LO, HI = np.zeros(2), np.ones(2)


def _square(c, h=0.1):
    return np.array([[c[0] - h, c[1] - h], [c[0] + h, c[1] - h], [c[0] + h, c[1] + h],
                     [c[0] - h, c[1] + h]])


def _panels(names=("ergodic", "EER")):
    s = np.linspace(0.0, 10.0, 100)
    traj = np.stack([0.5 + 0.4 * np.sin(s), 0.5 + 0.4 * np.cos(1.3 * s)], axis=1)
    lik = np.zeros((20, 20))
    lik[4:8, 4:8] = 0.9
    objects = [_square((0.3, 0.3))]
    models, locs = {}, {}
    for i, name in enumerate(names):
        models[name] = {"likelihood": lik * (i + 1) / len(names),
                        "trajectory": traj[: 50 * (i + 1)], "outlines": objects,
                        "contacts": traj[::10]}
        belief = [[_square((0.6 + 0.02 * p, 0.6))] for p in range(5)]
        locs[name] = {"belief_outlines": belief, "true_outlines": [_square((0.6, 0.6))],
                      "trajectory": traj[:30], "eid": lik if i == 0 else None}
    return models, locs


def _pixels(path):
    with Image.open(path) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGB"), dtype=float)


@pytest.mark.parametrize("names", [("ergodic",), ("ergodic", "EER"), ("ergodic", "EER", "random")])
def test_fig6_any_number_of_controllers(tmp_path, names):
    models, locs = _panels(names)
    out = plot_comparison_fig6(tmp_path / "f6.png", models, locs, LO, HI, LO, HI, title="seed 0")
    px = _pixels(out)
    assert px.var() > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f6.png"]


def test_fig6_width_grows_with_controllers(tmp_path):
    widths = []
    for names in (("a",), ("a", "b", "c")):
        models, locs = _panels(names)
        widths.append(_pixels(plot_comparison_fig6(tmp_path / "f.png", models, locs, LO, HI,
                                                   LO, HI)).shape[1])
    assert widths[1] > 2 * widths[0]


def test_fig6_optional_keys_absent(tmp_path):
    models, locs = _panels()
    for m in models.values():
        del m["contacts"]
    for loc in locs.values():
        loc.pop("eid")
        loc["belief_alpha"] = 0.3
    assert _pixels(plot_comparison_fig6(tmp_path / "f.png", models, locs, LO, HI, LO, HI)).var() > 0


@pytest.mark.parametrize("field,change", [
    ("model_panels", lambda m, loc: ({}, loc)),
    ("localization_panels", lambda m, loc: (m, dict(reversed(list(loc.items()))))),
    ("localization_panels", lambda m, loc: (m, {"ergodic": loc["ergodic"]})),
    (r"model_panels\['EER'\]",
     lambda m, loc: ({**m, "EER": {"likelihood": np.zeros((2, 2))}}, loc)),
    (r"model_panels\['EER'\]\['likelihood'\]",
     lambda m, loc: ({**m, "EER": {**m["EER"], "likelihood": np.zeros(4)}}, loc)),
    (r"localization_panels\['ergodic'\]",
     lambda m, loc: (m, {**loc, "ergodic": {**loc["ergodic"], "colour": "red"}})),
    (r"localization_panels\['ergodic'\]\['trajectory'\]",
     lambda m, loc: (m, {**loc, "ergodic": {**loc["ergodic"], "trajectory": np.zeros((3, 3))}})),
])
def test_fig6_bad_panels(tmp_path, field, change):
    models, locs = change(*_panels())
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_comparison_fig6(tmp_path / "f.png", models, locs, LO, HI, LO, HI)
    assert list(tmp_path.iterdir()) == []


def test_fig6_bad_boxes(tmp_path):
    models, locs = _panels()
    with pytest.raises(ValueError, match=r"^search_upper: "):
        plot_comparison_fig6(tmp_path / "f.png", models, locs, LO, HI, LO, LO)
    with pytest.raises(ValueError, match=r"^lower: "):
        plot_comparison_fig6(tmp_path / "f.png", models, locs, [0.0], HI, LO, HI)
    assert list(tmp_path.iterdir()) == []


def test_median_and_quartiles_match_percentiles():
    errs = np.array([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0], [4.0, 40.0], [5.0, 50.0]])
    np.testing.assert_allclose(median_and_quartiles(errs), [[2.0, 20.0], [3.0, 30.0],
                                                            [4.0, 40.0]])
    one = np.array([[0.5, 0.25, 0.1]])
    np.testing.assert_allclose(median_and_quartiles(one), np.repeat(one, 3, axis=0))


def _metrics(n_trials=8, n_times=40):
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 20.0, n_times)
    metrics = {
        label: {c: scale * np.exp(-rate * t) * rng.lognormal(0.0, 0.3, (n_trials, 1))
                for c, rate in (("ergodic", 0.3), ("EER", 0.1))}
        for label, scale in (("translation error", 0.3), ("rotation error [rad]", 0.8))
    }
    return t, metrics


def test_median_error_bands_png(tmp_path):
    t, metrics = _metrics()
    out = plot_median_error_bands(tmp_path / "b.png", t, metrics,
                                  {"translation error": 0.05, "rotation error [rad]": 0.1})
    assert _pixels(out).var() > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.png"]


def test_median_error_bands_single_metric_single_trial(tmp_path):
    t, metrics = _metrics(n_trials=1)
    out = plot_median_error_bands(tmp_path / "b.png", t,
                                  {"translation error": metrics["translation error"]})
    assert _pixels(out).var() > 0


@pytest.mark.parametrize("field,kwargs", [
    ("metrics", {"metrics": {}}),
    (r"metrics\['translation error'\]", {"metrics": {"translation error": {}}}),
    (r"metrics\['translation error'\]\['ergodic'\]",
     {"metrics": {"translation error": {"ergodic": np.zeros((3, 7))}}}),
    (r"metrics\['translation error'\]\['ergodic'\]",
     {"metrics": {"translation error": {"ergodic": np.zeros(40)}}}),
    (r"metrics\['translation error'\]\['ergodic'\]",
     {"metrics": {"translation error": {"ergodic": np.full((2, 40), np.nan)}}}),
    ("thresholds", {"thresholds": {"heading": 0.1}}),
    (r"thresholds\['translation error'\]", {"thresholds": {"translation error": 0.0}}),
    ("t", {"t": np.zeros((40, 2))}),
])
def test_median_error_bands_bad_input(tmp_path, field, kwargs):
    t, metrics = _metrics()
    args = {"t": t, "metrics": metrics, **kwargs}
    with pytest.raises(ValueError, match=rf"^{field}: "):
        plot_median_error_bands(tmp_path / "b.png", **args)
    assert list(tmp_path.iterdir()) == []
