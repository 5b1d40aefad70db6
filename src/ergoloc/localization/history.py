"""Compact store of a reading history for static-parameter filtering.

theta is static, so the posterior after ``n`` readings is the prior times
the likelihood of the whole history (paper Eq. 9 applied ``n`` times):

    log p(theta | y_1..n) = log p_0(theta) + sum_n log p(y_n | theta, x_n) + const.

A resample-move step needs this sum for new poses, so the history must be
kept; at 20 Hz it grows by 1200 readings a minute.  Readings are therefore
snapped to the centres of square (cubic in 3-D) cells of side ``cell_size`` in W and
stored once per (cell, reading value) with a count ``c``:

    sum_n log p(y_n | theta, x_n)  ~=  sum_cells c_k log p(y_k | theta, x_k).

The filter uses the snapped position for the incremental weight update as
well, so the incremental weights and the compact history sum are the same
number (up to rounding).  The approximation moves each reading by at most
``cell_size / sqrt(2)``; it is exact for ``cell_size = 0``, which only
merges readings at identical positions.

**Decorrelation.**  Readings taken again and again at one spot (a robot
that dwells, or crawls along an edge) are not independent draws of
``p(y | s)``: the learned model's error there is one error, and a product of
hundreds of identical factors lets one spot outweigh the rest of the
history.  With ``decorrelation = l`` only the first reading of each value in
each square cell of side ``l`` counts; the others are dropped (reported as
not counted).  The history then grows with the area explored, not with
time, and one spot weighs at most two readings (a contact and a free one).

Recommended import::

    from ergoloc.localization.history import MeasurementHistory
"""

from __future__ import annotations

import numpy as np

from ergoloc.localization.measurement import model_cell, model_dim
from ergoloc.validation import check_array, check_choice, check_non_negative, check_positive


class MeasurementHistory:
    """Readings de-duplicated into cells of W with counts.

    Parameters
    ----------
    cell_size : float
        Side of the square cells readings are snapped to, in W's length
        units; ``0`` keeps exact positions (merging exact duplicates only).
    decorrelation : float, optional
        Side of the cells in which only the first reading of each value
        counts (> 0); default: every reading counts.
    dim : int
        Dimension v of the positions (2 or 3).
    """

    def __init__(self, cell_size: float, decorrelation: float | None = None, dim: int = 2):
        check_non_negative("cell_size", cell_size)
        if decorrelation is not None:
            check_positive("decorrelation", decorrelation)
        self.dim = check_choice("dim", dim, (2, 3))
        self.cell_size = float(cell_size)
        self.decorrelation = None if decorrelation is None else float(decorrelation)
        self._seen: set[tuple] = set()
        self._index: dict[tuple, int] = {}
        self._points = np.empty((16, self.dim))
        self._readings = np.empty(16, dtype=bool)
        self._counts = np.empty(16, dtype=np.int64)
        self._size = 0
        self.n_readings = 0

    @classmethod
    def for_model(cls, model, cell_size: float | None = None,
                  decorrelation: float | str | None = "model") -> MeasurementHistory:
        """A history sized for a model: ``cell_size`` default 1/400 of the domain's shorter
        side; ``decorrelation = "model"`` is the model's cell width (1/64 of the domain
        without a ``values`` grid)."""
        extent = float(np.min(np.asarray(model.upper) - np.asarray(model.lower)))
        cell = extent / 400 if cell_size is None else cell_size
        if decorrelation == "model":
            decorrelation = model_cell(model) if hasattr(model, "values") else extent / 64
        return cls(cell, decorrelation, model_dim(model))

    def __len__(self) -> int:
        return self._size

    @property
    def points(self) -> np.ndarray:
        """Stored (snapped) positions, shape (H, v)."""
        return self._points[: self._size]

    @property
    def readings(self) -> np.ndarray:
        """Stored readings, bool, shape (H,)."""
        return self._readings[: self._size]

    @property
    def counts(self) -> np.ndarray:
        """Number of readings merged into each entry, shape (H,)."""
        return self._counts[: self._size]

    def snap(self, points: np.ndarray) -> np.ndarray:
        """Centres of the cells containing ``points`` (identity for ``cell_size = 0``).

        Parameters
        ----------
        points : ndarray, shape (N, v)

        Returns
        -------
        ndarray, shape (N, v)
        """
        if self.cell_size == 0.0:
            return np.array(points, dtype=float)
        return (np.floor(points / self.cell_size) + 0.5) * self.cell_size

    def _grow(self, needed: int) -> None:
        cap = self._points.shape[0]
        if needed <= cap:
            return
        new = max(needed, 2 * cap)
        self._points = np.concatenate([self._points, np.empty((new - cap, self.dim))])
        self._readings = np.concatenate([self._readings, np.empty(new - cap, dtype=bool)])
        self._counts = np.concatenate([self._counts, np.empty(new - cap, dtype=np.int64)])

    def add(self, points, readings) -> np.ndarray:
        """Append readings; return their snapped positions (see :meth:`add_counted`)."""
        return self.add_counted(points, readings)[0]

    def add_counted(self, points, readings) -> tuple[np.ndarray, np.ndarray]:
        """Append readings; return their snapped positions and which of them count.

        Parameters
        ----------
        points : array_like, shape (N, v)
            Finite search-space positions of the readings.
        readings : array_like of bool, shape (N,)

        Returns
        -------
        snapped : ndarray, shape (N, v)
            The positions the readings were stored at.
        counted : ndarray of bool, shape (N,)
            False for readings dropped by the decorrelation.
        """
        pts = check_array("points", points, (None, self.dim))
        y = np.asarray(readings, dtype=bool)
        snapped = self.snap(pts)
        keys = np.floor(pts / self.cell_size).astype(np.int64) if self.cell_size else snapped
        counted = self._decorrelate(pts, y)
        self._grow(self._size + int(counted.sum()))
        for key_xy, point, reading in zip(keys[counted].tolist(), snapped[counted],
                                          y[counted].tolist(), strict=True):
            key = (*key_xy, reading)
            k = self._index.get(key)
            if k is None:
                k = self._size
                self._index[key] = k
                self._points[k] = point
                self._readings[k] = reading
                self._counts[k] = 0
                self._size += 1
            self._counts[k] += 1
        self.n_readings += pts.shape[0]
        return snapped, counted

    def _decorrelate(self, points: np.ndarray, readings: np.ndarray) -> np.ndarray:
        """Whether each reading is the first of its value in its decorrelation cell."""
        if self.decorrelation is None:
            return np.ones(len(points), dtype=bool)
        cells = np.floor(points / self.decorrelation).astype(np.int64).tolist()
        out = np.zeros(len(points), dtype=bool)
        for i, (cell, reading) in enumerate(zip(cells, readings.tolist(), strict=True)):
            key = (*cell, reading)
            if key not in self._seen:
                self._seen.add(key)
                out[i] = True
        return out
