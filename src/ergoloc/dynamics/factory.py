"""Construct a dynamics model by name.

Recommended import::

    from ergoloc.dynamics import make_dynamics
"""

from __future__ import annotations

from ergoloc.dynamics.base import ControlAffine
from ergoloc.dynamics.integrators import DoubleIntegrator, SingleIntegrator
from ergoloc.dynamics.unicycle import Unicycle
from ergoloc.names import DYNAMICS as DYNAMICS_NAMES
from ergoloc.validation import check_choice


def make_dynamics(name: str, dim: int = 2, u_max=None) -> ControlAffine:
    """Build ``single_integrator``, ``double_integrator`` or ``unicycle``.

    Parameters
    ----------
    name : str
        One of :data:`DYNAMICS_NAMES`.
    dim : int
        Number of explored coordinates (2 or 3; the unicycle is planar).
    u_max : float or array_like, optional
        Input bound, see the model classes; ``None`` takes the model's
        default (1 for the integrators, ``(1, 3)`` for the unicycle).

    Raises
    ------
    ValueError
        For an unknown name or a dimension the model does not support.
    """
    check_choice("dynamics", name, DYNAMICS_NAMES)
    kwargs = {} if u_max is None else {"u_max": u_max}
    if name == "single_integrator":
        return SingleIntegrator(dim, **kwargs)
    if name == "double_integrator":
        return DoubleIntegrator(dim, **kwargs)
    if dim != 2:
        raise ValueError(f"dim: the unicycle is planar, must be 2, got {dim}")
    return Unicycle(**kwargs)
