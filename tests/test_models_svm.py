"""SVM learner, Platt's sigmoid and the bounded training set."""

import numpy as np
import pytest
from scipy.optimize import minimize

from ergoloc.grids import grid_points
from ergoloc.models import SVMContactModel
from ergoloc.models.platt import fit_sigmoid, platt_objective, smoothed_targets
from ergoloc.models.sampling import compress_samples
from ergoloc.models.svm import sigma2_to_gamma
from ergoloc.noise import evidence_ratio


def blobs(n, dim, seed, noise=0.0):
    """Uniform samples with contact in two balls, labels flipped with probability ``noise``."""
    rng = np.random.default_rng(seed)
    X = rng.random((n, dim))
    centres = np.array([[0.3] * dim, [0.7] * dim])
    y = (np.linalg.norm(X[:, None] - centres[None], axis=2) < 0.15).any(axis=1).astype(int)
    flip = rng.random(n) < noise
    return X, np.where(flip, 1 - y, y)


def central_differences(fn, X, h=1e-6):
    return np.column_stack([(fn(X + h * e) - fn(X - h * e)) / (2 * h)
                            for e in np.eye(X.shape[1])])


def test_sigma2_maps_to_sklearn_gamma():
    assert sigma2_to_gamma(0.01) == pytest.approx(50.0)
    model = SVMContactModel().fit(*blobs(300, 2, 0))
    assert model.svc_.gamma == pytest.approx(50.0)
    assert model.gamma_ == pytest.approx(50.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_own_kernel_sum_matches_libsvm(dim):
    model = SVMContactModel().fit(*blobs(1500, dim, 1, noise=0.02))
    pts = np.random.default_rng(2).random((200, dim))
    np.testing.assert_allclose(model.decision_function(pts), model.svc_.decision_function(pts),
                               atol=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
def test_analytic_gradient_matches_finite_differences(dim):
    model = SVMContactModel().fit(*blobs(1500, dim, 3, noise=0.02))
    pts = np.random.default_rng(4).random((100, dim))
    grad = model.contact_likelihood_gradient(pts)
    fd = central_differences(model.contact_likelihood, pts)
    np.testing.assert_allclose(grad, fd, atol=1e-6 * np.abs(fd).max() + 1e-9)
    assert np.abs(grad).max() > 1.0  # the check is not vacuous


def test_probabilities_follow_the_sigmoid_of_the_decision_value():
    model = SVMContactModel().fit(*blobs(800, 2, 5))
    pts = grid_points([0, 0], [1, 1], (10, 10))
    a, b = model.sigmoid_
    assert a < 0  # larger decision value, more contact
    np.testing.assert_allclose(model.contact_likelihood(pts),
                               1 / (1 + np.exp(a * model.decision_function(pts) + b)))


def test_platt_probabilities_are_calibrated_even_when_capped():
    # True p = 0.8 inside the disc and 0.05 outside; the sigmoid must recover the levels,
    # also when the training set is capped (Horvitz-Thompson weights keep the class balance).
    rng = np.random.default_rng(6)
    X = rng.random((6000, 2))
    inside = np.linalg.norm(X - 0.5, axis=1) < 0.25
    y = (rng.random(6000) < np.where(inside, 0.8, 0.05)).astype(int)
    probe_in = 0.5 + 0.1 * (rng.random((200, 2)) - 0.5)
    probe_out = np.column_stack([rng.random(200) * 0.15, rng.random(200)])
    for cap in (6000, 800):
        model = SVMContactModel(max_samples=cap).fit(X, y)
        assert model.n_train_ <= cap
        assert model.contact_likelihood(probe_in).mean() == pytest.approx(0.8, abs=0.1)
        assert model.contact_likelihood(probe_out).mean() == pytest.approx(0.05, abs=0.04)


def test_folds_follow_the_smaller_class():
    X = np.random.default_rng(7).random((400, 2))
    y = np.zeros(400, dtype=int)
    y[np.argsort(np.linalg.norm(X - 0.5, axis=1))[:3]] = 1  # three contacts near the centre
    model = SVMContactModel(cv=5).fit(X, y)
    assert model.n_folds_ == 3
    p = model.contact_likelihood(np.array([[0.5, 0.5], [0.05, 0.95]]))
    assert p[0] > p[1]


def test_single_contact_uses_in_sample_sigmoid():
    X = np.random.default_rng(8).random((300, 2))
    y = np.zeros(300, dtype=int)
    y[np.argmin(np.linalg.norm(X - [0.3, 0.6], axis=1))] = 1
    model = SVMContactModel().fit(X, y)
    assert model.n_folds_ == 0
    assert model.background_ is None
    p = model.contact_likelihood(np.array([[0.3, 0.6], [0.9, 0.1]]))
    assert np.all(np.isfinite(p)) and p[0] > p[1]


def test_fit_is_bounded_by_the_cap():
    X, y = blobs(20000, 2, 9, noise=0.02)
    model = SVMContactModel(max_samples=1000).fit(X, y)
    assert model.n_train_ == 1000
    assert model.n_samples_seen_ == 20000
    assert model.n_contacts_seen_ == int(y.sum())


def test_compress_merges_duplicates_with_counts():
    X = np.array([[0.101, 0.2], [0.102, 0.2], [0.101, 0.2], [0.5, 0.5], [0.5, 0.5]])
    y = np.array([0, 0, 1, 1, 1])
    Xc, yc, wc = compress_samples(X, y, resolution=0.01, max_samples=10,
                                  rng=np.random.default_rng(0))
    order = np.lexsort((Xc[:, 0], yc))
    np.testing.assert_array_equal(yc[order], [0, 1, 1])
    np.testing.assert_array_equal(wc[order], [2, 1, 2])
    np.testing.assert_allclose(Xc[order][0], [0.1015, 0.2])


def test_compress_cap_keeps_contacts_and_class_weight():
    rng = np.random.default_rng(1)
    X = rng.random((5000, 2))
    y = (rng.random(5000) < 0.05).astype(int)
    Xc, yc, wc = compress_samples(X, y, resolution=1e-6, max_samples=1000, rng=rng)
    assert yc.size == 1000
    assert np.sum(yc == 1) == np.sum(y == 1)  # every (unique) contact kept
    # with unit counts the Horvitz-Thompson factor preserves each class total exactly
    np.testing.assert_allclose([wc[yc == 0].sum(), wc[yc == 1].sum()],
                               [np.sum(y == 0), np.sum(y == 1)])


def test_compress_cap_bounds_a_contact_majority():
    rng = np.random.default_rng(2)
    X = rng.random((3000, 2))
    y = (rng.random(3000) < 0.8).astype(int)
    _, yc, _ = compress_samples(X, y, resolution=1e-6, max_samples=500, rng=rng)
    assert yc.size == 500
    assert np.sum(yc == 0) == 250  # negatives keep half the budget


def test_sigmoid_fit_minimises_platt_objective():
    rng = np.random.default_rng(3)
    f = rng.normal(size=400) * 3
    y = (rng.random(400) < 1 / (1 + np.exp(-1.7 * f + 0.4))).astype(int)
    w = rng.integers(1, 5, size=400).astype(float)
    a, b = fit_sigmoid(f, y, w)
    t = smoothed_targets(y, w)
    ref = minimize(lambda ab: platt_objective(ab[0], ab[1], f, t, w), [0.0, 0.0],
                   method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-12}).x
    np.testing.assert_allclose([a, b], ref, atol=1e-4)
    assert a == pytest.approx(-1.7, abs=0.4)


def test_sigmoid_fit_is_monotone():
    # Decision values that rank the free readings first: the unconstrained minimum has A > 0,
    # the fit is the minimum over A <= 0, which is the constant on the boundary A = 0.
    rng = np.random.default_rng(4)
    f = rng.normal(size=300)
    y = (rng.random(300) < 1 / (1 + np.exp(2.0 * f + 1.0))).astype(int)
    w = np.ones(300)
    t = smoothed_targets(y, w)
    objective = lambda ab: platt_objective(ab[0], ab[1], f, t, w)  # noqa: E731
    free = minimize(objective, [0.0, 0.0], method="Nelder-Mead").x
    assert free[0] > 1.0  # the case is the inverted one
    ref = minimize(objective, [-0.1, 0.0], method="L-BFGS-B", bounds=[(None, 0.0), (None, None)],
                   options={"ftol": 1e-14, "gtol": 1e-10}).x
    a, b = fit_sigmoid(f, y, w)
    assert a == 0.0
    np.testing.assert_allclose([a, b], ref, atol=1e-5)
    assert 1 / (1 + np.exp(b)) == pytest.approx(t.mean())


def test_isolated_contacts_never_invert_the_map():
    # Contacts scattered at random, as false contacts are: held out, each one lies on the free
    # side while free readings beside a training contact do not.  The map may be flat, never
    # inside out: the probability does not fall as the decision value rises.
    for seed in range(3):
        rng = np.random.default_rng(seed)
        X = rng.random((1500, 2))
        y = np.zeros(1500, dtype=int)
        y[rng.choice(1500, 40, replace=False)] = 1
        model = SVMContactModel(sigma2=0.0025, false_positive=0.05, false_negative=0.2).fit(X, y)
        assert model.sigmoid_[0] <= 0.0
        f = model.decision_function(X)
        p = model.contact_likelihood(X)
        assert np.all(np.diff(p[np.argsort(f)]) >= -1e-12)


def test_smoothed_targets_follow_platt():
    y = np.array([1, 1, 0, 0, 0])
    np.testing.assert_allclose(smoothed_targets(y, np.ones(5)),
                               [3 / 4, 3 / 4, 1 / 5, 1 / 5, 1 / 5])


def test_sigmoid_needs_both_classes():
    with pytest.raises(ValueError, match="^y:"):
        fit_sigmoid([0.1, 0.2], [1, 1])


def test_refit_on_degenerate_data_clears_the_svm():
    model = SVMContactModel().fit(*blobs(400, 2, 10))
    assert model.svc_ is not None and model.support_vectors_.shape[0] > 0
    model.fit(np.random.default_rng(11).random((20, 2)), np.zeros(20))
    assert model.svc_ is None and model.sigmoid_ is None
    assert model.support_vectors_.shape == (0, 2) and model.n_train_ == 0
    np.testing.assert_allclose(model.decision_function([[0.3, 0.3]]), np.log(1 / 21))


def noisy_stream(rng):
    """Free samples over the unit square, a disc of contacts, and eight isolated contacts."""
    free = rng.uniform(0, 1, (1500, 2))
    free = free[np.linalg.norm(free - 0.3, axis=1) > 0.12]
    disc = 0.3 + 0.1 * np.sqrt(rng.uniform(0, 1, 80))[:, None] * np.column_stack(
        [np.cos(a := rng.uniform(0, 2 * np.pi, 80)), np.sin(a)])
    false = rng.uniform(0.55, 0.95, (8, 2))
    X = np.vstack([free, disc, false])
    y = np.r_[np.zeros(len(free)), np.ones(len(disc) + len(false))].astype(int)
    return X, y, false


def test_false_contacts_cap_the_balanced_weight_and_fade():
    X, y, false = noisy_stream(np.random.default_rng(0))
    plain = SVMContactModel(sigma2=0.0025).fit(X, y)
    noisy = SVMContactModel(sigma2=0.0025, false_positive=0.05, false_negative=0.2).fit(X, y)
    assert plain.class_weights_ == "balanced"
    cap = 3.0 * evidence_ratio(0.05, 0.2)
    assert noisy.class_weights_[1] == pytest.approx(cap * noisy.class_weights_[0])
    # The isolated contacts fade, the disc stays.
    assert np.all(noisy.predict_proba(false)[:, 1] < plain.predict_proba(false)[:, 1])
    assert noisy.predict_proba(np.array([[0.3, 0.3]]))[0, 1] > 0.5


def test_a_noise_free_sensor_keeps_the_balanced_weights():
    X, y, _ = noisy_stream(np.random.default_rng(0))
    a = SVMContactModel(sigma2=0.0025).fit(X, y)
    b = SVMContactModel(sigma2=0.0025, false_positive=0.0, false_negative=0.2).fit(X, y)
    assert b.class_weights_ == "balanced"
    np.testing.assert_array_equal(a.dual_coef_, b.dual_coef_)


def test_the_cap_binds_only_above_the_balanced_ratio():
    X, y, _ = noisy_stream(np.random.default_rng(0))
    keep = np.r_[np.flatnonzero(y == 0)[:200], np.flatnonzero(y == 1)]
    model = SVMContactModel(false_positive=0.05, false_negative=0.2).fit(X[keep], y[keep])
    assert model.class_weights_ == "balanced"  # 200 free / 88 contacts < 5.3


@pytest.mark.parametrize("options, message", [
    ({"noise_cap": 0.0}, "^noise_cap: "),
    ({"false_positive": 1.0}, "^false_positive: "),
    ({"false_positive": 0.6, "false_negative": 0.5}, "^false_positive: "),
])
def test_bad_noise_options_name_the_field(options, message):
    with pytest.raises(ValueError, match=message):
        SVMContactModel(**options).check_params()
