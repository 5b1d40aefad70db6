import numpy as np
import pytest

from ergoloc.localization.history import MeasurementHistory
from ergoloc.localization.likelihood import ContactLikelihood
from ergoloc.localization.measurement import check_model, model_gradient
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.world.transform import apply, inverse


@pytest.fixture(scope="module")
def model():
    return SmoothDiscsModel([[0.3, 0.35], [0.7, 0.6]], [0.15, 0.1], 0.02, shape=(24, 24))


def test_synthetic_gradient_matches_finite_differences(model):
    rng = np.random.default_rng(0)
    pts = 0.1 + 0.8 * rng.random((30, 2))
    grad = model.contact_likelihood_gradient(pts)
    h = 1e-6
    for d in range(2):
        e = np.zeros(2)
        e[d] = h
        fd = (model.contact_likelihood(pts + e) - model.contact_likelihood(pts - e)) / (2 * h)
        np.testing.assert_allclose(grad[:, d], fd, atol=1e-6)


def test_prob_contact_folds_in_noise_rates(model):
    fp, fn = 0.05, 0.2
    lik = ContactLikelihood(model, false_positive=fp, false_negative=fn, eps=1e-3)
    rng = np.random.default_rng(1)
    theta = np.column_stack([0.4 + 0.2 * rng.random(4), 0.4 + 0.2 * rng.random(4),
                             rng.uniform(-np.pi, np.pi, 4)])
    pts = rng.random((7, 2))
    out = lik.prob_contact(theta, pts)
    assert out.shape == (4, 7)
    for i in range(4):
        p = model.contact_likelihood(inverse(theta[i], pts, model.centre))
        np.testing.assert_allclose(out[i], np.clip(fp + (1 - fp - fn) * p, 1e-3, 1 - 1e-3))


def test_contact_at_the_moved_object_is_likely(model):
    lik = ContactLikelihood(model)
    theta = np.array([[0.8, 0.2, 1.0]])
    on_object = apply(theta[0], model.centres[:1], model.centre)
    assert lik.prob_contact(theta, on_object)[0, 0] == pytest.approx(1 - 1e-3)


def test_outside_domain_is_free_space(model):
    lik = ContactLikelihood(model, false_positive=0.1, eps=1e-3)
    far = np.array([[5.0, 5.0], [-3.0, 0.5]])
    np.testing.assert_allclose(lik.prob_contact(np.zeros((2, 3)), far), 0.1)
    noiseless = ContactLikelihood(model, eps=1e-4)
    np.testing.assert_allclose(noiseless.prob_contact(np.zeros((1, 3)), far), 1e-4)


def test_model_values_outside_domain_are_ignored():
    class Leaky(SmoothDiscsModel):
        def contact_likelihood(self, points):
            return np.ones(len(points))

        def contact_likelihood_gradient(self, points):
            return np.ones((len(points), 2))

    leaky = Leaky([[0.5, 0.5]], [0.1], 0.01, shape=(4, 4))
    p, grad = model_gradient(leaky, np.array([[0.5, 0.5], [2.0, 0.5]]))
    np.testing.assert_array_equal(p, [1.0, 0.0])
    np.testing.assert_array_equal(grad, [[1.0, 1.0], [0.0, 0.0]])


def test_log_prob_is_clipped_and_sums_to_log_likelihood(model):
    eps = 1e-3
    lik = ContactLikelihood(model, eps=eps)
    rng = np.random.default_rng(2)
    theta = np.column_stack([rng.random((5, 2)), rng.uniform(-np.pi, np.pi, 5)])
    pts = rng.random((40, 2))
    y = rng.integers(0, 2, 40)
    lp = lik.log_prob(theta, pts, y)
    assert np.all(lp >= np.log(eps) - 1e-12) and np.all(lp <= np.log(1 - eps) + 1e-12)
    p1 = lik.prob_contact(theta, pts)
    np.testing.assert_allclose(lp, np.log(np.where(y == 1, p1, 1 - p1)))
    np.testing.assert_allclose(lik.log_likelihood(theta, pts, y), lp.sum(axis=1))
    counts = rng.integers(0, 4, 40)
    np.testing.assert_allclose(lik.log_likelihood(theta, pts, y, counts), lp @ counts)


