"""Running independent trials serially, in a local process pool or on a Dask cluster.

Every trial function used here is a pure function of its keyword arguments
(seeds included), so the three executors return identical results, always
in task order.  A worker process runs one trial at a time on one thread of
the compiled kernels (:func:`~ergoloc.localization.backends.set_threads`):
the pool, not the kernels, spreads the work over the cores.

Recommended import::

    from ergoloc.experiments.executors import run_tasks
"""

from __future__ import annotations

from collections.abc import Callable

from ergoloc.localization.backends import set_threads
from ergoloc.validation import check_integer


def check_jobs(jobs) -> int:
    """``jobs`` as an integer >= 1 (``ValueError`` naming the field otherwise)."""
    return check_integer("jobs", jobs, 1)


def run_tasks(fn: Callable[..., dict], tasks: list[dict], *, jobs: int = 1,
              dask_scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> list:
    """``[fn(**task) for task in tasks]``, run by the chosen executor.

    Parameters
    ----------
    fn : callable
        A picklable module-level function.
    tasks : list of dict
        Keyword arguments of each call.
    jobs : int >= 1
        Local worker processes (joblib); ignored with ``dask_scheduler``.
    dask_scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``tcp://127.0.0.1:8786``
        (optional extra ``distributed``).
    progress : callable, optional
        ``progress(done, total)`` as calls finish.
    """
    jobs = check_jobs(jobs)
    total = len(tasks)
    results: list = [None] * total

    def report(done: int) -> None:
        if progress is not None:
            progress(done, total)

    if dask_scheduler is not None:
        try:
            from dask.distributed import Client, as_completed
        except ImportError:
            raise ValueError("dask_scheduler: needs the optional extra "
                             "'ergoloc[distributed]'") from None
        with Client(dask_scheduler) as client:
            futures = [client.submit(_single_threaded, fn, task, pure=False) for task in tasks]
            index = {f.key: i for i, f in enumerate(futures)}
            for done, future in enumerate(as_completed(futures), start=1):
                results[index[future.key]] = future.result()
                report(done)
        return results
    if jobs == 1:
        for i, task in enumerate(tasks):
            results[i] = fn(**task)
            report(i + 1)
        return results
    from joblib import Parallel, delayed

    stream = Parallel(n_jobs=jobs, return_as="generator")(
        delayed(_single_threaded)(fn, t) for t in tasks)
    for i, result in enumerate(stream):
        results[i] = result
        report(i + 1)
    return results


def _single_threaded(fn: Callable[..., dict], task: dict):
    """``fn(**task)`` in a worker process, with the compiled kernels on one thread."""
    set_threads(1)
    return fn(**task)
