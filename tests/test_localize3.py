"""Stage 2 in 3-D: the Algorithm-3 loop over SE(3) poses on a 3-D scenario."""

import json

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from ergoloc.experiments.localize import localize, write_localize
from ergoloc.experiments.scenario import load_scenario
from ergoloc.models import GridModel


@pytest.fixture(scope="module")
def paper3d():
    return load_scenario("paper-3d")


@pytest.fixture(scope="module")
def true_model(paper3d):
    """The scenario's occupancy, smoothed, frozen as a 3-D grid model (no stage 1)."""
    lo, hi = paper3d.domain.lower, paper3d.domain.upper
    occ = paper3d.environment().occupancy(lo, hi, (20, 20, 20)).astype(float)
    values = np.clip(gaussian_filter(occ, 0.8), 0.0, 1.0)
    step = (np.asarray(hi) - np.asarray(lo)) / np.array(values.shape[::-1])
    grads = np.gradient(values, *step[::-1])
    gradient = np.stack(grads[::-1], axis=-1)
    return GridModel(values, gradient, lo, hi, scenario=paper3d.name)


def test_localize_in_3d_writes_se3_metrics(tmp_path, paper3d, true_model):
    result = localize(paper3d, true_model, seed=0, duration=1.5, particles=100)
    m = result.metrics
    assert len(m["theta_est"]) == 6 and len(m["theta_true"]) == 6
    assert np.shape(m["theta_cov"]) == (6, 6) and len(m["theta_mode"]) == 6
    for key in ("translation_error", "rotation_error", "success", "time_to_converge_s",
                "errors_at", "contacts", "history_ll_true", "wall_time_s"):
        assert key in m
    assert 0.0 <= m["rotation_error"] <= np.pi
    assert result.estimates.shape == (result.t.size, 6)
    assert result.positions.shape == (result.t.size, 3)
    assert m["theta_global"] is None or len(m["theta_global"]) == 6
    out = write_localize(result, tmp_path / "loc")
    names = {p.name for p in out.iterdir()}
    assert {"metrics.json", "estimates.csv", "trajectory.csv", "errors.png",
            "eid_slices.png", "localize.gif"} <= names
    assert json.loads((out / "metrics.json").read_text())["theta_est"] == m["theta_est"]
    header = (out / "estimates.csv").read_text().splitlines()[0]
    assert header.startswith("t,tx_est,ty_est,tz_est,rx_est,ry_est,rz_est,")
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    replay = paper3d.moved_environment().contains(table[:, 1:4]).astype(int)
    np.testing.assert_array_equal(replay, table[:, 4].astype(int))


def test_localize_in_3d_is_reproducible(paper3d, true_model):
    a = localize(paper3d, true_model, seed=1, duration=1.0, particles=60)
    b = localize(paper3d, true_model, seed=1, duration=1.0, particles=60)
    np.testing.assert_array_equal(a.estimates, b.estimates)
    np.testing.assert_array_equal(a.positions, b.positions)


def test_a_planar_model_is_refused_in_3d(paper3d, paper_model):
    with pytest.raises(ValueError, match="^model: .*3-D model"):
        localize(paper3d, paper_model, duration=1.0)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_the_localize_environment_runs_in_3d(paper3d, true_model):
    pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    from ergoloc.envs.localize import LocalizeEnv, belief_converged, belief_log_det

    env = LocalizeEnv(paper3d, true_model, duration=0.5, particles=40)
    assert env.observation_space["estimate"].shape == (6,)
    assert env.observation_space["covariance"].shape == (36,)
    check_env(env)
    obs, _ = env.reset(seed=0)
    assert obs["estimate"].shape == (6,) and obs["covariance"].shape == (36,)
    cov = np.diag([1e-4] * 3 + [1e-3] * 3)
    assert belief_converged(cov, (0.02, 0.05)) and not belief_converged(cov, (0.005, 0.05))
    assert np.isfinite(belief_log_det(cov))