def test_blocked_evaluation_matches_single_block(model):
    rng = np.random.default_rng(3)
    theta = np.column_stack([rng.random((9, 2)), rng.uniform(-np.pi, np.pi, 9)])
    pts = rng.random((13, 2))
    y = rng.integers(0, 2, 13)
    big = ContactLikelihood(model, max_block=10_000)
    small = ContactLikelihood(model, max_block=5)
    np.testing.assert_allclose(small.log_likelihood(theta, pts, y),
                               big.log_likelihood(theta, pts, y), rtol=1e-12)
    np.testing.assert_allclose(small.log_prob(theta, pts, y), big.log_prob(theta, pts, y))


def test_empty_batch(model):
    lik = ContactLikelihood(model)
    theta = np.zeros((3, 3))
    np.testing.assert_array_equal(lik.log_likelihood(theta, np.zeros((0, 2)), []), 0.0)
    assert lik.log_prob(theta, np.zeros((0, 2)), []).shape == (3, 0)


@pytest.mark.parametrize("kwargs,field", [
    (dict(false_positive=-0.1), "false_positive"),
    (dict(false_negative=1.0), "false_negative"),
    (dict(false_positive=0.6, false_negative=0.5), "false_positive"),
    (dict(eps=0.0), "eps"),
    (dict(eps=0.5), "eps"),
    (dict(max_block=0), "max_block"),
])
def test_bad_parameters(model, kwargs, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        ContactLikelihood(model, **kwargs)


def test_bad_inputs(model):
    lik = ContactLikelihood(model)
    with pytest.raises(ValueError, match="^theta:"):
        lik.prob_contact(np.zeros(3), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="^points:"):
        lik.prob_contact(np.zeros((1, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="^readings:"):
        lik.log_prob(np.zeros((1, 3)), np.zeros((2, 2)), [0, 2])
    with pytest.raises(ValueError, match="^readings:"):
        lik.log_prob(np.zeros((1, 3)), np.zeros((2, 2)), [0])
    with pytest.raises(ValueError, match="^counts:"):
        lik.log_likelihood(np.zeros((1, 3)), np.zeros((2, 2)), [0, 1], [1, -1])


def test_check_model_rejects_incomplete_models(model):
    class NoGrid:
        lower, upper, centre = np.zeros(2), np.ones(2), np.full(2, 0.5)

        def contact_likelihood(self, points):
            return np.zeros(len(points))

        def contact_likelihood_gradient(self, points):
            return np.zeros((len(points), 2))

    class NoGradient(NoGrid):
        contact_likelihood_gradient = None

    class BadBox(NoGrid):
        upper = np.zeros(2)

    with pytest.raises(ValueError, match="^model:.*contact_likelihood_gradient"):
        ContactLikelihood(NoGradient())
    with pytest.raises(ValueError, match="^model: lower must be < upper"):
        ContactLikelihood(BadBox())
    with pytest.raises(ValueError, match="^model: values"):
        check_model(NoGrid(), need_grid=True)
    check_model(NoGrid())
    check_model(model, need_grid=True)


# --------------------------------------------------------------------- history


def test_history_with_tiny_cells_matches_raw_sum(model):
    rng = np.random.default_rng(4)
    pts = rng.random((300, 2))
    y = rng.integers(0, 2, 300)
    lik = ContactLikelihood(model)
    theta = np.column_stack([0.3 + 0.4 * rng.random((6, 2)), rng.uniform(-np.pi, np.pi, 6)])
    raw = lik.log_likelihood(theta, pts, y)
    hist = MeasurementHistory(cell_size=1e-9)
    for k in range(0, 300, 7):
        hist.add(pts[k:k + 7], y[k:k + 7])
    assert len(hist) == 300 and hist.n_readings == 300
    compact = lik.log_likelihood(theta, hist.points, hist.readings, hist.counts)
    np.testing.assert_allclose(compact, raw, atol=1e-6)


def test_history_merges_readings_per_cell_and_value():
    hist = MeasurementHistory(cell_size=0.1)
    snapped = hist.add([[0.01, 0.02], [0.05, 0.09], [0.05, 0.09], [0.31, 0.0]], [0, 0, 1, 0])
    np.testing.assert_allclose(snapped, [[0.05, 0.05], [0.05, 0.05], [0.05, 0.05], [0.35, 0.05]])
    hist.add([[0.02, 0.03]], [1])
    assert len(hist) == 3 and hist.n_readings == 5
    np.testing.assert_array_equal(hist.counts, [2, 2, 1])
    np.testing.assert_array_equal(hist.readings, [False, True, False])


def test_history_compaction_equals_sum_over_snapped_readings(model):
    rng = np.random.default_rng(5)
    pts = rng.random((500, 2))
    y = (rng.random(500) < 0.3).astype(int)
    hist = MeasurementHistory(cell_size=0.05)
    snapped = hist.add(pts, y)
    assert len(hist) < 500
    assert np.all(np.abs(snapped - pts) <= 0.025 + 1e-12)
    lik = ContactLikelihood(model)
    theta = np.array([[0.5, 0.5, 0.3], [0.4, 0.6, -2.0]])
    np.testing.assert_allclose(lik.log_likelihood(theta, hist.points, hist.readings, hist.counts),
                               lik.log_likelihood(theta, snapped, y), rtol=1e-10)


def test_history_zero_cell_keeps_exact_positions_and_merges_duplicates():
    hist = MeasurementHistory(cell_size=0.0)
    snapped = hist.add([[0.123, 0.456], [0.123, 0.456], [0.1230001, 0.456]], [1, 1, 1])
    np.testing.assert_array_equal(snapped[2], [0.1230001, 0.456])
    np.testing.assert_array_equal(hist.counts, [2, 1])


def test_history_grows_beyond_initial_capacity():
    hist = MeasurementHistory(cell_size=0.0)
    for k in range(5):
        hist.add(np.arange(20)[:, None] * [1.0, 0.0] + [0.0, k], np.zeros(20))
    assert len(hist) == 100
    np.testing.assert_array_equal(hist.points[-1], [19.0, 4.0])


@pytest.mark.parametrize("cell", [-1.0, np.nan, np.inf])
def test_history_bad_cell(cell):
    with pytest.raises(ValueError, match="^cell_size:"):
        MeasurementHistory(cell)


def test_history_rejects_non_finite_points():
    with pytest.raises(ValueError, match="^points:"):
        MeasurementHistory(0.1).add([[np.nan, 0.0]], [0])


def test_history_decorrelation_counts_one_reading_per_value_and_cell():
    hist = MeasurementHistory(cell_size=0.001, decorrelation=0.1)
    # A robot dwelling at one spot: 50 contacts and 50 free readings within 1 cm.
    rng = np.random.default_rng(0)
    pts = 0.42 + 0.01 * rng.random((100, 2))
    y = np.r_[np.ones(50), np.zeros(50)]
    snapped, counted = hist.add_counted(pts, y)
    assert counted.sum() == 2 and counted[0] and counted[50]
    assert len(hist) == 2 and hist.n_readings == 100
    np.testing.assert_array_equal(hist.counts, [1, 1])
    # A reading in a new cell counts again; one in a seen cell does not, in a later batch too.
    _, counted = hist.add_counted([[0.65, 0.42], [0.43, 0.43]], [1, 1])
    np.testing.assert_array_equal(counted, [True, False])
    # Stored positions stay the fine snapped ones, not the decorrelation cell's centre.
    assert np.all(np.abs(snapped - pts) <= 0.0005 + 1e-12)


@pytest.mark.parametrize("bad", [0.0, -0.1, np.inf])
def test_history_bad_decorrelation(bad):
    with pytest.raises(ValueError, match="^decorrelation:"):
        MeasurementHistory(0.001, decorrelation=bad)
