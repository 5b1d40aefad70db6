"""Atomic run directories.

A run writes all of its outputs into a hidden temporary directory beside the
target and renames it onto the target only when everything has been written,
so a failed run leaves nothing behind::

    with run_directory(out) as tmp:
        write_csv(tmp / "trajectory.csv", ["t", "x"], rows)
        write_json(tmp / "metrics.json", metrics)

The target must not exist or be an empty directory (an existing run is never
overwritten).

Recommended import::

    from ergoloc.experiments.rundir import run_directory, write_csv, write_json
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np


def check_target(out, replaceable: Callable[[Path], bool] | None = None) -> Path:
    """Validate a run directory target: parent exists, target absent or an empty directory.

    Parameters
    ----------
    out : path-like
    replaceable : callable, optional
        ``replaceable(target) -> bool``: an existing target for which it is
        true may be replaced too (e.g. a previous output of the same command).

    Raises
    ------
    ValueError
        If the target exists as a file or a non-empty, non-replaceable
        directory, or its parent directory does not exist.
    """
    target = Path(out)
    empty_dir = target.is_dir() and not any(target.iterdir())
    if target.exists() and not (empty_dir or (replaceable is not None and replaceable(target))):
        raise ValueError(f"out: {str(target)!r} already exists and is not an empty directory")
    if not target.parent.is_dir():
        raise ValueError(f"out: parent directory {str(target.parent)!r} does not exist")
    return target


@contextlib.contextmanager
def run_directory(out, replaceable: Callable[[Path], bool] | None = None) -> Iterator[Path]:
    """Yield a temporary directory that becomes ``out`` when the block succeeds.

    On an exception the temporary directory is removed and the exception
    propagates; ``out`` is left as it was.  ``replaceable`` is as in
    :func:`check_target`; a replaceable target is removed only once the new
    directory is complete.
    """
    target = check_target(out, replaceable)
    tmp = target.parent / f".{target.name}.{secrets.token_hex(6)}.tmp"
    tmp.mkdir()
    try:
        yield tmp
        if target.exists():
            shutil.rmtree(target)
        os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _plain(value):
    """JSON-serializable form of numpy scalars and arrays."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"metrics: cannot write {type(value).__name__} as JSON")


def write_json(path, data: dict) -> Path:
    """Write ``data`` as indented JSON (numpy values converted); returns the path."""
    path = Path(path)
    path.write_text(json.dumps(data, indent=2, default=_plain, allow_nan=False) + "\n")
    return path


def write_csv(path, header: Sequence[str], rows) -> Path:
    """Write a numeric table with a header row.

    Parameters
    ----------
    path : path-like
    header : sequence of str, length c
    rows : array_like, shape (r, c)
    """
    table = np.asarray(rows, dtype=float)
    if table.ndim != 2 or table.shape[1] != len(header):
        raise ValueError(f"rows: must have shape (r, {len(header)}), got {table.shape}")
    path = Path(path)
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return path
