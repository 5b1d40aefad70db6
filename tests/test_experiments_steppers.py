"""The stage steppers: one run, stepped by the caller, equal to the stage functions."""

import numpy as np
import pytest

from ergoloc.experiments.explore import explore
from ergoloc.experiments.explore_stepper import ExploreStepper
from ergoloc.experiments.localize import localize
from ergoloc.experiments.localize_stepper import LocalizeStepper


def test_stepping_by_hand_is_explore(paper):
    stepper = ExploreStepper(paper, seed=4, duration=2.5, learner="svm")
    stepper.reset()
    while not stepper.done:
        stepper.step(stepper.control())
    stepper.close()
    ran = explore(paper, seed=4, duration=2.5, learner="svm")
    assert stepper.step_index == stepper.steps == 50
    np.testing.assert_array_equal(stepper.sample_positions, ran.sample_positions)
    np.testing.assert_array_equal(stepper.readings, ran.readings)
    assert [t for t, _ in stepper.frames] == [t for t, _ in ran.frames]
    np.testing.assert_array_equal(stepper.likelihood, ran.frames[-1][1])


def test_stepping_by_hand_is_localize(paper, paper_model):
    stepper = LocalizeStepper(paper, paper_model, seed=5, duration=2.0, particles=100)
    stepper.reset()
    while not stepper.done:
        stepper.step(stepper.control())
    stepper.close()
    ran = localize(paper, paper_model, seed=5, duration=2.0, particles=100)
    np.testing.assert_array_equal(np.asarray(stepper.estimates), ran.estimates)
    np.testing.assert_array_equal(stepper.estimate, ran.estimates[-1])
    np.testing.assert_array_equal(stepper.covariance, np.asarray(ran.metrics["theta_cov"]))
    np.testing.assert_array_equal(np.asarray(stepper.positions), ran.positions)


def test_a_stepper_runs_once_and_in_order(paper):
    stepper = ExploreStepper(paper, seed=0, duration=0.1, learner="kernel")
    with pytest.raises(RuntimeError, match="reset"):
        stepper.step(np.zeros(2))
    stepper.run()
    assert stepper.done
    with pytest.raises(RuntimeError, match="step"):
        stepper.step(np.zeros(2))
    with pytest.raises(RuntimeError, match="reset"):
        stepper.reset()


def test_steppers_validate_their_input(paper, paper_model):
    with pytest.raises(ValueError, match="duration"):
        ExploreStepper(paper, duration=0.0)
    with pytest.raises(ValueError, match="learner"):
        ExploreStepper(paper, learner="tree")
    with pytest.raises(ValueError, match="particles"):
        LocalizeStepper(paper, paper_model, particles=1)


def test_the_ergodic_basis_reaches_both_stages_controllers(paper, paper_model):
    from ergoloc.experiments.scenario import ErgodicConfig

    scenario = paper.model_copy(update={"ergodic": ErgodicConfig(basis=6)})
    assert ExploreStepper(scenario, seed=0).controller.basis.n_coeffs == 6
    assert LocalizeStepper(scenario, paper_model, seed=0).controller.basis.n_coeffs == 6
    assert LocalizeStepper(paper, paper_model, seed=0).controller.basis.n_coeffs == 10
