"""The particle filter's health report, to tell a search failure from a model error.

:func:`filter_diagnostics` reads a
:class:`~ergoloc.localization.particle_filter.ParticleFilter` and changes
nothing in it: counts of its updates, resamples and recoveries, the
acceptance of each move kernel, the history log-likelihood of its estimate
and of its best particle, and the change points it declared.

Recommended import::

    from ergoloc.localization.diagnostics import filter_diagnostics
"""

from __future__ import annotations

import numpy as np


def filter_diagnostics(pf) -> dict:
    """Filter health (see the module docstring).

    Parameters
    ----------
    pf : ParticleFilter

    Returns
    -------
    dict
        Counts (``updates``, ``n_readings``, ``history_size``,
        ``resamples``, ``collapse_recoveries``, ``global_moves`` = searches),
        ``ess``, ``moves`` (per kernel ``proposed``, ``accepted``,
        ``acceptance``; also flat: ``mh_*``, ``contact_*``, ``recovery_*``,
        ``global_acceptance``, ``rw_scale``), ``n_invalid`` (non-finite
        ``L_n``), ``history_ll_estimate`` (mean pose), ``history_ll_best``,
        ``best_particle``, ``change_points`` (reading indices),
        ``change_tests`` and ``change_gap`` (of the latest test, nats; the
        screening search's when the screen settled the test).
    """
    theta, _ = pf.estimate()
    stats = {name: move.statistics() for name, move in pf.moves.items()}
    nan = {"proposed": 0, "acceptance": float("nan")}
    rw, detector = pf.moves["random_walk"], pf.detector
    return dict(
        ess=pf.ess, n_particles=pf.n_particles, **pf.counts,
        n_readings=pf.history.n_readings, history_size=len(pf.history), moves=stats,
        mh_proposed=rw.proposed, mh_acceptance=rw.acceptance,
        mh_last_acceptance=rw.last_acceptance, rw_scale=rw.scale,
        contact_proposed=stats.get("contact_set", nan)["proposed"],
        contact_acceptance=stats.get("contact_set", nan)["acceptance"],
        recovery_acceptance=stats["recovery"]["acceptance"],
        global_moves=getattr(pf.moves.get("global"), "searches", 0),
        global_acceptance=stats.get("global", nan)["acceptance"],
        n_invalid=int(np.sum(~np.isfinite(pf.state.log_likelihood))),
        history_ll_estimate=float(pf.history_log_likelihood(theta[None])[0]),
        history_ll_best=float(np.max(pf.state.log_likelihood)),
        best_particle=pf.best_particle().tolist(),
        change_points=list(pf.change_points),
        change_tests=0 if detector is None else detector.tests,
        change_gap=float("nan") if detector is None else detector.last_gap)
