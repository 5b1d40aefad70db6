"""Construct a dynamics model by name.

Recommended import::

    from ergoloc.dynamics import make_dynamics
"""

from __future__ import annotations

from ergoloc.dynamics.base import ControlAffine
from ergoloc.dynamics.integrators import DoubleIntegrator, SingleIntegrator
from ergoloc.dynamics.unicycle import Unicycle

DYNAMICS_NAMES = ("single_integrator", "double_integrator", "unicycle")


def make_dynamics(name: str, dim: int = 2, u_max=1.0) -> ControlAffine:
    """Build ``single_integrator``, ``double_integrator`` or ``unicycle``.

    Parameters
    ----------
    name : str
        One of :data:`DYNAMICS_NAMES`.
    dim : int
        Number of explored coordinates (2 or 3; the unicycle is planar).
    u_max : float or array_like
        Input bound, see the model classes.

    Raises
    ------
    ValueError
        For an unknown name or a dimension the model does not support.
    """
    if name == "single_integrator":
        return SingleIntegrator(dim, u_max)
    if name == "double_integrator":
        return DoubleIntegrator(dim, u_max)
    if name == "unicycle":
        if dim != 2:
            raise ValueError(f"dim: the unicycle is planar, must be 2, got {dim}")
        return Unicycle(u_max)
    raise ValueError(f"dynamics: must be one of {', '.join(DYNAMICS_NAMES)}, got {name!r}")
