"""Cost of the measurement models: fit, grid prediction, frozen-model interpolation.

The training data imitate a stage 1 stream: a sensing point moving at
0.3 units/s with a smoothly wandering heading (reflected at the walls of the
unit square), sampled at 20 Hz, touching two discs (radii 0.12 and 0.10,
about 8 % of the samples are contacts) through a sensor with 1 % false
positives and 5 % false negatives.  Times are medians over repeats (seconds).

Run as ``python benchmarks/bench_models.py``; prints one JSON object.
"""

from __future__ import annotations

import json
import time

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from sklearn.metrics import roc_auc_score

from ergoloc.grids import cell_centres, grid_points
from ergoloc.models import GridModel, make_model

SEED = 0
SIZES = (1_000, 10_000)
REPEATS = 3
GRID = (64, 64)
N_INTERP = 1_000_000
DISCS = ((np.array([0.3, 0.3]), 0.12), (np.array([0.7, 0.6]), 0.10))


def stream(n: int, rng: np.random.Generator, rate_hz: float = 20.0, speed: float = 0.3):
    """Trajectory-like samples ``(X (n, 2), y (n,))`` in the unit square."""
    dt = 1.0 / rate_hz
    x = np.full(2, 0.5)
    heading = rng.uniform(0, 2 * np.pi)
    X = np.empty((n, 2))
    for i in range(n):
        heading += rng.normal(scale=1.5 * np.sqrt(dt))
        step = speed * dt * np.array([np.cos(heading), np.sin(heading)])
        x = x + step
        for d in range(2):
            if not 0.0 <= x[d] <= 1.0:
                x[d] = -x[d] if x[d] < 0 else 2.0 - x[d]
                heading = np.pi - heading if d == 0 else -heading
        X[i] = x
    return X, _read(X, rng)


def _truth(X: np.ndarray) -> np.ndarray:
    return np.any([np.linalg.norm(X - c, axis=1) < r for c, r in DISCS], axis=0)


def _read(X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    contact = _truth(X)
    u = rng.random(X.shape[0])
    return np.where(contact, u >= 0.05, u < 0.01).astype(int)


def _median_time(fn, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def _bench_learner(name: str, data: dict) -> dict:
    grid = grid_points([0, 0], [1, 1], GRID)
    truth = _truth(grid)
    out = {}
    for n, (X, y) in data.items():
        model = make_model(name, [0, 0], [1, 1])
        fit_s = _median_time(lambda model=model, X=X, y=y: model.fit(X, y))
        p = model.contact_likelihood(grid)
        out[str(n)] = {
            "fit_s": fit_s,
            "predict_grid_s": _median_time(lambda model=model: model.contact_likelihood(grid)),
            "gradient_grid_s": _median_time(
                lambda model=model: model.contact_likelihood_gradient(grid)),
            "auc_vs_truth": float(roc_auc_score(truth, p)),
        }
        if hasattr(model, "n_train_"):
            out[str(n)]["n_train"] = model.n_train_
        if hasattr(model, "partial_fit"):
            out[str(n)]["add_sample_then_predict_grid_s"] = _median_time(
                lambda model=model, X=X, y=y: (model.partial_fit(X[:1], y[:1]),
                                               model.contact_likelihood(grid)))
    return out


def _bench_partial_fit(X: np.ndarray, y: np.ndarray) -> float:
    """Seconds per single-sample ``partial_fit`` of the kernel model."""
    model = make_model("kernel", [0, 0], [1, 1])
    start = time.perf_counter()
    for i in range(X.shape[0]):
        model.partial_fit(X[i:i + 1], y[i:i + 1])
    return (time.perf_counter() - start) / X.shape[0]


def _bench_interpolation(rng: np.random.Generator, data: tuple) -> dict:
    model = GridModel.from_estimator(make_model("svm", [0, 0], [1, 1]).fit(*data),
                                     [0, 0], [1, 1], GRID)
    points = rng.uniform(-0.05, 1.05, (N_INTERP, 2))
    axes = [cell_centres(0.0, 1.0, GRID[0]), cell_centres(0.0, 1.0, GRID[1])]
    scipy_interp = RegularGridInterpolator(axes, model.values, bounds_error=False,
                                           fill_value=None)
    clipped = np.clip(points, axes[1][0], axes[1][-1])[:, ::-1]
    return {
        "n_points": N_INTERP,
        "p_s": _median_time(lambda: model.contact_likelihood(points), 5),
        "gradient_s": _median_time(lambda: model.contact_likelihood_gradient(points), 5),
        "scipy_regular_grid_p_s": _median_time(lambda: scipy_interp(clipped), 5),
    }


def main() -> dict:
    rng = np.random.default_rng(SEED)
    data = {n: stream(n, rng) for n in SIZES}
    result = {
        "settings": {"seed": SEED, "sizes": list(SIZES), "repeats": REPEATS,
                     "grid": list(GRID), "stream": "20 Hz, 0.3 units/s, 2 discs, fp 1 %, fn 5 %"},
        "contact_fraction": {str(n): float(y.mean()) for n, (_, y) in data.items()},
        "learners": {name: _bench_learner(name, data) for name in ("svm", "gp", "kernel")},
        "kernel_partial_fit_per_sample_s": _bench_partial_fit(*data[SIZES[0]]),
        "grid_model_interpolation": _bench_interpolation(rng, data[SIZES[0]]),
    }
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
