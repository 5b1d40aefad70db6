"""Control-affine robot models ``x_dot = g(x) + h(x) u`` (paper Eq. 2).

Recommended import::

    from ergoloc.dynamics import ControlAffine, DoubleIntegrator, make_dynamics
"""

from ergoloc.dynamics.base import ControlAffine
from ergoloc.dynamics.factory import DYNAMICS_NAMES, make_dynamics
from ergoloc.dynamics.integrators import DoubleIntegrator, SingleIntegrator
from ergoloc.dynamics.unicycle import Unicycle

__all__ = [
    "DYNAMICS_NAMES",
    "ControlAffine",
    "DoubleIntegrator",
    "SingleIntegrator",
    "Unicycle",
    "make_dynamics",
]
