"""Benchmark of the localization layer: filter updates and the expected information density.

Model: three smooth discs frozen into a 48 x 48 ``GridModel`` on [0, 1]^2;
search space W = [0, 1.2] x [0, 1]; 1000 particles with a uniform prior over
W x [-pi, pi); noise-free readings at 20 Hz along a Lissajous path.

Measured (median over repeats, milliseconds):

- ``update_ms``: one reading, no resample (weighting + collapse check);
- ``update_contact_ms``: one contact reading with contact-set moves;
- ``update_resample_move_ms``: one reading followed by a resample and the
  random-walk Metropolis-Hastings sweeps over the whole history;
- ``eid_grid_48_ms``: EID on a 48 x 48 grid over W with 100 particle samples;
- ``run_60s``: a 60 s localization run (1200 updates): wall time and final error.

Run: ``python benchmarks/bench_localization.py`` (prints one JSON object).
"""

from __future__ import annotations

import json
import time

import numpy as np

from ergoloc.localization import ContactLikelihood, ParticleFilter, expected_information_grid
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.models.grid import GridModel
from ergoloc.world.transform import inverse, wrap_angle

W_LOWER, W_UPPER = np.array([0.0, 0.0]), np.array([1.2, 1.0])
PRIOR_LOWER, PRIOR_UPPER = [0.0, 0.0, -np.pi], [1.2, 1.0, np.pi]
THETA = np.array([0.62, 0.5, 0.9])
RATE_HZ = 20.0


def _model() -> GridModel:
    discs = SmoothDiscsModel([[0.3, 0.3], [0.7, 0.35], [0.5, 0.75]], [0.12, 0.08, 0.15], 0.01)
    return GridModel.from_estimator(discs, discs.lower, discs.upper, (48, 48))


def _path(n: int) -> np.ndarray:
    t = np.arange(n) / RATE_HZ
    return np.column_stack([0.6 + 0.57 * np.sin(0.9 * t + 1.0), 0.5 + 0.47 * np.sin(1.23 * t)])


def _readings(model, points) -> np.ndarray:
    return (model.contact_likelihood(inverse(THETA, points, model.centre)) > 0.5).astype(int)


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def _median_update_ms(pf: ParticleFilter, points: np.ndarray, reading: int) -> float:
    """Median time of single-reading updates at each of ``points``."""
    times = []
    for point in points:
        start = time.perf_counter()
        pf.update(point[None], [reading])
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def _warm_filter(model, n_readings: int, **kwargs) -> ParticleFilter:
    pf = ParticleFilter(ContactLikelihood(model), PRIOR_LOWER, PRIOR_UPPER, 1000,
                        rng=np.random.default_rng(0), **kwargs)
    x = _path(n_readings)
    y = _readings(model, x)
    for k in range(n_readings):
        pf.update(x[k:k + 1], y[k:k + 1])
    return pf


def main() -> dict:
    model = _model()
    warm = 600
    x = _path(warm + 200)
    y = _readings(model, x)
    free = x[warm:][y[warm:] == 0]
    contacts = x[y == 1]

    pf = _warm_filter(model, warm)
    pf.settings = pf.settings.updated(resample_threshold=1e-9)
    update_ms = _median_update_ms(pf, free[:50], 0)
    contact_ms = _median_update_ms(pf, contacts[:10], 1)
    pf.settings = pf.settings.updated(resample_threshold=1.0)
    before = pf.diagnostics()["resamples"]
    move_ms = _median_update_ms(pf, free[50:60], 0)
    forced = pf.diagnostics()["resamples"] - before

    rng = np.random.default_rng(1)
    eid_ms = _median_ms(lambda: expected_information_grid(
        pf.likelihood, pf.particles, pf.weights, W_LOWER, W_UPPER, (48, 48), rng=rng,
        n_samples=100), 10)

    start = time.perf_counter()
    run = _warm_filter(model, int(60 * RATE_HZ))
    wall = time.perf_counter() - start
    est, _ = run.estimate()
    diag = run.diagnostics()
    return {
        "benchmark": "localization",
        "n_particles": 1000,
        "history_size": len(pf.history),
        "update_ms": round(update_ms, 3),
        "update_contact_ms": round(contact_ms, 3),
        "update_resample_move_ms": round(move_ms, 3),
        "resample_moves_timed": int(forced),
        "mh_steps": pf.settings.mh_steps,
        "eid_grid_48_ms": round(eid_ms, 3),
        "eid_samples": 100,
        "run_60s": {
            "wall_s": round(wall, 3),
            "translation_error": round(float(np.linalg.norm(est[:2] - THETA[:2])), 4),
            "angle_error": round(float(abs(wrap_angle(est[2] - THETA[2]))), 4),
            "resamples": diag["resamples"],
            "collapse_recoveries": diag["collapse_recoveries"],
            "mh_acceptance": round(diag["mh_acceptance"], 3),
            "history_size": diag["history_size"],
        },
    }


if __name__ == "__main__":
    print(json.dumps(main()))
