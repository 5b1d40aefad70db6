"""Independent random streams of one trial.

A trial's randomness comes from one integer seed, split with
:class:`numpy.random.SeedSequence` into named child streams so that, e.g.,
changing the number of particles does not change the sensor noise.  The same
seed and settings repeat a trial bit for bit, serially or in any worker.

Recommended import::

    from ergoloc.experiments.streams import trial_streams
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_integer

#: Names of the streams of a trial, in spawn order (append only: order fixes the streams).
STREAMS = ("sensor", "controller", "learner", "filter", "eid", "robot", "faults")


def trial_streams(seed: int, stage: str) -> dict[str, np.random.Generator]:
    """Named generators of one stage of a trial.

    Parameters
    ----------
    seed : int >= 0
        The trial seed.
    stage : {"explore", "localize"}
        Stages draw from different branches of the seed.

    Returns
    -------
    dict of str -> numpy.random.Generator
        One generator per name in :data:`STREAMS`.
    """
    check_integer("seed", seed, 0)
    branch = {"explore": 1, "localize": 2}.get(stage)
    if branch is None:
        raise ValueError(f"stage: must be 'explore' or 'localize', got {stage!r}")
    children = np.random.SeedSequence([int(seed), branch]).spawn(len(STREAMS))
    return {name: np.random.default_rng(child) for name, child in zip(STREAMS, children,
                                                                       strict=True)}


def sweep_generator(seed: int) -> np.random.Generator:
    """The generator that draws the true transforms of a sweep (its own seed branch)."""
    check_integer("seed", seed, 0)
    return np.random.default_rng(np.random.SeedSequence([int(seed), 3]))


#: Streams of a generated layout: what it holds, its geometry, the rest (noise, starts, theta)
#: and the poses of its moves (append only: order fixes the streams).
LAYOUT_STREAMS = ("plan", "geometry", "rest", "moves")


def layout_streams(seed: int) -> dict[str, np.random.Generator]:
    """Named generators that draw generated layout ``seed`` (their own seed branch)."""
    check_integer("seed", seed, 0)
    children = np.random.SeedSequence([int(seed), 4]).spawn(len(LAYOUT_STREAMS))
    return {name: np.random.default_rng(child) for name, child in zip(LAYOUT_STREAMS, children,
                                                                       strict=True)}


def control_steps(duration: float, dt: float) -> int:
    """Number of control steps of a run, ``round(duration / dt)``, at least one.

    Raises
    ------
    ValueError
        ``duration: ...`` when the duration is shorter than half a step.
    """
    steps = int(round(duration / dt))
    if steps < 1:
        raise ValueError(f"duration: must cover at least one control step of dt = {dt} s, "
                         f"got {duration}")
    return steps


def integer_seed(rng: np.random.Generator) -> int:
    """A 31-bit integer drawn from ``rng`` for libraries that take ``random_state`` ints."""
    return int(rng.integers(0, 2**31 - 1))
