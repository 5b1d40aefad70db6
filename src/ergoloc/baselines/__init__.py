"""Baseline controllers compared against ergodic control (paper Sec. VII-C, Fig. 6).

Every controller drives the same robot (``ergoloc.dynamics`` single or double
integrator) with the same input limits and has the interface of the ergodic
controller: ``reset(x0, t0=0.0)`` and ``control(x) -> u`` (the control for the
next ``dt``, ``|u_i| <= u_max[i]``).

- ``"eer"``: :class:`EERController`, greedy expected entropy reduction over
  200 uniform candidates, tracked with :class:`LQRTracker`; scores from
  :mod:`ergoloc.baselines.entropy`.
- ``"random"``: :class:`RandomWalkController`, a reflecting random walk.
- ``"lawnmower"``: :class:`LawnmowerController`, a boustrophedon sweep.

Recommended import::

    from ergoloc.baselines import make_baseline
"""

from __future__ import annotations

from ergoloc.baselines.eer import EERController
from ergoloc.baselines.entropy import prediction_entropy
from ergoloc.baselines.lawnmower import LawnmowerController, boustrophedon_waypoints
from ergoloc.baselines.lqr import LQRTracker
from ergoloc.baselines.random_walk import RandomWalkController
from ergoloc.names import BASELINES
from ergoloc.validation import check_choice

__all__ = [
    "BASELINES",
    "EERController",
    "LQRTracker",
    "LawnmowerController",
    "RandomWalkController",
    "boustrophedon_waypoints",
    "make_baseline",
    "prediction_entropy",
]


def make_baseline(name: str, dynamics, lower, upper, dt: float, rng=None, **params):
    """Build a baseline controller by name.

    Parameters
    ----------
    name : {"eer", "random", "lawnmower"}
    dynamics : ergoloc.dynamics.ControlAffine
        Single or double integrator.
    lower, upper : array_like, shape (v,)
        Search box.
    dt : float
        Control period in seconds.
    rng : numpy.random.Generator, optional
        Required by ``"eer"`` and ``"random"``; not used by the deterministic
        ``"lawnmower"`` (accepted so every baseline is built the same way).
    **params
        Keyword arguments of the controller class.

    Returns
    -------
    EERController | RandomWalkController | LawnmowerController
    """
    check_choice("name", name, BASELINES)
    if name == "eer":
        return EERController(dynamics, lower, upper, dt, rng, **params)
    if name == "random":
        return RandomWalkController(dynamics, lower, upper, dt, rng, **params)
    return LawnmowerController(dynamics, lower, upper, dt, **params)
