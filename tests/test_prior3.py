import numpy as np
import pytest
from scipy import stats

from ergoloc.localization.prior3 import SE3Prior, sample_rotations, se3_filter_prior
from ergoloc.world.transform3 import quaternion_from_rotvec


def _angles(q):
    return 2.0 * np.arctan2(np.linalg.norm(q[:, 1:], axis=1), np.abs(q[:, 0]))


def test_uniform_rotation_angle_follows_the_haar_law():
    q = sample_rotations(20000, np.random.default_rng(0))
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    result = stats.kstest(_angles(q), lambda w: (w - np.sin(w)) / np.pi)
    assert result.pvalue > 0.01
    # The axis is isotropic: the rotated z axis has a uniform cosine in [-1, 1].
    z = 1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2)
    assert stats.kstest(z, stats.uniform(-1, 2).cdf).pvalue > 0.01


def test_limited_rotation_angle_is_the_truncated_law():
    top = 0.5
    q = sample_rotations(20000, np.random.default_rng(1), top)
    w = _angles(q)
    assert w.max() <= top + 1e-12
    cdf = lambda x: (x - np.sin(x)) / (top - np.sin(top))  # noqa: E731
    assert stats.kstest(w, cdf).pvalue > 0.01


def test_prior_samples_lie_in_its_support():
    prior = SE3Prior([0.3, 0.3, 0.3], [0.9, 0.9, 0.9], 0.5)
    theta = prior.sample(500, np.random.default_rng(2))
    assert theta.shape == (500, 6)
    assert np.all(prior.contains(theta))
    assert not prior.contains(np.array([[0.5, 0.5, 0.5, 0.0, 0.0, 0.6]]))[0]
    assert not prior.contains(np.array([[0.95, 0.5, 0.5, 0.0, 0.0, 0.1]]))[0]
    assert np.allclose(np.linalg.norm(quaternion_from_rotvec(theta[:, 3:]), axis=1), 1.0)


def test_contained_prior_keeps_the_support_inside():
    from ergoloc.models.grid import GridModel

    values = np.zeros((8, 8, 8))
    values[3:5, 3:5, 1:7] = 1.0
    model = GridModel(values, np.zeros(values.shape + (3,)), [0, 0, 0], [1, 1, 1])
    prior = se3_filter_prior(model, [0.3, 0.3, 0.3], [0.9, 0.9, 0.9], None,
                             search_box=([0, 0, 0], [1.2, 1.2, 1.2]))
    theta = prior.sample(200, np.random.default_rng(3))
    assert np.all(prior.inside_mass(theta) >= 0.8 - 1e-12)
    with pytest.raises(ValueError, match="prior_max_angle"):
        SE3Prior([0, 0, 0], [1, 1, 1], 4.0)
