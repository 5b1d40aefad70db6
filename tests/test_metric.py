import numpy as np
import pytest

from ergoloc.ergodic import CosineBasis, TrajectoryStatistics, ergodic_metric, metric_gradient

BASIS = CosineBasis([0.0, -0.5], [2.0, 0.5], 6)


def test_metric_value_scale_and_zero():
    ck, phik, lam = np.array([1.0, 0.5]), np.array([0.5, 0.0]), np.array([1.0, 0.25])
    assert ergodic_metric(ck, phik, lam) == pytest.approx(0.25 + 0.0625)
    assert ergodic_metric(ck, phik, lam, q=4.0) == pytest.approx(4 * 0.3125)
    assert ergodic_metric(ck, ck, lam) == 0.0
    with pytest.raises(ValueError, match="^ck:"):
        ergodic_metric(ck, phik[:1], lam)
    with pytest.raises(ValueError, match="^q:"):
        ergodic_metric(ck, phik, lam, q=0.0)


def test_metric_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    traj = BASIS.lower + rng.random((40, 2)) * (BASIS.upper - BASIS.lower)
    phik = BASIS.coefficients_from_samples(rng.random((200, 2)) * [2.0, 1.0] + [0, -0.5])

    def metric(points):
        return ergodic_metric(BASIS.evaluate(points).mean(axis=0), phik, BASIS.lambda_k, q=3.0)

    ck = BASIS.evaluate(traj).mean(axis=0)
    j, eps = 17, 1e-6
    grad = metric_gradient(BASIS, ck, phik, traj[j], weight=1 / 40, q=3.0)
    fd = []
    for d in range(2):
        plus, minus = traj.copy(), traj.copy()
        plus[j, d] += eps
        minus[j, d] -= eps
        fd.append((metric(plus) - metric(minus)) / (2 * eps))
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-12)
    assert metric_gradient(BASIS, ck, phik, traj[:3], weight=1 / 40).shape == (3, 2)


def test_incremental_coefficients_equal_the_batch_average():
    rng = np.random.default_rng(1)
    pts = BASIS.lower + rng.random((300, 2)) * (BASIS.upper - BASIS.lower)
    dts = rng.uniform(0.05, 0.15, 300)
    stats = TrajectoryStatistics(BASIS)
    for p, dt in zip(pts, dts, strict=True):
        stats.add(p, dt)
    np.testing.assert_allclose(stats.ck, dts @ BASIS.evaluate(pts) / dts.sum(), atol=1e-13)
    assert stats.duration == pytest.approx(dts.sum())
    assert stats.n_samples == 300


def test_windowed_coefficients_equal_the_batch_average_of_the_window():
    rng = np.random.default_rng(2)
    pts = BASIS.lower + rng.random((500, 2)) * (BASIS.upper - BASIS.lower)
    stats = TrajectoryStatistics(BASIS, window=3.0)
    for i, p in enumerate(pts):
        stats.add(p, 0.1)
        if i in (10, 250, 499):
            last = pts[max(0, i - 29): i + 1]
            np.testing.assert_allclose(stats.ck, BASIS.evaluate(last).mean(axis=0), atol=1e-12)
            assert stats.n_samples == len(last)


def test_window_shorter_than_a_sample_keeps_the_newest():
    stats = TrajectoryStatistics(BASIS, window=0.05)
    stats.add([0.1, 0.1], 0.1)
    stats.add([1.9, 0.4], 0.1)
    np.testing.assert_allclose(stats.ck, BASIS.evaluate([1.9, 0.4])[0], atol=1e-13)


def test_statistics_degenerate_cases():
    stats = TrajectoryStatistics(BASIS)
    with pytest.raises(RuntimeError, match="^ck:"):
        _ = stats.ck
    with pytest.raises(ValueError, match="^dt:"):
        stats.add([0.5, 0.0], 0.0)
    with pytest.raises(ValueError, match="^window:"):
        TrajectoryStatistics(BASIS, window=-1.0)
    stats.add([0.5, 0.0], 0.1)
    stats.reset()
    assert stats.n_samples == 0 and stats.duration == 0.0
