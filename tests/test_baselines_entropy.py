import numpy as np
import pytest

from ergoloc.baselines.entropy import prediction_entropy
from ergoloc.noise import binary_entropy, mutual_information

LN2 = np.log(2.0)


def test_binary_entropy_values_and_endpoints():
    h = binary_entropy(np.array([0.0, 0.5, 1.0, 0.1]))
    expected_01 = -(0.1 * np.log(0.1) + 0.9 * np.log(0.9))
    np.testing.assert_allclose(h, [0.0, LN2, 0.0, expected_01])
    assert np.all(np.isfinite(h))


def test_prediction_entropy_is_largest_at_one_half():
    p = np.linspace(0.0, 1.0, 101)
    h = prediction_entropy(p)
    assert p[np.argmax(h)] == pytest.approx(0.5)
    assert h.max() == pytest.approx(LN2)
    np.testing.assert_allclose(h, h[::-1], atol=1e-15)


def test_mutual_information_is_zero_when_all_particles_agree():
    p = np.tile(np.array([0.0, 0.3, 0.7, 1.0]), (5, 1))
    w = np.array([0.1, 0.2, 0.3, 0.2, 0.2])
    np.testing.assert_allclose(mutual_information(p, w), 0.0, atol=1e-15)


def test_mutual_information_of_two_certain_opposite_particles_is_ln2():
    p = np.array([[0.0], [1.0]])
    np.testing.assert_allclose(mutual_information(p, np.array([1.0, 1.0])), [LN2])


def test_mutual_information_is_non_negative_and_bounded():
    rng = np.random.default_rng(3)
    p = rng.random((50, 300)) ** 3
    p[:, :10] = rng.integers(0, 2, (50, 10))
    mi = mutual_information(p, rng.random(50))
    assert np.all(mi >= 0.0) and np.all(mi <= LN2 + 1e-12)


def test_mutual_information_matches_brute_force_entropy_reduction():
    # Discrete belief over 4 values of theta; reading y at 3 points.
    prior = np.array([0.1, 0.4, 0.3, 0.2])
    p = np.array([[0.9, 0.2, 0.5], [0.1, 0.2, 0.0], [0.6, 0.7, 1.0], [0.3, 0.2, 0.25]])

    def entropy(dist):
        dist = dist[dist > 0]
        return -np.sum(dist * np.log(dist))

    expected = []
    for j in range(p.shape[1]):
        reduction = entropy(prior)
        for lik in (p[:, j], 1.0 - p[:, j]):
            evidence = np.sum(prior * lik)
            if evidence > 0:
                reduction -= evidence * entropy(prior * lik / evidence)
        expected.append(reduction)
    np.testing.assert_allclose(mutual_information(p, 10.0 * prior), expected, atol=1e-12)


@pytest.mark.parametrize(
    ("p", "w", "field"),
    [
        (np.full((2, 3), 1.5), np.ones(2), "p"),
        (np.full(3, 0.5), np.ones(3), "p"),
        (np.full((2, 3), np.nan), np.ones(2), "p"),
        (np.full((2, 3), 0.5), np.ones(3), "weights"),
        (np.full((2, 3), 0.5), np.array([1.0, -1.0]), "weights"),
        (np.full((2, 3), 0.5), np.zeros(2), "weights"),
    ],
)
def test_bad_inputs_raise(p, w, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        mutual_information(p, w)


def test_prediction_entropy_rejects_bad_probabilities():
    with pytest.raises(ValueError, match="^p:"):
        prediction_entropy(np.array([0.2, -0.1]))
    with pytest.raises(ValueError, match="^p:"):
        prediction_entropy(np.full((2, 2), 0.5))
