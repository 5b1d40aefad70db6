"""The input checks every layer shares, one rule per kind of value.

Each ``check_*`` function validates one value, returns it in its working
type (a float, an int or a float array) and otherwise raises
:class:`InvalidValue` (a ``ValueError``) with one line in one format::

    <field>: must be <rule>, got <value>

so a caller names the field and never writes the rule or the message
again, and code that reports errors at their place (a scenario file's
line) reads the field from the error instead of parsing the message.
Checks that only one class needs (a polygon's edges, a matrix being
positive definite) stay with that class.  This module imports only
numpy and sits at the bottom of the layers with :mod:`ergoloc.names` and
:mod:`ergoloc.grids`.

Recommended import::

    from ergoloc.validation import check_positive, check_noise_rates
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import numpy as np

_SHOWN = 8  # array entries quoted in a message; larger arrays are described by shape

_BOUND_SLACK = 1e-9
"""Relative slack on a bound, for rounding in the code that computed the value."""


class InvalidValue(ValueError):
    """A bad value: ``str(err)`` is ``"<field>: <rule>"``.

    Attributes
    ----------
    field : str
        The value's name, as the caller spelt it (``"sigma2"``, ``"moves[1].at"``).
    rule : str
        What is wrong and what is allowed (``"must be > 0, got -1.0"``).
    """

    def __init__(self, field: str, rule: str):
        super().__init__(f"{field}: {rule}")
        self.field = field
        self.rule = rule


def _show(value) -> str:
    """``value`` as it appears after ``got`` in a message."""
    if isinstance(value, np.ndarray):
        return repr(value.tolist()) if value.size <= _SHOWN else f"an array of shape {value.shape}"
    return repr(value)


def _real(name: str, value, rule: str) -> float:
    """``value`` as a finite float, or the error of ``rule``."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if not ok and isinstance(value, np.ndarray) and value.shape == ():
        ok, value = True, value.item()
    x = float(value) if ok else float("nan")
    if not np.isfinite(x):
        raise InvalidValue(name, f"must be {rule}, got {_show(value)}")
    return x


def check_number(name: str, value) -> float:
    """Return ``value`` as a float if it is a finite real number."""
    return _real(name, value, "finite")


def check_positive(name: str, value, *, allow_inf: bool = False) -> float:
    """Return ``value`` as a float if it is a finite number > 0 (or ``inf`` with
    ``allow_inf``: a timeout that waits for ever, an unbounded input)."""
    if allow_inf and isinstance(value, numbers.Real) and value == math.inf:
        return math.inf
    rule = "> 0 (inf allowed)" if allow_inf else "> 0"
    x = _real(name, value, rule)
    if x <= 0:
        raise InvalidValue(name, f"must be {rule}, got {_show(value)}")
    return x


def check_non_negative(name: str, value) -> float:
    """Return ``value`` as a float if it is a finite number >= 0."""
    x = _real(name, value, ">= 0")
    if x < 0:
        raise InvalidValue(name, f"must be >= 0, got {_show(value)}")
    return x


def check_interval(name: str, value, low: float, high: float, *,
                   closed: str = "left") -> float:
    """Return ``value`` as a float if it lies in the interval from ``low`` to ``high``.

    Parameters
    ----------
    name : str
        The field named in the message.
    value : float
        The value to check.
    low, high : float
        The ends of the interval.
    closed : {"left", "right", "both", "neither"}
        Which ends belong to it: ``"left"`` is ``[low, high)``.
    """
    left = closed in ("left", "both")
    right = closed in ("right", "both")
    rule = f"in {'[' if left else '('}{low:g}, {high:g}{']' if right else ')'}"
    x = _real(name, value, rule)
    above = x >= low if left else x > low
    below = x <= high if right else x < high
    if not (above and below):
        raise InvalidValue(name, f"must be {rule}, got {_show(value)}")
    return x


def check_rate(name: str, value) -> float:
    """Return a probability of an event that may not be certain, in ``[0, 1)``."""
    return check_interval(name, value, 0.0, 1.0)


