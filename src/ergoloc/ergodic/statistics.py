"""Running time-average statistics ``c_k`` of a trajectory (paper Sec. IV-A).

    c_k = (1 / D) int F_k(x_v(t)) dt,

kept as the running integral ``sum_j dt_j F_k(x_j)`` and the duration
``D = sum_j dt_j``, so each new sample costs ``O(n)``.  With a finite window
``Delta t_E`` only the newest samples whose durations add up to at most the
window are kept (at least the newest one): the samples leaving the window are
subtracted, their basis values being kept in a buffer of bounded length.

Recommended import::

    from ergoloc.ergodic import TrajectoryStatistics
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ergoloc.validation import check_positive


class TrajectoryStatistics:
    """Incremental ``c_k`` of the visited points.

    Parameters
    ----------
    basis : CosineBasis
    window : float, optional
        Length ``Delta t_E`` of the past window in seconds; ``None`` keeps the
        whole history.
    """

    def __init__(self, basis, window: float | None = None):
        if window is not None:
            check_positive("window", window)
        self.basis = basis
        self.window = None if window is None else float(window)
        self.reset()

    def reset(self) -> None:
        """Forget every sample."""
        self._integral = np.zeros(self.basis.size)
        self._duration = 0.0
        self._n = 0
        self._buffer: deque[tuple[float, np.ndarray]] = deque()

    @property
    def integral(self) -> np.ndarray:
        """``sum_j dt_j F_k(x_j)`` over the kept samples, shape ``(n,)`` (read-only view)."""
        view = self._integral.view()
        view.flags.writeable = False
        return view

    @property
    def duration(self) -> float:
        """Total duration ``D`` of the kept samples in seconds."""
        return self._duration

    @property
    def n_samples(self) -> int:
        """Number of kept samples."""
        return self._n

    @property
    def ck(self) -> np.ndarray:
        """Time-averaged coefficients, shape ``(n,)``.

        Raises
        ------
        RuntimeError
            If no sample has been added.
        """
        if self._n == 0:
            raise RuntimeError("ck: no samples recorded yet")
        return self._integral / self._duration

    def add(self, point, dt: float) -> None:
        """Record a point ``(v,)`` visited for ``dt`` seconds."""
        self.add_evaluated(self.basis.evaluate(point)[0], dt)

    def add_evaluated(self, fk: np.ndarray, dt: float) -> None:
        """Record a sample whose basis values ``F_k(x)`` (shape ``(n,)``) are known."""
        check_positive("dt", dt)
        self._integral += dt * fk
        self._duration += dt
        self._n += 1
        if self.window is None:
            return
        self._buffer.append((dt, np.array(fk, dtype=float)))
        limit = self.window * (1.0 + 1e-9)
        while self._n > 1 and self._duration > limit:
            old_dt, old_fk = self._buffer.popleft()
            self._integral -= old_dt * old_fk
            self._duration -= old_dt
            self._n -= 1
