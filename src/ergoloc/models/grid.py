"""The frozen measurement model: p(y = 1 | s) and its gradient on a grid (``model.npz``).

Stage 1 ends by freezing the fitted learner (paper Sec. V-A) into a
:class:`GridModel`: ``p`` evaluated at the cell centres of a grid over the
domain (image convention of :mod:`ergoloc.grids`) together with the spatial
gradient ``dp/ds`` at the same centres, which the expected information density
(Lemma 1, Eq. 5) and the particle-filter likelihood (Sec. VI-B) query at
about 10^6 points per call.

Queries interpolate both stored grids multilinearly
(:mod:`ergoloc.models.interp`): the stored gradient is interpolated rather
than differentiating the interpolated ``p``, so the gradient is continuous
and equal to the learner's analytic gradient at the cell centres.  Between
the outermost centres and the box boundary the edge values are held; outside
the box ``p = outside_value`` (default 0: free space, nothing to touch) and
the gradient is zero.

File format (``FORMAT_VERSION = 1``): an ``.npz`` archive with arrays
``values`` (grid shape), ``gradient`` (grid shape + (v,)), ``lower``, ``upper``
(v,), ``outside_value`` (scalar) and ``header``, a JSON string
``{"format": "ergoloc.GridModel", "format_version": 1, "scenario": ...,
"learner": ..., "metadata": {...}}``.  Files are written to a temporary file
in the target directory and renamed, so a reader never sees a partial file.

Recommended import::

    from ergoloc.models.grid import GridModel
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ergoloc.grids import as_box, grid_points
from ergoloc.models.base import check_points
from ergoloc.models.interp import interpolate
from ergoloc.noise import contact_gain, contact_probability
from ergoloc.validation import check_array, check_interval, check_noise_rates

#: Version of the ``model.npz`` layout written by :meth:`GridModel.save`.
FORMAT_VERSION = 1
_FORMAT_NAME = "ergoloc.GridModel"


class GridModel:
    """p(y = 1 | s) and dp/ds frozen on a cell-centred grid.

    Parameters
    ----------
    values : array_like, shape (n_{v-1}, ..., n_0)
        p at the cell centres, in [0, 1] (image convention).
    gradient : array_like, shape values.shape + (v,)
        dp/ds at the cell centres, columns in coordinate order, per domain unit.
    lower, upper : array_like, shape (v,)
        Box bounds in domain units.
    scenario, learner : str
        Names of the scenario and the learner that produced the model.
    metadata : dict, optional
        Further JSON-serialisable information (settings, scores, seeds).
    outside_value : float, default 0.0
        p reported outside the box, in [0, 1].
    """

    def __init__(self, values, gradient, lower, upper, *, scenario: str = "",
                 learner: str = "", metadata: dict | None = None, outside_value: float = 0.0):
        lo, hi = (bound.copy() for bound in as_box(lower, upper))
        v = lo.size
        values = np.array(values, dtype=float)
        gradient = np.array(gradient, dtype=float)
        if values.ndim != v or min(values.shape, default=0) < 1:
            raise ValueError(f"values: must be a {v}-D grid with >= 1 cell per axis for a "
                             f"{v}-D box, got shape {values.shape}")
        if not (np.all(np.isfinite(values)) and np.all((values >= 0.0) & (values <= 1.0))):
            raise ValueError("values: must be finite probabilities in [0, 1]")
        if gradient.shape != values.shape + (v,):
            raise ValueError(f"gradient: must have shape {values.shape + (v,)}, "
                             f"got {gradient.shape}")
        check_array("gradient", gradient)
        check_interval("outside_value", outside_value, 0.0, 1.0, closed="both")
        for name, text in (("scenario", scenario), ("learner", learner)):
            if not isinstance(text, str):
                raise ValueError(f"{name}: must be a string, got {type(text).__name__}")
        metadata = {} if metadata is None else metadata
        if not isinstance(metadata, dict):
            raise ValueError(f"metadata: must be a dict, got {type(metadata).__name__}")
        try:
            self._metadata_json = json.dumps(metadata, sort_keys=True)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"metadata: must be JSON-serialisable ({exc})") from None
        for array in (values, gradient, lo, hi):
            array.setflags(write=False)
        self._values, self._gradient = values, gradient
        self._lower, self._upper = lo, hi
        self._scenario, self._learner = scenario, learner
        self._outside_value = float(outside_value)

    @classmethod
    def from_estimator(cls, model, lower, upper, shape, metadata: dict | None = None, *,
                       scenario: str = "", learner: str | None = None,
                       outside_value: float = 0.0) -> GridModel:
        """Freeze a fitted contact model on a grid.

        Parameters
        ----------
        model : object
            Anything with ``contact_likelihood(X (N, v)) -> (N,)`` and
            ``contact_likelihood_gradient(X) -> (N, v)`` (the estimators of
            :mod:`ergoloc.models`).
        lower, upper : array_like, shape (v,)
        shape : sequence of int, length v
            Grid shape in the image convention.
        metadata, scenario, outside_value
            As in :class:`GridModel`.
        learner : str, optional
            Defaults to the model's ``learner_name`` (else its class name).
        """
        points = grid_points(lower, upper, shape)
        shape = tuple(int(n) for n in shape)
        values = np.asarray(model.contact_likelihood(points), dtype=float).reshape(shape)
        gradient = np.asarray(model.contact_likelihood_gradient(points), dtype=float)
        gradient = gradient.reshape(shape + (points.shape[1],))
        if learner is None:
            learner = getattr(model, "learner_name", type(model).__name__)
        return cls(values, gradient, lower, upper, scenario=scenario, learner=learner,
                   metadata=metadata, outside_value=outside_value)

    def denoised(self, false_positive: float, false_negative: float) -> GridModel:
        """The model of the object, given that this one learned noisy readings.

        A learner fitted to the readings of a sensor with rates ``fp`` and
        ``fn`` estimates ``P(y = 1 | s) = fp + (1 - fp - fn) q(s)``, with
        ``q`` the contact likelihood of the object itself.  Stage 2 folds
        the sensor's rates into the likelihood again
        (:class:`~ergoloc.localization.likelihood.ContactLikelihood`), so
        the frozen model must be ``q = (p - fp) / (1 - fp - fn)``, clipped to
        ``[0, 1]`` (the gradient scaled alike, zero where clipped).

        Parameters
        ----------
        false_positive, false_negative : float
            In ``[0, 1)`` with ``fp + fn < 1``.
        """
        fp, fn = check_noise_rates(false_positive, false_negative)
        if fp == 0.0 and fn == 0.0:
            return self
        raw = contact_probability(self._values, fp, fn)
        values = np.clip(raw, 0.0, 1.0)
        inside = (raw > 0.0) & (raw < 1.0)
        gradient = np.where(inside[..., None], self._gradient / contact_gain(fp, fn), 0.0)
        metadata = {**self.metadata, "denoised": {"false_positive": fp, "false_negative": fn}}
        return GridModel(values, gradient, self._lower, self._upper, scenario=self._scenario,
                         learner=self._learner, metadata=metadata,
                         outside_value=self._outside_value)

    # ---- queries -------------------------------------------------------------------------

    def contact_likelihood(self, points) -> np.ndarray:
        """p(y = 1 | s) at ``points (N, v)``, shape ``(N,)``; ``outside_value`` outside the box."""
        points = check_points(points, self.dim)
        return interpolate(self._values, self._lower, self._upper, points, self._outside_value)

    def contact_likelihood_gradient(self, points) -> np.ndarray:
        """dp/ds at ``points (N, v)``, shape ``(N, v)``, per domain unit; zero outside the box."""
        points = check_points(points, self.dim)
        return interpolate(self._gradient, self._lower, self._upper, points, 0.0)

    # ---- properties ----------------------------------------------------------------------

    @property
    def values(self) -> np.ndarray:
        """p at the cell centres, shape ``shape`` (read-only)."""
        return self._values

    @property
    def gradient(self) -> np.ndarray:
        """dp/ds at the cell centres, shape ``shape + (v,)`` (read-only)."""
        return self._gradient

    @property
    def lower(self) -> np.ndarray:
        """Lower box corner, shape ``(v,)`` (read-only)."""
        return self._lower

    @property
    def upper(self) -> np.ndarray:
        """Upper box corner, shape ``(v,)`` (read-only)."""
        return self._upper

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape in the image convention."""
        return self._values.shape

    @property
    def dim(self) -> int:
        """Dimension ``v`` of the domain."""
        return self._lower.size

    @property
    def centre(self) -> np.ndarray:
        """Centre of the box ``(lower + upper) / 2``, shape ``(v,)``."""
        return 0.5 * (self._lower + self._upper)

    @property
    def outside_value(self) -> float:
        """p reported outside the box."""
        return self._outside_value

    @property
    def scenario(self) -> str:
        """Name of the scenario the model was learned in."""
        return self._scenario

    @property
    def learner(self) -> str:
        """Name of the learner that produced the model (e.g. ``"svm"``)."""
        return self._learner

    @property
    def metadata(self) -> dict:
        """A fresh copy of the free-form metadata dict."""
        return json.loads(self._metadata_json)

    @property
    def format_version(self) -> int:
        """Version of the file layout this object is saved with."""
        return FORMAT_VERSION

    def __repr__(self) -> str:
        return (f"GridModel(shape={self.shape}, lower={self._lower.tolist()}, "
                f"upper={self._upper.tolist()}, learner={self._learner!r}, "
                f"scenario={self._scenario!r})")

    # ---- persistence ---------------------------------------------------------------------

    def save(self, path) -> Path:
        """Write the model to ``path`` (conventionally ``model.npz``) atomically, return it."""
        path = Path(path)
        header = json.dumps({"format": _FORMAT_NAME, "format_version": FORMAT_VERSION,
                             "scenario": self._scenario, "learner": self._learner,
                             "metadata": json.loads(self._metadata_json)}, sort_keys=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as handle:
                np.savez(handle, values=self._values, gradient=self._gradient,
                         lower=self._lower, upper=self._upper,
                         outside_value=np.array(self._outside_value), header=np.array(header))
            os.chmod(tmp, 0o644)  # an ordinary data file, not mkstemp's private 0600
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    @classmethod
    def load(cls, path) -> GridModel:
        """Read a model written by :meth:`save`.

        Raises
        ------
        ValueError
            One line starting with ``path:`` if the file is missing, unreadable,
            not a model file, of another format version, or inconsistent.
        """
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"path: no model file at '{path}'")
        try:
            with np.load(path, allow_pickle=False) as data:
                header = json.loads(str(data["header"][()]))
                arrays = {name: data[name] for name in
                          ("values", "gradient", "lower", "upper", "outside_value")}
        except Exception as exc:  # any failure to parse means a corrupt file
            reason = (str(exc).splitlines() or [type(exc).__name__])[0]
            raise ValueError(f"path: '{path}' is not a readable model file ({reason})") from None
        if not isinstance(header, dict) or header.get("format") != _FORMAT_NAME:
            raise ValueError(f"path: '{path}' is not an ergoloc grid model file")
        if header.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"path: '{path}' has model format version "
                             f"{header.get('format_version')!r}; this version reads "
                             f"{FORMAT_VERSION}")
        try:
            return cls(arrays["values"], arrays["gradient"], arrays["lower"], arrays["upper"],
                       scenario=header.get("scenario", ""), learner=header.get("learner", ""),
                       metadata=header.get("metadata", {}),
                       outside_value=float(arrays["outside_value"]))
        except ValueError as exc:
            raise ValueError(f"path: '{path}' holds an invalid model ({exc})") from None
