"""Runs compute with one thread in BLAS and OpenMP, whatever the caller's limits."""

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits

from ergoloc.experiments.explore import explore
from ergoloc.experiments.explore_stepper import ExploreStepper
from ergoloc.experiments.threads import ThreadLimit, one_thread


def _threads() -> set[int]:
    return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


def test_a_thread_limit_holds_inside_and_restores_after():
    limit = ThreadLimit()
    with threadpool_limits(limits=2, user_api="blas"):
        before = _threads()
        with limit():
            assert _threads() == {1}
        assert _threads() == before == {2}


def test_one_thread_decorates_a_function():
    @one_thread
    def inside(x):
        """Doc kept."""
        return x, _threads()

    with threadpool_limits(limits=2, user_api="blas"):
        assert inside(3) == (3, {1})
    assert inside.__doc__ == "Doc kept."


def test_a_stage_function_runs_on_one_thread(paper):
    seen = []
    with threadpool_limits(limits=2, user_api="blas"):
        explore(paper, seed=1, duration=0.5, learner="svm",
                progress=lambda step, steps: seen.append(_threads()))
    assert seen and all(s == {1} for s in seen)


def test_a_stepper_steps_on_one_thread_when_driven_by_hand(paper):
    stepper = ExploreStepper(paper, seed=1, duration=0.5, learner="svm")
    seen = []
    control = stepper.controller.control
    stepper.controller.control = lambda x: (seen.append(_threads()), control(x))[1]
    with threadpool_limits(limits=2, user_api="blas"):
        stepper.reset()
        while not stepper.done:
            stepper.step(stepper.control())
        model = stepper.frozen_model()
    stepper.close()
    assert len(seen) == stepper.steps and all(s == {1} for s in seen)
    ran = explore(paper, seed=1, duration=0.5, learner="svm")
    np.testing.assert_array_equal(model.values, ran.model.values)
