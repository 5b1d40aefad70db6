"""Input validation shared by the plotting functions.

Every check converts its input to a float array, verifies shape and values,
and raises ``ValueError`` with a one-line message that starts with the
argument name, e.g. ``"trajectory: must have shape (T, 2), got (5,)"``.
Nothing is clipped or reshaped silently.

Recommended import::

    from ergoloc.viz import _checks as check
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ergoloc.validation import check_array, check_box, check_integer, check_number, check_positive


def as_float(name: str, value: Any) -> np.ndarray:
    """Convert ``value`` to a float array, naming ``name`` if that fails."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a numeric array, got {type(value).__name__}") from None


def finite(name: str, arr: np.ndarray) -> np.ndarray:
    """Return ``arr`` after checking that every entry is finite."""
    return check_array(name, arr)


def scalar(name: str, value: Any, *, positive: bool = False) -> float:
    """A finite float, optionally required to be > 0."""
    return (check_positive if positive else check_number)(name, value)


def integer(name: str, value: Any, low: int, high: int) -> int:
    """An int in ``[low, high]`` (bools rejected)."""
    check_integer(name, value, low)
    if int(value) > high:
        raise ValueError(f"{name}: must be an integer in [{low}, {high}], got {int(value)}")
    return int(value)


def box(lower: Any, upper: Any, dim: int, names: tuple[str, str] = ("lower", "upper")
        ) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds of shape ``(dim,)`` each, finite, with ``lower < upper``."""
    return check_box(as_float(names[0], lower), as_float(names[1], upper), names=names, dim=dim)


def points(name: str, value: Any, dim: int, label: str = "N") -> np.ndarray:
    """Finite points of shape ``(N, dim)``; ``N = 0`` is allowed (also as an empty list)."""
    arr = as_float(name, value)
    if arr.shape == (0,):
        arr = arr.reshape(0, dim)
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValueError(f"{name}: must have shape ({label}, {dim}), got {arr.shape}")
    return finite(name, arr)


def grid(name: str, value: Any, ndim: int, labels: str) -> np.ndarray:
    """A finite, non-negative gridded array with ``ndim`` axes of length >= 1.

    ``labels`` names the axes for the message, e.g. ``"ny, nx"``.
    """
    arr = as_float(name, value)
    if arr.ndim != ndim or min(arr.shape) < 1:
        raise ValueError(f"{name}: must have shape ({labels}) with every size >= 1, "
                         f"got {arr.shape}")
    finite(name, arr)
    if np.any(arr < 0):
        raise ValueError(f"{name}: must be >= 0 everywhere, got min {float(arr.min())}")
    return arr


def series(name: str, value: Any, n: int | None = None, label: str = "T") -> np.ndarray:
    """A finite 1-D array, of length ``n`` if given."""
    arr = as_float(name, value)
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        size = label if n is None else f"{label},) = ({n}"
        raise ValueError(f"{name}: must have shape ({size},), got {arr.shape}")
    return finite(name, arr)


def times(name: str, value: Any, n: int | None = None, label: str = "T") -> np.ndarray:
    """Finite, non-decreasing times of shape ``(n,)`` (any length if ``n`` is None)."""
    arr = series(name, value, n, label)
    if np.any(np.diff(arr) < 0):
        raise ValueError(f"{name}: must be non-decreasing")
    return arr


def nonempty_times(name: str, value: Any) -> np.ndarray:
    """Finite, non-decreasing times of shape ``(T,)`` with ``T >= 1``."""
    arr = times(name, value)
    if arr.size == 0:
        raise ValueError(f"{name}: must have at least one entry")
    return arr


def timed_path(trajectory: Any, traj_t: Any, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """A trajectory ``(T, dim)`` and its non-decreasing times ``(T,)`` (``T = 0`` allowed)."""
    traj = points("trajectory", trajectory, dim, "T")
    return traj, times("traj_t", traj_t, traj.shape[0])


def frame_list(name: str, value: Any, items: str, max_count: int | None = None) -> Sequence:
    """A non-empty list (not an array or str) of at most ``max_count`` entries.

    ``items`` describes the entries for the message, e.g. ``"dicts"``.
    """
    if isinstance(value, np.ndarray | str) or not isinstance(value, Sequence) or not value:
        raise ValueError(f"{name}: must be a non-empty list of {items}")
    if max_count is not None and len(value) > max_count:
        raise ValueError(f"{name}: at most {max_count} allowed, got {len(value)}; "
                         f"subsample before calling")
    return value


def outline_list(name: str, value: Any) -> list[np.ndarray]:
    """A sequence of closed outlines, each of shape ``(n, 2)`` with ``n >= 3``."""
    if isinstance(value, np.ndarray) or not isinstance(value, Sequence):
        raise ValueError(f"{name}: must be a list of (n, 2) arrays, got {type(value).__name__}")
    out = []
    for i, item in enumerate(value):
        arr = as_float(f"{name}[{i}]", item)
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 3:
            raise ValueError(f"{name}[{i}]: must have shape (n, 2) with n >= 3, got {arr.shape}")
        out.append(finite(f"{name}[{i}]", arr))
    return out


def belief(name: str, value: Any) -> list[list[np.ndarray]]:
    """Belief samples: one list of transformed outlines per sampled particle."""
    if isinstance(value, np.ndarray) or not isinstance(value, Sequence):
        raise ValueError(f"{name}: must be a list (one entry per particle) of lists of (n, 2) "
                         f"arrays, got {type(value).__name__}")
    return [outline_list(f"{name}[{p}]", particle) for p, particle in enumerate(value)]


def alphas(name: str, value: Any, n_particles: int) -> np.ndarray:
    """Per-particle opacities of shape ``(n_particles,)`` in ``[0, 1]``.

    ``None`` gives ``clip(2 / P, 0.04, 0.5)`` for every particle, so that a
    consensus of many samples reads as an opaque shape.
    """
    if value is None:
        return np.full(n_particles, np.clip(2.0 / max(n_particles, 1), 0.04, 0.5))
    arr = finite(name, as_float(name, value))
    if arr.ndim == 0:
        arr = np.full(n_particles, float(arr))
    if arr.shape != (n_particles,):
        raise ValueError(f"{name}: must be a number or have shape (P,) = ({n_particles},), "
                         f"got {arr.shape}")
    if np.any((arr < 0) | (arr > 1)):
        raise ValueError(f"{name}: must lie in [0, 1]")
    return arr


def record(name: str, value: Any, required: set[str], optional: set[str]) -> Mapping[str, Any]:
    """A mapping with exactly the ``required`` keys and any of the ``optional`` ones."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name}: must be a dict, got {type(value).__name__}")
    missing = sorted(required - set(value))
    if missing:
        raise ValueError(f"{name}: missing key {missing[0]!r}")
    unknown = sorted(set(value) - required - optional)
    if unknown:
        raise ValueError(f"{name}: unknown key {unknown[0]!r}; allowed keys are "
                         f"{sorted(required | optional)}")
    return value
