"""Figures drawn in worker processes while the main process goes on computing.

A run spends a good part of its wall time drawing (the demo: 0.7 s for the
stage-1 figures and 1.4 s for stage 2's, against 1.9 s and 2.3 s for the
stages themselves), and a stage computes mostly on one thread
(:mod:`ergoloc.experiments.threads`).  :class:`FigureWorkers` hands figure
jobs to worker processes, so that the demo draws stage 1's figures while
stage 2 runs, and stage 2's animation while it draws the plots itself.

Workers are started with the ``spawn`` method (safe whatever threads the main
process runs, and the default on macOS and Windows) as soon as the block is
entered, and import the drawing code while the first stage computes.  Like
every ``spawn`` pool, they import the main module again: a script that uses
them keeps its work under ``if __name__ == "__main__":``.  With ``workers=0``
every job runs at once in the calling process instead; the files written are
the same either way.  A job's exception is raised again by
:meth:`FigureWorkers.wait` (or on leaving the block), so a run whose figures
fail fails as a whole.

On the 2-core machine of the measurements one worker was best: `run_demo` took
6.7-7.0 s with one, 7.5-7.7 s with two (their start-up competed with stage
1) and 7.5 s drawing everything in the main process.

Recommended import::

    from ergoloc.experiments.figure_workers import FigureWorkers
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor

from ergoloc.validation import check_integer

#: Modules a worker imports when it starts: the drawing code and the result classes.
WORKER_MODULES = ("ergoloc.viz", "ergoloc.experiments.explore", "ergoloc.experiments.localize")


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS reports it)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def default_workers() -> int:
    """One worker with at least two usable cores, else none (draw in the calling process)."""
    return 1 if usable_cores() >= 2 else 0


def _import_worker_modules() -> None:
    for name in WORKER_MODULES:
        importlib.import_module(name)


def _ready() -> bool:
    return True


class FigureWorkers:
    """A ``with`` block whose figure jobs run in worker processes.

    Parameters
    ----------
    workers : int
        Worker processes (>= 0; :func:`default_workers` suits the machine).
        With 0, :meth:`submit` runs each job at once.

    Examples
    --------
    >>> with FigureWorkers(workers=0) as jobs:
    ...     jobs.submit(print, "drawn")
    drawn
    """

    def __init__(self, workers: int):
        self.workers = check_integer("workers", workers, 0)
        self._pool: ProcessPoolExecutor | None = None
        self._futures: list[Future] = []

    def __enter__(self) -> FigureWorkers:
        if self.workers:
            self._pool = ProcessPoolExecutor(
                self.workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=_import_worker_modules)
            # A pool starts its processes on demand: one pending job per worker starts all.
            self._futures = [self._pool.submit(_ready) for _ in range(self.workers)]
        return self

    def submit(self, job: Callable, *args) -> None:
        """Run ``job(*args)`` in a worker (its arguments are pickled), or now without one."""
        if self._pool is None:
            job(*args)
        else:
            self._futures.append(self._pool.submit(job, *args))

    def wait(self) -> None:
        """Wait for every job submitted so far; the first failure is raised again."""
        futures, self._futures = self._futures, []
        for future in futures:
            future.result()

    def __exit__(self, kind, error, trace) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        try:
            if kind is None:
                self.wait()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
