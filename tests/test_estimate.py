"""Point estimates of a weighted SE(2) particle set: the mean, the mean of the heaviest mode,
and the mean unless the history contradicts it."""

import numpy as np
import pytest

from ergoloc.localization.estimate import (
    mode_estimate,
    mode_labels,
    supported_estimate,
    weighted_estimate,
)

WINDOW = (0.05, 0.1)


def _cloud(rng, centre, n, spread=(0.005, 0.01)):
    return np.column_stack([rng.normal(centre[0], spread[0], n),
                            rng.normal(centre[1], spread[0], n),
                            rng.normal(centre[2], spread[1], n)])


def test_a_compact_belief_gives_the_plain_mean():
    rng = np.random.default_rng(0)
    th = _cloud(rng, (0.5, 0.4, 1.0), 500)
    w = rng.uniform(0.5, 1.0, 500)
    w /= w.sum()
    for got, expected in zip(mode_estimate(th, w, WINDOW), weighted_estimate(th, w),
                             strict=True):
        np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("angle", [1.0, np.pi - 0.005])
def test_two_modes_give_the_heavier_one(angle):
    rng = np.random.default_rng(1)
    heavy = _cloud(rng, (0.5, 0.5, angle), 600)
    light = _cloud(rng, (0.6, 0.4, angle - np.pi), 400)
    th = np.vstack([heavy, light])
    w = np.full(1000, 1e-3)
    mean, cov = mode_estimate(th, w, WINDOW)
    # The plain mean lies between the modes; the mode estimate is the heavy mode mean
    # (its angle straddles the +-pi seam in the second case).
    assert np.linalg.norm(weighted_estimate(th, w)[0][:2] - heavy[:, :2].mean(axis=0)) > 0.03
    np.testing.assert_allclose(mean[:2], heavy[:, :2].mean(axis=0), atol=1e-12)
    d = np.angle(np.exp(1j * (heavy[:, 2] - angle))).mean()
    assert abs(np.angle(np.exp(1j * (mean[2] - angle - d)))) < 1e-6
    # The covariance still reports the other mode: about 0.4 * pi^2 in the angle.
    assert cov[2, 2] == pytest.approx(0.4 * np.pi ** 2, rel=0.05)


def test_weight_decides_not_count():
    rng = np.random.default_rng(2)
    many = _cloud(rng, (0.3, 0.3, 0.0), 900)
    few = _cloud(rng, (0.7, 0.7, 2.0), 100)
    th = np.vstack([many, few])
    w = np.r_[np.full(900, 0.2 / 900), np.full(100, 0.8 / 100)]
    mean, _ = mode_estimate(th, w, WINDOW)
    np.testing.assert_allclose(mean[:2], few[:, :2].mean(axis=0), atol=1e-12)


def test_a_single_particle_is_its_own_estimate():
    th = np.array([[0.2, 0.3, -3.0]])
    mean, cov = mode_estimate(th, np.ones(1), WINDOW)
    np.testing.assert_allclose(mean, th[0])
    np.testing.assert_array_equal(cov, np.zeros((3, 3)))


def test_mode_labels_finds_modes_heaviest_first_and_a_remainder():
    rng = np.random.default_rng(3)
    heavy = np.array([0.3, 0.3, 1.0]) + rng.normal(scale=0.005, size=(50, 3))
    light = np.array([0.7, 0.6, -2.0]) + rng.normal(scale=0.005, size=(30, 3))
    spread = np.c_[rng.uniform(0, 1, (20, 2)), rng.uniform(-np.pi, np.pi, 20)]
    particles = np.vstack([heavy, light, spread])
    weights = np.r_[np.full(50, 0.5 / 50), np.full(30, 0.3 / 30), np.full(20, 0.2 / 20)]
    labels = mode_labels(particles, weights, (0.05, 0.1), min_share=0.05, max_modes=8)
    assert np.all(labels[:50] == 0) and np.all(labels[50:80] == 1)
    assert np.all(labels[80:] == 2)
    capped = mode_labels(particles, weights, (0.05, 0.1), min_share=0.05, max_modes=1)
    assert np.all(capped[:50] == 0) and np.all(capped[50:] == 1)


def test_mode_labels_of_a_diffuse_belief_is_one_remainder():
    rng = np.random.default_rng(4)
    particles = np.c_[rng.uniform(0, 1, (200, 2)), rng.uniform(-np.pi, np.pi, 200)]
    labels = mode_labels(particles, np.full(200, 1 / 200), (0.05, 0.1), min_share=0.05,
                         max_modes=8)
    assert np.all(labels == 0)


def _quadratic_score(centre, scale=1000.0):
    """A history log-likelihood peaked at ``centre``: ``-scale |theta - centre|^2``."""
    def score(poses):
        d = np.asarray(poses) - np.asarray(centre)
        d[:, 2] = np.angle(np.exp(1j * d[:, 2]))
        return -scale * np.sum(d * d, axis=1)
    return score


def _split_belief(rng):
    left = _cloud(rng, (0.3, 0.5, 0.2), 500)
    right = _cloud(rng, (0.7, 0.5, 0.2), 500)
    return np.vstack([left, right]), np.full(1000, 1e-3), left, right


def test_a_split_mean_the_history_contradicts_gives_way_to_the_better_mode():
    rng = np.random.default_rng(3)
    th, w, _, right = _split_belief(rng)
    score = _quadratic_score((0.7, 0.5, 0.2))
    est, cov = supported_estimate(th, w, score(th), score, WINDOW, 3.0)
    # The mean (x = 0.5) scores -40 nats; the right mode's window mean about 0.
    mean = weighted_estimate(th, w)[0]
    assert score(mean[None])[0] < -30
    np.testing.assert_allclose(est[:2], right[:, :2].mean(axis=0), atol=1e-3)
    assert abs(est[2] - 0.2) < 0.01
    # The covariance is about the estimate and still holds the other mode's spread.
    assert cov[0, 0] == pytest.approx(0.5 * 0.4 ** 2, rel=0.05)


def test_the_mean_stands_within_the_margin_and_without_a_margin():
    rng = np.random.default_rng(4)
    th, w, _, _ = _split_belief(rng)
    mean, cov = weighted_estimate(th, w)
    flat = _quadratic_score((0.7, 0.5, 0.2), scale=10.0)   # the mean only 0.4 nats worse
    for score, margin in ((flat, 3.0), (_quadratic_score((0.7, 0.5, 0.2)), np.inf)):
        got = supported_estimate(th, w, score(th), score, WINDOW, margin)
        np.testing.assert_array_equal(got[0], mean)
        np.testing.assert_array_equal(got[1], cov)


def test_no_reading_yet_keeps_the_mean():
    rng = np.random.default_rng(5)
    th, w, _, _ = _split_belief(rng)
    def empty_history(poses):
        return np.zeros(len(poses))
    got, _ = supported_estimate(th, w, np.zeros(1000), empty_history, WINDOW, 3.0)
    np.testing.assert_array_equal(got, weighted_estimate(th, w)[0])


def test_an_extra_pose_no_particle_reached_can_be_the_estimate():
    rng = np.random.default_rng(6)
    th = _cloud(rng, (0.3, 0.5, 0.2), 1000)
    w = np.full(1000, 1e-3)
    optimum = np.array([0.62, 0.41, -1.0])
    score = _quadratic_score(optimum)
    est, _ = supported_estimate(th, w, score(th), score, WINDOW, 3.0, extra=(optimum,))
    np.testing.assert_array_equal(est, optimum)