def check_noise_rates(false_positive, false_negative) -> tuple[float, float]:
    """Return the two sensor noise rates if each is in ``[0, 1)`` and their sum < 1.

    At ``fp + fn = 1`` a reading is independent of contact: it carries no
    information.
    """
    fp = check_rate("false_positive", false_positive)
    fn = check_rate("false_negative", false_negative)
    if fp + fn >= 1.0:
        raise InvalidValue("false_positive", f"must be < 1 - false_negative = {1.0 - fn:g} "
                           f"(a reading carries no information at fp + fn = 1), got {fp!r}")
    return fp, fn


def check_probabilities(name: str, value, ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a float array (of ``ndim`` dimensions, any if None) whose
    entries are all in [0, 1]."""
    arr = np.asarray(value, dtype=float)
    if ndim is not None and arr.ndim != ndim:
        raise InvalidValue(name, f"must be a {ndim}-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > 1):
        raise InvalidValue(name, "probabilities must lie in [0, 1]")
    return arr


def check_integer(name: str, value, minimum: int = 0) -> int:
    """Return ``value`` as an int if it is an integer (not a bool) >= ``minimum``."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if not ok or value < minimum:
        raise InvalidValue(name, f"must be an integer >= {minimum}, got {_show(value)}")
    return int(value)


def check_event_times(name: str, times, end: float | None = None, key: str = "") -> np.ndarray:
    """Return times of events (s) if each is finite, > 0, below ``end`` and after the last.

    The message names the entry: ``"<name>[i]<key>: ..."`` (e.g. ``moves[1].at``).
    """
    out = np.empty(len(times))
    for i, value in enumerate(times):
        field = f"{name}[{i}]{key}"
        out[i] = x = check_positive(field, value)
        if end is not None and x >= end:
            raise InvalidValue(field, f"must be < {end:g}, got {_show(value)}")
        if i and x <= out[i - 1]:
            raise InvalidValue(field, f"must be > {name}[{i - 1}]{key} = {out[i - 1]:g} "
                               f"(strictly increasing), got {_show(value)}")
    return out


def check_flag(name: str, value) -> bool:
    """Return ``value`` if it is a bool (``true`` or ``false`` in a scenario file)."""
    if not isinstance(value, bool):
        raise InvalidValue(name, f"must be true or false, got {_show(value)}")
    return value


def check_choice(name: str, value, choices):
    """Return ``value`` if it is one of ``choices``."""
    if value not in choices:
        listed = ", ".join(str(c) for c in choices)
        raise InvalidValue(name, f"must be one of {listed}, got {_show(value)}")
    return value


def check_text(name: str, value) -> str:
    """Return ``value`` if it is a non-empty string (a name, a topic)."""
    if not isinstance(value, str) or not value:
        raise InvalidValue(name, f"must be a non-empty string, got {_show(value)}")
    return value


def check_generator(name: str, rng) -> np.random.Generator:
    """Return ``rng`` if it is a ``numpy.random.Generator``."""
    if not isinstance(rng, np.random.Generator):
        raise InvalidValue(name, f"must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def check_settings(name: str, value, cls: type):
    """Return a settings object of the dataclass ``cls`` from ``None``, a mapping or one.

    ``None`` gives the defaults, a mapping the keyword arguments of ``cls``
    (its own checks run and raise as they do), an instance of ``cls`` is
    returned as it is.
    """
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if isinstance(value, Mapping):
        try:
            return cls(**value)
        except TypeError as err:
            raise InvalidValue(name, f"unknown setting ({err})") from err
    raise InvalidValue(name, f"must be a {cls.__name__} or a mapping, got {type(value).__name__}")


def check_instance(name: str, value, cls: type):
    """Return ``value`` if it is an instance of ``cls``."""
    if not isinstance(value, cls):
        raise InvalidValue(name, f"must be a {cls.__name__}, got {type(value).__name__}")
    return value


def _shape_text(shape) -> str:
    dims = ", ".join("N" if n is None else str(n) for n in shape)
    return f"({dims},)" if len(shape) == 1 else f"({dims})"


def check_array(name: str, value, shape=None) -> np.ndarray:
    """Return ``value`` as a finite float array, of ``shape`` if one is given.

    Parameters
    ----------
    name : str
        The field named in the message.
    value : array_like
        The values to check.
    shape : tuple of (int or None), optional
        The required shape; ``None`` entries match any length.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidValue(name, f"must be a numeric array, got {_show(value)}") from None
    if shape is not None and (arr.ndim != len(shape) or any(
            n is not None and n != m for n, m in zip(shape, arr.shape, strict=True))):
        raise InvalidValue(name, f"must have shape {_shape_text(shape)}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidValue(name, f"must be finite, got {_show(arr)}")
    return arr


def check_positive_array(name: str, value, shape=None) -> np.ndarray:
    """Return ``value`` as a finite float array (of ``shape``) whose entries are all > 0."""
    arr = check_array(name, value, shape)
    if np.any(arr <= 0):
        raise InvalidValue(name, f"every entry must be > 0, got {_show(arr)}")
    return arr


def check_bounded(name: str, value, bound, bound_name: str, shape=None) -> np.ndarray:
    """Return ``value`` as a finite float array (of ``shape``) with every ``|value_i| <= bound_i``.

    Parameters
    ----------
    name : str
        The field named in the message (a control ``u``).
    value : array_like
        The values to check.
    bound : float or array_like
        The bound of each entry (broadcast against ``value``), > 0; a value
        beyond it by a relative ``1e-9`` (rounding) is still accepted.
    bound_name : str
        The bound's own field, quoted in the message (``u_max``).
    shape : tuple of (int or None), optional
        The required shape, as in :func:`check_array`.
    """
    arr = check_array(name, value, shape)
    limit = np.asarray(bound, dtype=float)
    if np.any(np.abs(arr) > limit * (1.0 + _BOUND_SLACK)):
        raise InvalidValue(name, f"must satisfy |{name}_i| <= {bound_name} = {_show(limit)}, "
                           f"got {_show(arr)}")
    return arr


def check_weights(name: str, value, n: int) -> np.ndarray:
    """Return ``n`` weights as a float array if they are finite, >= 0 and not all zero
    (not normalized)."""
    arr = check_array(name, value, (n,))
    if np.any(arr < 0) or not arr.sum() > 0:
        raise InvalidValue(name, f"must be >= 0 with a positive sum, got {_show(arr)}")
    return arr


def check_box(lower, upper, *, names=("lower", "upper"),
              dim: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return an axis-aligned box as two finite float arrays of shape ``(v,)``.

    Parameters
    ----------
    lower, upper : array_like
        The corners; ``lower < upper`` on every axis.
    names : (str, str) or str
        The fields of the two corners named in the messages, or one name
        when the box is a single field (``"bounds"``).
    dim : int, optional
        The required number of coordinates (any ``v >= 1`` when None).
    """
    one = isinstance(names, str)
    low_name, high_name = (names, names) if one else names
    lo = check_array(low_name, np.asarray(lower, dtype=float).reshape(-1))
    hi = check_array(high_name, np.asarray(upper, dtype=float).reshape(-1))
    if dim is not None:
        for name, arr in ((low_name, lo), (high_name, hi)):
            if arr.shape != (dim,):
                raise InvalidValue(name, f"must have shape ({dim},), got shape {arr.shape}")
    elif lo.size != hi.size or lo.size == 0:
        raise InvalidValue(high_name, "must have as many coordinates (>= 1) as "
                           f"{'lower' if one else low_name}, got {hi.size} and {lo.size}")
    if np.any(lo >= hi):
        rule = "lower < upper" if one else f"> {low_name}"
        raise InvalidValue(high_name, f"must be {rule} on every axis, got "
                           f"lower={lo.tolist()} upper={hi.tolist()}")
    return lo, hi
