"""The gymnasium environments: API, registration, rewards, termination, equivalence."""

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from ergoloc.envs.explore import ExploreEnv  # noqa: E402
from ergoloc.envs.localize import LocalizeEnv, belief_converged, belief_log_det  # noqa: E402
from ergoloc.envs.registration import ENVIRONMENTS  # noqa: E402
from ergoloc.experiments.explore import explore  # noqa: E402
from ergoloc.experiments.localize import localize  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "localize_gym.py"


def _episode(env, seed):
    """Drive an episode with the controller's actions; the observations and rewards."""
    obs, _ = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], []
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(env.unwrapped.controller_action())
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
    return observations, np.asarray(rewards), infos, terminated


def _python(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_ids_are_registered_whichever_is_imported_first():
    ids = sorted(ENVIRONMENTS)
    listed = "print(sorted(i for i in gymnasium.registry if i.startswith('ergoloc/')))"
    assert _python(f"import ergoloc, gymnasium; {listed}") == str(ids)
    assert _python(f"import gymnasium, ergoloc; {listed}") == str(ids)
    # importing ergoloc alone imports neither gymnasium nor numpy, and leaves gymnasium as it is
    assert _python("import sys, ergoloc; print([m for m in ('gymnasium', 'numpy') "
                   "if m in sys.modules])") == "[]"
    assert _python("import ergoloc, gymnasium, importlib.resources; "
                   "print(type(gymnasium.__loader__).__name__, "
                   "importlib.resources.files('gymnasium').is_dir())") == "SourceFileLoader True"
    # a blocked gymnasium (None in sys.modules) is not taken for an imported one
    assert _python("import sys; sys.modules['gymnasium'] = None; import ergoloc; "
                   "print('imported')") == "imported"
    made = _python("import gymnasium; env = gymnasium.make('ergoloc:ergoloc/Explore-v0', "
                   "scenario='paper-2d'); print(type(env.unwrapped).__name__)")
    assert made == "ExploreEnv"


@pytest.mark.filterwarnings("ignore:.*Box observation space m.*:UserWarning")
def test_both_environments_pass_the_gymnasium_checker(paper_model):
    check_env(gym.make("ergoloc/Explore-v0", scenario="paper-2d", duration=1.0,
                       learner="kernel").unwrapped)
    check_env(gym.make("ergoloc/Localize-v0", scenario="paper-2d", model=paper_model, duration=1.0,
                       particles=50).unwrapped)


def test_spaces_follow_the_scenario(paper, paper_model):
    env = LocalizeEnv(paper, paper_model)
    dynamics = paper.dynamics()
    np.testing.assert_array_equal(env.action_space.high, dynamics.u_max)
    np.testing.assert_array_equal(env.action_space.low, -np.asarray(dynamics.u_max))
    assert env.max_samples == math.ceil(paper.sensor.rate_hz * paper.robot.dt) + 1 == 2
    assert env.observation_space["state"].shape == (dynamics.n_state,)
    assert env.observation_space["sample_positions"].shape == (2, 2)
    assert env.observation_space["covariance"].shape == (9,)


def test_localize_env_reproduces_localize_through_the_example(paper, paper_model):
    spec = importlib.util.spec_from_file_location("localize_gym", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    estimate, info = example.drive(paper, paper_model, seed=3, duration=3.0, particles=100)
    ran = localize(paper, paper_model, seed=3, duration=3.0, particles=100)
    assert ran.metrics["contacts"] > 0
    np.testing.assert_array_equal(estimate, ran.estimates[-1])
    assert info["contacts"] == ran.metrics["contacts"]
    assert info["translation_error"] == pytest.approx(ran.metrics["translation_error"],
                                                      abs=1e-12)


def test_explore_env_reproduces_explore(paper):
    env = ExploreEnv(paper, duration=3.0, learner="svm")
    observations, _, infos, terminated = _episode(env, seed=4)
    ran = explore(paper, seed=4, duration=3.0, learner="svm")
    assert not terminated and len(infos) == 60
    np.testing.assert_array_equal(env.frozen_model().values, ran.model.values)
    shown = np.concatenate([o["sample_positions"][:o["sample_count"]] for o in observations])
    np.testing.assert_array_equal(shown, ran.sample_positions)
    readings = np.concatenate([o["sample_readings"][:o["sample_count"]] for o in observations])
    np.testing.assert_array_equal(readings, ran.readings)
    assert infos[-1]["contacts"] == ran.metrics["contacts"]
    assert infos[-1]["samples"] == ran.metrics["samples"]


def test_explore_reward_is_the_entropy_the_model_lost(paper):
    env = ExploreEnv(paper, duration=5.0, learner="svm")
    _, rewards, infos, _ = _episode(env, seed=0)
    refits = len(env.stepper.frames)
    assert np.count_nonzero(rewards) == refits == 5
    final = infos[-1]["model_entropy"]
    assert rewards.sum() == pytest.approx(math.log(2.0) - final, abs=1e-12)
    assert rewards.sum() > 0  # the paper_model has learned the free space it visited


def test_localize_reward_is_the_entropy_the_belief_lost(paper, paper_model):
    env = LocalizeEnv(paper, paper_model, duration=3.0, particles=100, converged_std=None)
    observations, rewards, infos, terminated = _episode(env, seed=0)
    assert not terminated and infos[-1]["contacts"] > 0
    first, last = (o["covariance"].reshape(3, 3) for o in (observations[0], observations[-1]))
    assert rewards.sum() == pytest.approx(0.5 * (belief_log_det(first) - belief_log_det(last)),
                                          abs=1e-9)
    assert rewards.sum() > 0  # contacts have concentrated the belief


def test_a_narrower_belief_is_rewarded_and_converges():
    wide, narrow = np.diag([0.1, 0.1, 1.0]), np.diag([1e-4, 1e-4, 1e-3])
    assert 0.5 * (belief_log_det(wide) - belief_log_det(narrow)) > 0
    assert np.isfinite(belief_log_det(np.zeros((3, 3))))
    assert belief_converged(narrow, (0.025, 0.05))
    assert not belief_converged(wide, (0.025, 0.05))
    assert not belief_converged(np.diag([4e-4, 1e-2, 1e-4]), (0.025, 0.05))


def test_localize_terminates_when_the_belief_converges(paper, paper_model):
    env = LocalizeEnv(paper, paper_model, duration=3.0, particles=50, converged_std=(10.0, 10.0))
    env.reset(seed=0)
    _, _, terminated, truncated, _ = env.step(env.action_space.sample())
    assert terminated and not truncated
    never = LocalizeEnv(paper, paper_model, duration=0.5, particles=50, converged_std=None)
    _, _, infos, terminated = _episode(never, seed=0)
    assert not terminated and len(infos) == 10 and infos[-1]["t"] == pytest.approx(0.5)


def test_bad_input_is_refused_with_the_field_name(paper, paper_model, tmp_path):
    env = LocalizeEnv(paper, paper_model, duration=1.0, particles=50)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="^action: "):
        env.step(np.array([2.0, 0.0]))
    with pytest.raises(ValueError, match="^action: "):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="^options: "):
        env.reset(seed=0, options={"start": 1})
    with pytest.raises(ValueError, match="^converged_std: "):
        LocalizeEnv(paper, paper_model, converged_std=(0.1, -1.0))
    with pytest.raises(ValueError, match="^model: "):
        LocalizeEnv(paper, tmp_path / "missing.npz")
    with pytest.raises(ValueError, match="^scenario: "):
        ExploreEnv("no-such-scenario")
    with pytest.raises(ValueError, match="^particles: "):
        LocalizeEnv(paper, paper_model, particles=1).reset(seed=0)
    unfinished = ExploreEnv(paper, duration=1.0, learner="kernel")
    unfinished.reset(seed=0)
    with pytest.raises(RuntimeError, match="^frozen_model: "):
        unfinished.frozen_model()


def test_the_model_can_come_from_a_file(paper, paper_model, tmp_path):
    path = paper_model.save(tmp_path / "model.npz")
    env = gym.make("ergoloc/Localize-v0", scenario="paper-2d", model=str(path), duration=0.5,
                   particles=50)
    obs, info = env.reset(seed=1)
    assert obs["sample_count"] == 0 and info["t"] == 0.0
    np.testing.assert_array_equal(env.unwrapped.model.values, paper_model.values)
    env.close()
    env.close()


def test_reset_without_a_seed_draws_the_trial_seed_from_np_random(paper):
    env = ExploreEnv(paper, duration=1.0, learner="kernel")
    seeds = []
    for seed in (7, None, 7, None):
        env.reset(seed=seed)
        seeds.append(env.stepper.seed)
    assert seeds[0] == seeds[2] == 7 and seeds[1] == seeds[3] != 7
