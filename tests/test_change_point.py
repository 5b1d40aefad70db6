"""Change points: the filter notices a moved environment, recovers, and is inert otherwise."""

import math

import numpy as np
import pytest

from ergoloc.localization.change_point import ChangeDetector
from ergoloc.localization.estimate import mode_estimate
from ergoloc.localization.filter_settings import FilterSettings
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.particle_filter import ParticleFilter
from ergoloc.localization.synthetic import SmoothDiscsModel, sweep_path, true_readings
from ergoloc.models import GridModel
from ergoloc.world.transform import wrap_angle

LOWER, UPPER = [0.0, 0.0, -np.pi], [1.2, 1.2, np.pi]
BEFORE = np.array([0.55, 0.6, 0.4])
AFTER = np.array([0.7, 0.5, -2.0])
JUMP = 1200  # readings before the move (60 s at 20 Hz)


@pytest.fixture(scope="module")
def model():
    discs = SmoothDiscsModel([[0.3, 0.35], [0.68, 0.62], [0.7, 0.25]], [0.14, 0.09, 0.05], 0.01)
    return GridModel.from_estimator(discs, [0, 0], [1, 1], (32, 32))


def path(n):
    return sweep_path(n, centre=(0.6, 0.6), amplitude=(0.57, 0.57))


def run(model, n, jump=None, batch=4, **settings):
    """A filter fed ``n`` readings along the path, the world at BEFORE then (from reading
    ``jump``) at AFTER."""
    x = path(n)
    y = true_readings(model, BEFORE, x)
    if jump is not None:
        y[jump:] = true_readings(model, AFTER, x[jump:])
    pf = ParticleFilter(ContactLikelihood(model, false_positive=0.01, false_negative=0.05),
                        LOWER, UPPER, 300, rng=np.random.default_rng(7), **settings)
    for k in range(0, n, batch):
        pf.update(x[k:k + batch], y[k:k + batch])
    return pf


def errors(theta, truth):
    return np.linalg.norm(theta[:2] - truth[:2]), abs(wrap_angle(theta[2] - truth[2]))


def test_a_jump_is_noticed_and_the_filter_converges_to_the_new_pose(model):
    pf = run(model, JUMP + 1200, jump=JUMP)
    assert len(pf.change_points) == 1
    # The change is placed near the reading at which the world moved, and the history
    # now holds the readings since then only.
    assert JUMP - 40 <= pf.segment_start <= JUMP + 200
    assert pf.history.n_readings == JUMP + 1200 - pf.segment_start
    mode = mode_estimate(pf.particles, pf.weights, pf.settings.estimate_window)[0]
    trans, rot = errors(mode, AFTER)
    assert trans < 0.03 and rot < math.radians(3.0)
    d = pf.diagnostics()
    assert d["change_points"] == pf.change_points and d["change_tests"] >= 10


def test_without_a_jump_the_detector_changes_nothing(model):
    """The tests run but declare nothing, and the particles are bit for bit those of a
    filter that never tests."""
    tested, plain = run(model, 1600), run(model, 1600, change_rate=0.0)
    assert tested.change_points == [] and tested.diagnostics()["change_tests"] >= 10
    assert plain.detector is None and plain.diagnostics()["change_tests"] == 0
    np.testing.assert_array_equal(tested.particles, plain.particles)
    np.testing.assert_array_equal(tested.log_weights, plain.log_weights)
    assert tested.segment_start == 0
    mode = mode_estimate(tested.particles, tested.weights, tested.settings.estimate_window)[0]
    assert errors(mode, BEFORE)[0] < 0.03


def test_detector_timing_and_restart(model):
    lik = ContactLikelihood(model, false_positive=0.01, false_negative=0.05)
    search = run(model, 4).moves["global"].search
    det = ChangeDetector(search, 1e-8, window=200, period=50, cell_size=0.0,
                         decorrelation=None)
    assert det.threshold == pytest.approx(-math.log(1e-8))
    x = path(400)
    y = np.r_[true_readings(model, BEFORE, x[:250]), true_readings(model, AFTER, x[250:])]
    det.add(x[:10], y[:10])
    assert not det.due(False) and not det.due(True)
    det.add(x[10:20], y[10:20])
    assert not det.due(False) and det.due(True)
    det.add(x[20:400], y[20:400])
    assert det.due(False) and det.n_readings == 400
    change = det.test(lik, BEFORE[None], BEFORE)
    assert change is not None and change.gap > det.threshold
    # Placed at the move or a little after it (never before: the readings of the old
    # pose would bias the new segment).
    assert 245 <= change.reading <= 300
    assert errors(change.theta, AFTER)[0] < 0.15
    kept_x, kept_y = det.restart(change.reading)
    assert len(kept_y) == 400 - change.reading
    np.testing.assert_array_equal(kept_x, x[change.reading:])
    assert not det.due(True)


@pytest.mark.parametrize(("field", "value", "message"), [
    ("change_rate", 1.0, r"^change_rate: must be in \[0, 1\), got 1.0$"),
    ("change_rate", -1e-3, r"^change_rate: must be in \[0, 1\)"),
    ("change_window", 0, r"^change_window: must be an integer >= 1"),
    ("change_period", 2.5, r"^change_period: must be an integer >= 1"),
])
def test_change_settings_are_validated(field, value, message):
    with pytest.raises(ValueError, match=message):
        FilterSettings(**{field: value})
