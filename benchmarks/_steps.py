"""Shared by the stage-2 benchmarks: stepping a run by hand and reading its memory.

A step's cost is its CPU time (``time.process_time``, all threads), which,
unlike wall time, does not depend on what else the machine runs; its wall
time is given beside it.
"""

from __future__ import annotations

import time
from collections.abc import Iterator


def rss_mb() -> float:
    """Resident memory of this process (MB, from ``/proc/self/statm``)."""
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    return pages * 4096 / 2**20


def timed_steps(stepper) -> Iterator[tuple[float, float]]:
    """Reset ``stepper`` and step it to its end; yield each step's (CPU, wall) time in s.

    The caller may stop early; it closes the stepper.
    """
    stepper.reset()
    while not stepper.done:
        cpu, wall = time.process_time(), time.perf_counter()
        stepper.step(stepper.control())
        yield time.process_time() - cpu, time.perf_counter() - wall
