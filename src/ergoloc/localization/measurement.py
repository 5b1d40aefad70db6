"""Access to a frozen measurement model p(y = 1 | s_bar) in its own frame P.

The localization layer consumes any object with the attributes

- ``lower``, ``upper``, ``centre`` : arrays of shape (v,), ``v`` = 2 or 3, the
  model domain (a box in P) and its centre ``c_P`` used by
  :mod:`ergoloc.world.transform` (``v = 2``) and
  :mod:`ergoloc.world.transform3` (``v = 3``);
- ``contact_likelihood(points (N, v)) -> (N,)`` : p(y = 1 | s_bar);
- ``contact_likelihood_gradient(points (N, v)) -> (N, v)`` : dp/ds_bar;
- for contact-set proposals also ``values`` : the p grid in the image
  convention of :mod:`ergoloc.grids` over ``[lower, upper]``.

:class:`ergoloc.models.grid.GridModel` is the production implementation.
Outside the model domain the environment is taken as free space (paper
Sec. VI: the model only describes what was explored in P), so the helpers
here return ``p = 0`` and a zero gradient there whatever the model returns.

Recommended import::

    from ergoloc.localization.measurement import check_model, model_probability
"""

from __future__ import annotations

import numpy as np


def check_model(model, *, need_grid: bool = False) -> None:
    """Check that ``model`` has the attributes the localization layer needs.

    Parameters
    ----------
    model : object
        Duck-typed measurement model (see the module docstring).
    need_grid : bool
        Also require the ``values`` grid (contact-set proposals).

    Raises
    ------
    ValueError
        If an attribute is missing or has the wrong shape.
    """
    for name in ("contact_likelihood", "contact_likelihood_gradient"):
        if not callable(getattr(model, name, None)):
            raise ValueError(f"model: must have a callable {name}(points)")
    dim = model_dim(model)
    for name in ("lower", "upper", "centre"):
        value = getattr(model, name, None)
        if value is None or np.shape(value) != (dim,):
            raise ValueError(f"model: {name} must be an array of shape (2,) or (3,) like "
                             f"lower, got {None if value is None else np.shape(value)}")
    if np.any(np.asarray(model.lower, dtype=float) >= np.asarray(model.upper, dtype=float)):
        raise ValueError("model: lower must be < upper on every axis")
    if need_grid:
        values = getattr(model, "values", None)
        if values is None or np.ndim(values) != dim:
            raise ValueError(f"model: values must be a {dim}-D p grid (image convention)")


def model_dim(model) -> int:
    """Dimension ``v`` of a model's frame P (the length of its ``lower``): 2 or 3."""
    dim = int(np.size(getattr(model, "lower", ())))
    if dim not in (2, 3):
        raise ValueError(f"model: lower must be an array of shape (2,) or (3,), got "
                         f"{np.shape(getattr(model, 'lower', None))}")
    return dim


def model_cell(model) -> float:
    """Largest cell width of a gridded model's ``values`` (domain units)."""
    return float(np.max((np.asarray(model.upper) - np.asarray(model.lower))
                        / np.asarray(np.shape(model.values)[::-1])))


def inside_domain(model, points) -> np.ndarray:
    """Whether model-frame points lie in the closed box ``[lower, upper]``.

    Parameters
    ----------
    points : ndarray, shape (..., v)

    Returns
    -------
    ndarray of bool, shape (...)
    """
    lo = np.asarray(model.lower, dtype=float)
    hi = np.asarray(model.upper, dtype=float)
    return np.all((points >= lo) & (points <= hi), axis=-1)


def model_probability(model, points) -> np.ndarray:
    """p(y = 1 | s_bar) at model-frame points, 0 outside the domain.

    Parameters
    ----------
    points : ndarray, shape (..., v)
        Model-frame points ``s_bar``.

    Returns
    -------
    ndarray, shape (...)
        Values as returned by the model inside the domain (not clipped).
    """
    flat = points.reshape(-1, points.shape[-1])
    p = np.asarray(model.contact_likelihood(flat), dtype=float).reshape(-1)
    return np.where(inside_domain(model, flat), p, 0.0).reshape(points.shape[:-1])


def model_gradient(model, points) -> tuple[np.ndarray, np.ndarray]:
    """p and dp/ds_bar at model-frame points, both 0 outside the domain.

    Parameters
    ----------
    points : ndarray, shape (..., v)

    Returns
    -------
    p : ndarray, shape (...)
    grad : ndarray, shape (..., v)
    """
    flat = points.reshape(-1, points.shape[-1])
    inside = inside_domain(model, flat)
    p = np.where(inside, np.asarray(model.contact_likelihood(flat), dtype=float).reshape(-1), 0.0)
    grad = np.asarray(model.contact_likelihood_gradient(flat), dtype=float).reshape(flat.shape)
    grad = np.where(inside[:, None], grad, 0.0)
    return p.reshape(points.shape[:-1]), grad.reshape(points.shape)
