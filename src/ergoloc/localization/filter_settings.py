"""Settings of the particle filter, with their defaults, in one place.

Every tunable of :class:`~ergoloc.localization.particle_filter.ParticleFilter`
and its move kernels (:mod:`ergoloc.localization.moves`) is a field here;
scenarios reach them through their ``[localize.filter]`` table, whose keys
are these field names.

Recommended import::

    from ergoloc.localization.filter_settings import FilterSettings
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ergoloc.validation import (
    check_integer,
    check_interval,
    check_non_negative,
    check_positive,
    check_positive_array,
)


@dataclass(frozen=True)
class FilterSettings:
    """Tunables of the particle filter (all optional, each with its default).

    Parameters
    ----------
    resample_threshold : float
        Resample when ``ESS < resample_threshold * P``; in (0, 1]; default 0.5.
    proposal_fraction : float
        Share of particles given a contact-set move per contact batch, and the
        contact share of recovery candidates; in [0, 1]; default 0.3.
    mh_steps : int
        Random-walk sweeps after a resample (>= 0); default 3.
    jitter_scale : float
        Initial multiplier of the particle covariance in the random-walk
        proposal (> 0), adapted within [0.05, 3]; default 0.5.
    jitter_floor : tuple of float, optional
        Smallest random-walk standard deviation per pose axis (> 0; 3 numbers in
        SE(2), 6 in SE(3)); default 1e-3 of the prior box widths (of pi, or the
        prior's largest angle, for each rotation axis).
    history_cell : float, optional
        Cell of the compact history (>= 0; 0 keeps exact positions); default 1/400 of
        the model domain's shorter side.
    decorrelation : float or "model" or None
        Only the first reading of each value per square cell of this side
        counts (> 0; ``"model"``: the model's cell width; ``None``: every
        reading counts); default "model".
    mh_budget : int
        Most (particle, history entry) evaluations per random-walk phase
        (>= 1); default 3,000,000.
    support_level : float
        In (0, 1]: level of the environment support kept inside W by the
        contained prior; default 0.5.
    global_sweeps : int
        Independence sweeps towards the global search's modes per search
        (>= 0; 0 disables the global search); default 3.
    global_first : int
        Contacts before the first global search; searches follow at every
        doubling of the contact count (>= 1); default 8.
    global_period : int
        Readings between periodic global searches (>= 1); default 400.
    global_margin : float
        Nats: a search also runs when the best particle's history
        log-likelihood falls this far below that of the last search's
        optimum (> 0); default 3.0.
    global_resolution : tuple of float
        Leaf size of the search: translation and angle in rad; default (0.01, 1 deg).
    global_std : tuple of float
        Translation and angle standard deviations of the proposal around each
        mode (> 0); default (0.01, 1 deg).
    global_prior_share : float
        Share of the prior in that proposal, in [0, 1); default 0.1.
    estimate_window : tuple of float
        Translation radius and angle half-width (rad) of a mode for the mean of the
        heaviest mode (:func:`~ergoloc.localization.estimate.mode_estimate`) and the
        estimate's candidates (``estimate_margin``); default (0.05, 0.1), the global
        search's mode separation.
    estimate_margin : float
        Nats: :meth:`~ergoloc.localization.particle_filter.ParticleFilter.estimate` is
        the weighted mean unless another summary of the belief (a mode's mean, the
        best particle's window, the global search's optimum) explains the history
        better by more than this
        (:func:`~ergoloc.localization.estimate.supported_estimate`); > 0, ``inf``
        keeps the paper's weighted mean always; default 3.0.
    change_rate : float
        Prior probability per reading that the environment moves, in [0, 1);
        a change point is declared when the windowed likelihood-ratio test
        gains more than ``-ln change_rate`` nats
        (:mod:`~ergoloc.localization.change_point`, needs the global search;
        SE(2) poses only); 0 never tests; default 1e-4.
    change_window : int
        Latest readings of the test window (>= 1); default 400.
    change_period : int
        Readings between tests (>= 1); default 100.
    """

    resample_threshold: float = 0.5
    proposal_fraction: float = 0.3
    mh_steps: int = 3
    jitter_scale: float = 0.5
    jitter_floor: tuple[float, ...] | None = None
    history_cell: float | None = None
    decorrelation: float | str | None = "model"
    mh_budget: int = 3_000_000
    support_level: float = 0.5
    global_sweeps: int = 3
    global_first: int = 8
    global_period: int = 400
    global_margin: float = 3.0
    global_resolution: tuple[float, float] = (0.01, math.radians(1.0))
    global_std: tuple[float, float] = (0.01, math.radians(1.0))
    global_prior_share: float = 0.1
    estimate_window: tuple[float, float] = (0.05, 0.1)
    estimate_margin: float = 3.0
    change_rate: float = 1e-4
    change_window: int = 400
    change_period: int = 100

    def __post_init__(self):
        check_interval("resample_threshold", self.resample_threshold, 0.0, 1.0, closed="right")
        check_interval("proposal_fraction", self.proposal_fraction, 0.0, 1.0, closed="both")
        check_interval("support_level", self.support_level, 0.0, 1.0, closed="right")
        check_interval("global_prior_share", self.global_prior_share, 0.0, 0.999, closed="both")
        check_interval("change_rate", self.change_rate, 0.0, 1.0)
        for name in ("mh_steps", "global_sweeps"):
            check_integer(name, getattr(self, name), 0)
        for name in ("mh_budget", "global_first", "global_period", "change_window",
                     "change_period"):
            check_integer(name, getattr(self, name), 1)
        for name in ("jitter_scale", "global_margin"):
            check_positive(name, getattr(self, name))
        check_positive("estimate_margin", self.estimate_margin, allow_inf=True)
        if self.history_cell is not None:
            check_non_negative("history_cell", self.history_cell)
        if self.decorrelation not in (None, "model"):
            check_positive("decorrelation", self.decorrelation)
        if self.jitter_floor is not None:
            size = 6 if len(self.jitter_floor) == 6 else 3
            check_positive_array("jitter_floor", self.jitter_floor, (size,))
        check_positive_array("global_resolution", self.global_resolution, (2,))
        check_positive_array("global_std", self.global_std, (2,))
        check_positive_array("estimate_window", self.estimate_window, (2,))

    def floor_for(self, widths: np.ndarray) -> np.ndarray:
        """The random walk's floor for a prior of ``widths`` per pose axis:
        ``jitter_floor``, or 1e-3 of ``widths``; raises naming ``jitter_floor`` when its
        length is not that of ``widths``."""
        floor = 1e-3 * widths if self.jitter_floor is None else np.asarray(self.jitter_floor)
        if floor.shape != widths.shape:
            raise ValueError(f"jitter_floor: must have {widths.size} entries for these poses, "
                             f"got {floor.size}")
        return floor

    @classmethod
    def from_mapping(cls, values: dict) -> FilterSettings:
        """Settings from a table (e.g. ``[localize.filter]``); unknown keys are rejected."""
        return cls().updated(**values)

    def updated(self, **changes) -> FilterSettings:
        """A copy with some fields changed (validated; unknown names are rejected)."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ValueError(f"{unknown[0]}: unknown filter setting; allowed: "
                             f"{', '.join(sorted(names))}")
        converted = {k: tuple(v) if isinstance(v, list) else v for k, v in changes.items()}
        return dataclasses.replace(self, **converted)

