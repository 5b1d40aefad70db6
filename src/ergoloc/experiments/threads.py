"""One thread in the numerical libraries while a run computes, so that a seed repeats bit for bit.

A multi-threaded BLAS splits the sums of a matrix product or a dot product
between its threads, so the last bits of the result depend on how many
threads it uses.  A closed-loop run amplifies such a difference: on one
generated layout, the same seed run with two OpenBLAS threads and with one
gave stage-1 ROC AUCs of 0.877 and 0.948 (the SVM learner's kernel products
differed by 1e-15 after 20 s, and the trajectories diverged).  The worker
processes of a pool run with one thread each, so without this limit a trial
gave one result serially and another in a pool, and a run depended on the
machine's core count.  The matrices of a run are small, so one thread costs
little (the pool, not the libraries, spreads the work over the cores).

:func:`one_thread` limits the BLAS and OpenMP pools (through threadpoolctl,
a dependency of scikit-learn) around a whole run;
:class:`ThreadLimit` does the same cheaply around each step of a stepper
(the libraries are looked up once, when it is made).  The compiled kernels
of :mod:`ergoloc.localization.backends` are independent of their thread
count by construction.

Recommended import::

    from ergoloc.experiments.threads import ThreadLimit, one_thread
"""

from __future__ import annotations

import functools
from collections.abc import Callable

from threadpoolctl import ThreadpoolController


class ThreadLimit:
    """A reusable ``with`` block that runs its body with one thread in BLAS and OpenMP.

    The numerical libraries loaded when it is made are the ones limited, so
    make it after the imports of the computation (for instance in a
    stepper's constructor).
    """

    def __init__(self):
        self._controller = ThreadpoolController()

    def __call__(self):
        """A context manager: one thread inside, the previous limits restored after."""
        return self._controller.limit(limits=1)


def one_thread(fn: Callable) -> Callable:
    """Decorate a run function so that its whole body computes with one library thread."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with ThreadLimit()():
            return fn(*args, **kwargs)

    return wrapper
