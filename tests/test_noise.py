import numpy as np
import pytest

from ergoloc.noise import contact_gain, contact_probability, evidence_ratio, reading_probability


@pytest.mark.parametrize("fp, fn", [(0.0, 0.0), (0.05, 0.2), (0.3, 0.0), (0.0, 0.4)])
def test_reading_probability_maps_0_and_1_to_the_rates_and_inverts(fp, fn):
    p = np.linspace(0.0, 1.0, 11)
    r = reading_probability(p, fp, fn)
    assert r[0] == pytest.approx(fp) and r[-1] == pytest.approx(1.0 - fn)
    np.testing.assert_allclose(np.diff(r), contact_gain(fp, fn) * 0.1)
    np.testing.assert_allclose(contact_probability(r, fp, fn), p, atol=1e-12)


def test_the_inverse_is_not_clipped():
    assert contact_probability(0.01, 0.05, 0.2) == pytest.approx(-0.04 / 0.75)
    assert contact_probability(0.9, 0.05, 0.2) == pytest.approx(0.85 / 0.75)


def test_the_evidence_ratio_weighs_a_contact_against_a_free_reading():
    fp, fn = 0.05, 0.2
    assert evidence_ratio(fp, fn) == pytest.approx(np.log(0.8 / 0.05) / np.log(0.95 / 0.2))
    assert evidence_ratio(0.01, 0.0) == pytest.approx(np.log(0.999 / 0.01) / np.log(0.99 / 1e-3))
