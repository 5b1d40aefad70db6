"""Choice between the numpy and the compiled (numba) implementation of a hot loop.

Every hot loop of stage 2 (the global search's node bounds, the history
log-likelihood and the expected information matrix on a gridded model, the
contained prior's check) has
a vectorized numpy implementation, always available, and a compiled one in
:mod:`ergoloc.localization._compiled`, used when the optional extra ``fast``
(numba) is installed.  Both compute the same numbers up to the order of
floating-point sums (tested to tight tolerance).  Compiled code is cached on
disk, so only the first run after an install pays the compile time.

A ``backend`` argument is ``"auto"`` (compiled when available), ``"numpy"``
or ``"numba"`` (an error without the extra).

The largest kernels spread their outer loop over the machine's cores; each
output entry is summed by one thread in a fixed order, so results do not
depend on the number of threads.  Processes that already run one trial per
core call :func:`set_threads` with 1 to avoid oversubscription, and calls
smaller than :data:`PARALLEL_WORK` run on one thread.

Recommended import::

    from ergoloc.localization.backends import check_backend, compiled
"""

from __future__ import annotations

import importlib
import importlib.util

#: Whether the compiled kernels are available (the optional extra "fast" installs numba).
HAVE_NUMBA = importlib.util.find_spec("numba") is not None
#: Accepted values of a ``backend`` argument.
BACKENDS = ("auto", "numpy", "numba")
#: Smallest work (e.g. poses x readings) a call spreads over the cores; smaller calls run
#: the kernel's single-thread twin, which gives the same numbers without waking the other
#: threads (on a loaded machine one pose over a few readings took 48 ms in parallel and
#: 0.07 ms on one thread).
PARALLEL_WORK = 4096


def check_backend(backend: str) -> str:
    """``backend`` if it is 'auto', 'numpy' or 'numba' (the last needs numba installed)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: must be 'auto', 'numpy' or 'numba', got {backend!r}")
    if backend == "numba" and not HAVE_NUMBA:
        raise ValueError("backend: 'numba' needs the optional extra 'ergoloc[fast]'")
    return backend


def use_compiled(backend: str) -> bool:
    """Whether ``backend`` (validated) selects the compiled implementation."""
    return check_backend(backend) != "numpy" and HAVE_NUMBA


def compiled(name: str):
    """The compiled kernel ``name`` of :mod:`ergoloc.localization._compiled` (numba is
    imported, and the kernel loaded from the disk cache or compiled, on first use)."""
    return getattr(importlib.import_module("ergoloc.localization._compiled"), name)


def set_threads(n: int) -> None:
    """Threads of the compiled kernels in this process (no-op without numba)."""
    if HAVE_NUMBA:
        import numba

        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
