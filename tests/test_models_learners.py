"""Behaviour shared by every contact learner (svm, gp, kernel), built through make_model."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.metrics import roc_auc_score

from ergoloc.grids import grid_points
from ergoloc.models import (
    GPContactModel,
    KernelContactModel,
    SVMContactModel,
    make_model,
)

LEARNERS = ["svm", "gp", "kernel"]
RADIUS = 0.25


def disc_data(n, dim=2, seed=0):
    """Uniform samples of the unit box, contact inside the ball of radius 0.25 at the centre."""
    rng = np.random.default_rng(seed)
    X = rng.random((n, dim))
    return X, (np.linalg.norm(X - 0.5, axis=1) < RADIUS).astype(int)


def build(name, dim=2, **params):
    if name == "kernel" and dim == 3:
        params.setdefault("shape", (24, 24, 24))
        params.setdefault("bandwidth", 0.06)
    return make_model(name, np.zeros(dim), np.ones(dim), **params)


@pytest.fixture(scope="module")
def fitted():
    X, y = disc_data(3000)
    return {name: build(name).fit(X, y) for name in LEARNERS}


@pytest.mark.parametrize("name", LEARNERS)
def test_recovers_disc_with_high_auc(fitted, name):
    model = fitted[name]
    grid = grid_points([0, 0], [1, 1], (40, 40))
    truth = np.linalg.norm(grid - 0.5, axis=1) < RADIUS
    p = model.contact_likelihood(grid)
    assert p.shape == (1600,)
    assert np.all((p >= 0.0) & (p <= 1.0))
    assert roc_auc_score(truth, p) >= 0.95
    assert p[truth].mean() > 0.7 and p[~truth].mean() < 0.3


@pytest.mark.parametrize("name", LEARNERS)
def test_sklearn_classifier_outputs(fitted, name):
    model = fitted[name]
    pts = np.array([[0.5, 0.5], [0.05, 0.05]])
    proba = model.predict_proba(pts)
    assert proba.shape == (2, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    np.testing.assert_allclose(proba[:, 1], model.contact_likelihood(pts))
    np.testing.assert_array_equal(model.predict(pts), [1, 0])
    np.testing.assert_array_equal(model.classes_, [0, 1])
    assert model.contact_likelihood_gradient(pts).shape == (2, 2)


@pytest.mark.parametrize("name", LEARNERS)
def test_gradient_points_into_the_disc(fitted, name):
    # On the rim the likelihood must increase towards the centre.
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    rim = 0.5 + RADIUS * np.column_stack([np.cos(angles), np.sin(angles)])
    grad = fitted[name].contact_likelihood_gradient(rim)
    inward = np.sum(grad * (0.5 - rim), axis=1)
    assert np.all(inward > 0)


@pytest.mark.parametrize("name", LEARNERS)
@pytest.mark.parametrize("label", [0, 1])
def test_one_class_data_gives_constant_background(name, label):
    X = np.random.default_rng(3).random((50, 2))
    model = build(name).fit(X, np.full(50, label))
    pts = np.random.default_rng(4).random((7, 2))
    p = model.contact_likelihood(pts)
    a, b = (0.1, 0.9) if name == "kernel" else (1.0, 1.0)
    expected = (a + 50 * label) / (a + b + 50)
    np.testing.assert_allclose(p, expected)
    assert model.background_ == pytest.approx(expected)
    np.testing.assert_array_equal(model.contact_likelihood_gradient(pts), np.zeros((7, 2)))


@pytest.mark.parametrize("name", LEARNERS)
def test_empty_data_gives_prior_background(name):
    model = build(name).fit(np.zeros((0, 2)), np.zeros(0))
    p = model.contact_likelihood(np.array([[0.2, 0.3]]))
    expected = 0.1 if name == "kernel" else 0.5
    np.testing.assert_allclose(p, [expected])
    np.testing.assert_array_equal(model.contact_likelihood_gradient([[0.2, 0.3]]), [[0.0, 0.0]])


@pytest.mark.parametrize("name", ["svm", "gp"])
def test_same_seed_same_model(name):
    X, y = disc_data(1500, seed=5)
    params = {"max_samples": 150}
    grid = grid_points([0, 0], [1, 1], (16, 16))
    p1 = build(name, random_state=7, **params).fit(X, y).contact_likelihood(grid)
    p2 = build(name, random_state=7, **params).fit(X, y).contact_likelihood(grid)
    p3 = build(name, random_state=np.random.default_rng(7), **params).fit(X, y)
    p4 = build(name, random_state=np.random.default_rng(7), **params).fit(X, y)
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(p3.contact_likelihood(grid), p4.contact_likelihood(grid))
    p5 = build(name, random_state=8, **params).fit(X, y).contact_likelihood(grid)
    assert not np.array_equal(p1, p5)  # the seed does drive the subsampling


@pytest.mark.parametrize("name", LEARNERS)
def test_clone_refits_identically(fitted, name):
    X, y = disc_data(3000)
    twin = clone(fitted[name]).fit(X, y)
    grid = grid_points([0, 0], [1, 1], (12, 12))
    np.testing.assert_array_equal(twin.contact_likelihood(grid),
                                  fitted[name].contact_likelihood(grid))


@pytest.mark.parametrize("name", ["svm", "kernel"])
def test_three_dimensional_ball(name):
    X, y = disc_data(4000, dim=3, seed=2)
    model = build(name, dim=3).fit(X, y)
    grid = grid_points(np.zeros(3), np.ones(3), (12, 12, 12))
    truth = np.linalg.norm(grid - 0.5, axis=1) < RADIUS
    p = model.contact_likelihood(grid)
    assert roc_auc_score(truth, p) >= 0.95
    assert model.contact_likelihood_gradient(grid[:5]).shape == (5, 3)


@pytest.mark.parametrize("name", LEARNERS)
@pytest.mark.parametrize(("X", "y", "field"), [
    (np.zeros((3, 2)), [0, 1, 2], "y:"),
    (np.zeros((3, 2)), [0.0, 0.5, 1.0], "y:"),
    (np.zeros((3, 2)), ["a", "b", "c"], "y:"),
    (np.zeros((3, 2)), [0, 1], "y:"),
    (np.zeros(3), [0, 1, 0], "X:"),
    (np.array([[0.1, np.nan]]), [1], "X:"),
])
def test_bad_training_data_names_the_field(name, X, y, field):
    with pytest.raises(ValueError, match=f"^{field}"):
        build(name).fit(X, y)


@pytest.mark.parametrize("name", LEARNERS)
def test_query_with_wrong_dimension_or_before_fit(fitted, name):
    with pytest.raises(ValueError, match="^X:"):
        fitted[name].contact_likelihood(np.zeros((2, 3)))
    with pytest.raises(NotFittedError):
        build(name).contact_likelihood(np.zeros((1, 2)))


def test_labels_may_be_bool_or_float():
    X, y = disc_data(800, seed=9)
    a = build("svm").fit(X, y.astype(bool)).contact_likelihood(X[:20])
    b = build("svm").fit(X, y.astype(float)).contact_likelihood(X[:20])
    np.testing.assert_array_equal(a, b)


def test_make_model_builds_each_learner_with_params():
    assert isinstance(make_model("svm", [0, 0], [1, 1], sigma2=0.02), SVMContactModel)
    assert make_model("svm", [0, 0], [1, 1], sigma2=0.02).sigma2 == 0.02
    assert make_model("svm", [0, 0], [1, 1], random_state=3).random_state == 3
    assert make_model("svm", [0, 0], [1, 1]).random_state == 0
    assert isinstance(make_model("gp", [0, 0], [1, 1]), GPContactModel)
    kernel = make_model("kernel", [0, 0], [2, 1], shape=(10, 20), random_state=1)
    assert isinstance(kernel, KernelContactModel)
    np.testing.assert_array_equal(kernel.upper, [2, 1])


@pytest.mark.parametrize(("args", "params", "field"), [
    (("forest", [0, 0], [1, 1]), {}, "name:"),
    (("svm", [0, 0], [1, 1]), {"bandwidth": 0.1}, "params:"),
    (("kernel", [0, 0], [1, 1]), {"sigma2": 0.01}, "params:"),
    (("svm", [0, 0], [0, 1]), {}, "bounds:"),
])
def test_make_model_rejects_bad_requests(args, params, field):
    with pytest.raises(ValueError, match=f"^{field}"):
        make_model(*args, **params)


@pytest.mark.parametrize(("name", "params", "field"), [
    ("svm", {"sigma2": 0.0}, "sigma2:"),
    ("svm", {"C": -1.0}, "C:"),
    ("svm", {"cv": 1}, "cv:"),
    ("svm", {"max_samples": 1}, "max_samples:"),
    ("svm", {"resolution": -0.1}, "resolution:"),
    ("svm", {"random_state": None}, "random_state:"),
    ("gp", {"length_scale": 0.0}, "length_scale:"),
    ("gp", {"length_scale_bounds": (0.5, 0.1)}, "length_scale_bounds:"),
    ("kernel", {"bandwidth": 0.0}, "bandwidth:"),
    ("kernel", {"prior_a": 0.0}, "prior_a:"),
    ("kernel", {"shape": (4,)}, "shape:"),
    ("kernel", {"outside": "clip"}, "outside:"),
])
def test_bad_parameters_fail_at_fit(name, params, field):
    model = build(name)
    model.set_params(**params)
    X, y = disc_data(100)
    with pytest.raises(ValueError, match=f"^{field}"):
        model.fit(X, y)
