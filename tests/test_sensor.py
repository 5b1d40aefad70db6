import numpy as np
import pytest

from ergoloc.world.environment import Environment
from ergoloc.world.sensor import ContactSensor
from ergoloc.world.shapes import Circle

ENV = Environment([Circle([0.5, 0.5], 0.3)])


def _points(n, seed):
    return np.random.default_rng(seed).random((n, 2))


def test_noise_free_reading_is_overlap():
    pts = _points(2000, 0)
    readings = ContactSensor().read(ENV, pts, np.random.default_rng(1))
    assert readings.dtype.kind == "i" and readings.shape == (2000,)
    np.testing.assert_array_equal(readings, ENV.contains(pts).astype(int))


@pytest.mark.parametrize("fp, fn", [(0.1, 0.2), (0.02, 0.0), (0.0, 0.35)])
def test_noise_rates_are_statistically_right(fp, fn):
    n = 200_000
    truth = np.arange(n) % 2  # half contacts
    readings = ContactSensor(false_positive=fp, false_negative=fn).corrupt(
        truth, np.random.default_rng(2))
    for rate, observed, count in ((fp, readings[truth == 0].mean(), n // 2),
                                  (fn, 1.0 - readings[truth == 1].mean(), n // 2)):
        sd = np.sqrt(max(rate * (1 - rate), 1e-12) / count)
        assert abs(observed - rate) <= 4 * sd


def test_reading_likelihood_formula_and_frequency():
    sensor = ContactSensor(false_positive=0.05, false_negative=0.15)
    p = np.array([0.0, 0.25, 1.0])
    np.testing.assert_allclose(sensor.reading_likelihood(p), 0.05 + 0.8 * p)
    assert sensor.reading_likelihood(0.5).shape == ()
    # Empirical frequency of y = 1 over points with a known contact fraction.
    pts = _points(100_000, 3)
    readings = sensor.read(ENV, pts, np.random.default_rng(4))
    frac = ENV.contains(pts).mean()
    expected = sensor.reading_likelihood(frac)
    assert abs(readings.mean() - expected) <= 4 * np.sqrt(expected * (1 - expected) / len(pts))


def test_readings_reproducible_and_common_random_numbers():
    pts = _points(5000, 5)
    noisy = ContactSensor(false_positive=0.1, false_negative=0.1)
    a = noisy.read(ENV, pts, np.random.default_rng(6))
    b = noisy.read(ENV, pts, np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, noisy.read(ENV, pts, np.random.default_rng(7)))
    # Same draws at every noise level: a noisier sensor flips a superset of readings.
    noisier = ContactSensor(false_positive=0.2, false_negative=0.2)
    truth = ENV.contains(pts).astype(int)
    c = noisier.read(ENV, pts, np.random.default_rng(6))
    assert np.all((a != truth) <= (c != truth))


def test_period():
    assert ContactSensor(rate_hz=50.0).period == pytest.approx(0.02)


@pytest.mark.parametrize("kwargs, message", [
    ({"mode": "sonar"}, "^mode: must be one of overlap, collision"),
    ({"rate_hz": 0.0}, "^rate_hz: must be > 0"),
    ({"rate_hz": np.inf}, "^rate_hz: must be > 0"),
    ({"false_positive": -0.1}, r"^false_positive: must be in \[0, 1\)"),
    ({"false_negative": 1.5}, r"^false_negative: must be in \[0, 1\)"),
    ({"false_negative": 1.0}, r"^false_negative: must be in \[0, 1\)"),
    ({"false_negative": np.nan}, r"^false_negative: must be in \[0, 1\)"),
    ({"false_positive": 0.5, "false_negative": 0.5}, "^false_positive: must be < 1 - false_neg"),
])
def test_bad_parameters_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ContactSensor(**kwargs)


def test_collision_mode_needs_a_physics_backend():
    sensor = ContactSensor(mode="collision", false_negative=0.5)
    with pytest.raises(ValueError, match="^mode: geometric readings exist for 'overlap' only"):
        sensor.read(ENV, _points(3, 8), np.random.default_rng(0))
    # The noise model still applies to collisions reported by a backend.
    out = sensor.corrupt(np.ones(1000, dtype=bool), np.random.default_rng(0))
    assert 0.4 < out.mean() < 0.6


@pytest.mark.parametrize("call, message", [
    (lambda s: s.reading_likelihood([0.2, 1.2]), r"^p_contact: must be probabilities"),
    (lambda s: s.corrupt([0, 2, 1], np.random.default_rng(0)), "^truth:"),
    (lambda s: s.corrupt(np.zeros((2, 2)), np.random.default_rng(0)), "^truth:"),
])
def test_bad_arguments_raise(call, message):
    with pytest.raises(ValueError, match=message):
        call(ContactSensor())
