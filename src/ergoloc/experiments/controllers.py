"""Controllers of the experiments and how each is informed.

Every controller drives the robot through ``reset(x0)`` and ``control(x)``.
They differ in what they are told about the task:

- ``ergodic`` (paper Algorithm 1): coefficients phi_k of a target density on
  the search box (stage 1: the contact likelihood mixed with the uniform
  density; stage 2: the expected information density);
- ``eer`` (Sec. VII-C): a score over candidate points (stage 1: entropy of the
  model's prediction; stage 2: mutual information between the reading and
  theta), and every reading so it can replan when the reading flips;
- ``random`` and ``lawnmower``: nothing.

:class:`InformedController` hides the difference from the stage loops: a loop
calls ``inform(density=..., score=...)`` with whichever it computed, and
``observe(readings)`` after each step.

Recommended import::

    from ergoloc.experiments.controllers import CONTROLLERS, InformedController, check_controllers
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ergoloc.baselines import make_baseline
from ergoloc.ergodic import CosineBasis, ErgodicSAC
from ergoloc.experiments.choices import CONTROLLERS
from ergoloc.validation import check_choice

__all__ = ["CONTROLLERS", "InformedController", "check_controllers"]


def check_controllers(names) -> tuple[str, ...]:
    """The controllers of a comparison: at least one, distinct, each a known name.

    Raises
    ------
    ValueError
        ``controller: ...`` otherwise.
    """
    names = tuple(names)
    if not names or any(n not in CONTROLLERS for n in names) or len(set(names)) != len(names):
        raise ValueError(f"controller: must be distinct names among {', '.join(CONTROLLERS)}, "
                         f"got {', '.join(names) or 'none'}")
    return names


class InformedController:
    """A controller with a uniform way of passing it the stage's information.

    Parameters
    ----------
    name : {"ergodic", "eer", "random", "lawnmower"}
    dynamics : ergoloc.dynamics.ControlAffine
    lower, upper : array_like, shape (v,)
        Search box.
    dt : float
        Control period in seconds.
    rng : numpy.random.Generator
        Controller randomness (EER candidates, random walk).
    n_coeffs : int
        Cosine coefficients per axis of the ergodic controller.
    params : dict, optional
        Extra constructor parameters of the underlying controller.
    """

    def __init__(self, name: str, dynamics, lower, upper, dt: float, rng: np.random.Generator,
                 n_coeffs: int = 10, params: dict | None = None):
        check_choice("controller", name, CONTROLLERS)
        self.name = name
        params = dict(params or {})
        self.basis = None
        if name == "ergodic":
            self.basis = CosineBasis(lower, upper, n_coeffs)
            self.controller = ErgodicSAC(dynamics, self.basis, dt, **params)
            self.controller.set_target(self.basis.uniform_coefficients())
        else:
            self.controller = make_baseline(name, dynamics, lower, upper, dt, rng=rng, **params)

    @property
    def wants_density(self) -> bool:
        """Whether :meth:`inform` uses a density (the ergodic controller)."""
        return self.name == "ergodic"

    @property
    def wants_score(self) -> bool:
        """Whether :meth:`inform` uses a score function (EER)."""
        return self.name == "eer"

    def reset(self, x0, t0: float = 0.0) -> None:
        """Start at state ``x0``."""
        self.controller.reset(x0, t0)

    def inform(self, density: np.ndarray | None = None,
               score: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        """Pass the current target.

        Parameters
        ----------
        density : ndarray, optional
            Target density on a grid of the search box (image convention of
            :mod:`ergoloc.grids`); used by the ergodic controller.
        score : callable, optional
            ``score(points (N, v)) -> (N,)``; used by EER.
        """
        if self.wants_density and density is not None:
            self.controller.set_target(self.basis.coefficients_from_grid(density))
        if self.wants_score and score is not None:
            self.controller.set_score(score)

    def observe(self, readings: np.ndarray) -> None:
        """Tell the controller the readings of the last step (EER replans on a flip)."""
        if self.wants_score and len(readings):
            self.controller.observe(readings)

    def control(self, x) -> np.ndarray:
        """The control for the next ``dt``."""
        return self.controller.control(x)
