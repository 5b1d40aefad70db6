"""Queries of a frozen model: ``ergoloc predict``.

Recommended import::

    from ergoloc.experiments.predict import load_model, predict_points
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ergoloc.models import GridModel
from ergoloc.validation import check_array


def load_model(path) -> GridModel:
    """Load a ``model.npz`` written by stage 1 (one-line ``ValueError`` when unusable)."""
    return GridModel.load(path)


def read_points(path, dim: int) -> np.ndarray:
    """Points from a headerless CSV with ``dim`` columns, shape (N, dim).

    Raises
    ------
    ValueError
        ``points: ...`` when the file is missing, not numeric, has the wrong
        number of columns or non-finite values.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"points: no such file {str(path)!r}")
    try:
        table = np.loadtxt(path, delimiter=",", ndmin=2)
    except ValueError as err:
        raise ValueError(f"points: {str(path)!r} is not a numeric CSV ({err})") from None
    if table.size == 0:
        return np.zeros((0, dim))
    if table.shape[1] != dim:
        raise ValueError(f"points: expected {dim} columns (x,y{',z' if dim == 3 else ''}) for a "
                         f"{dim}-D model, got {table.shape[1]}")
    return check_array("points", table)


def predict_points(model_path, points_path) -> np.ndarray:
    """p(y = 1 | s) of a frozen model at the points of a CSV file, shape (N,)."""
    model = load_model(model_path)
    return model.contact_likelihood(read_points(points_path, model.dim))
