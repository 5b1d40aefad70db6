"""Ergodic coverage benchmark (paper Sec. IV, Algorithm 1), through ``ergoloc cover``.

A 2-D double integrator (dt = 0.1 s, |u_i| <= 1, hard walls) covers the
example three-component Gaussian mixture on [0, 1]^2 from five starts at rest,
with the default :class:`ergoloc.ergodic.ErgodicSAC` settings, once with each
implementation of the control step (numpy, and compiled when the extra
``fast`` is installed).  Each run is :func:`ergoloc.experiments.cover.run_cover`,
the code of ``ergoloc cover --x0 X,Y --duration 100``.

Two scores, both Eq. 3 with 10 x 10 coefficients, closed-form h_k,
Lambda_k = (1 + ||k||^2)^(-3/2) and phi_k by quadrature on a 100 x 100 grid,
after 20 s and 100 s:

- ``standard``: read back from ``trajectory.csv``, c_k the plain average over
  its rows with ``t <= 20`` (201 rows) or all rows (1001), computed here
  without the library's basis;
- ``bench``: the library's :func:`~ergoloc.experiments.cover.trajectory_metric`
  of the first 200 or 1000 visited positions.

Step time: ``step_ms_median`` of each run's ``metrics.json`` (controller time
per step), the median over the five runs.  The same is measured for the
unicycle (speed 1, turn rate 3 rad/s) on the same target; its scores are
reported without a target.  Sanity check: the score of 1000 iid samples of
the target and of 1000 uniform samples.

Run: ``python benchmarks/bench_ergodic.py`` (prints one JSON object).
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ergoloc.ergodic import CosineBasis
from ergoloc.ergodic.sac import HAVE_NUMBA
from ergoloc.experiments.cover import (
    MIXTURE_COVARIANCES,
    MIXTURE_MEANS,
    MIXTURE_WEIGHTS,
    example_density,
    run_cover,
    trajectory_metric,
)

STARTS = ((0.2, 0.2), (0.8, 0.2), (0.5, 0.5), (0.2, 0.8), (0.8, 0.8))
DT = 0.1
DURATION = 100.0
CHECKPOINTS = (20.0, 100.0)
N_COEFFS = 10
TARGETS = {"double_integrator": {"step_ms_median": 0.05, "score_20s_mean": 0.004,
                                 "score_100s_mean": 0.0003},
           "unicycle": {"step_ms_median": 0.1}}


def mixture_samples(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` iid samples of the example mixture restricted to the unit box."""
    out = np.empty((0, 2))
    while len(out) < n:
        comp = rng.choice(len(MIXTURE_WEIGHTS), size=2 * n, p=MIXTURE_WEIGHTS)
        draws = np.stack([rng.multivariate_normal(MIXTURE_MEANS[c], MIXTURE_COVARIANCES[c])
                          for c in comp])
        out = np.vstack([out, draws[np.all((draws >= 0) & (draws <= 1), axis=1)]])
    return out[:n]


def standard_score(positions: np.ndarray, density: np.ndarray) -> float:
    """The standard score on [0, 1]^2 of positions ``(T, 2)``, written out in full."""
    k = np.stack(np.meshgrid(np.arange(N_COEFFS), np.arange(N_COEFFS), indexing="ij"),
                 axis=-1).reshape(-1, 2)
    hk = np.sqrt(np.prod(np.where(k == 0, 1.0, 0.5), axis=1))
    lam = (1.0 + (k**2).sum(axis=1)) ** -1.5

    def basis(points):
        return np.prod(np.cos(np.pi * points[:, None, :] * k[None]), axis=2) / hk

    n_y, n_x = density.shape
    gx, gy = np.meshgrid((np.arange(n_x) + 0.5) / n_x, (np.arange(n_y) + 0.5) / n_y)
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    phik = (density.reshape(-1) / density.sum()) @ basis(grid)
    ck = basis(positions).mean(axis=0)
    return float(lam @ (ck - phik) ** 2)


def read_trajectory(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Times ``(T,)`` and positions ``(T, 2)`` of a ``trajectory.csv``."""
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    return (np.array([float(r["t"]) for r in rows]),
            np.array([[float(r["x"]), float(r["y"])] for r in rows]))


def cover_runs(dynamics: str, backend: str, tmp: Path) -> dict:
    """Five ``ergoloc cover`` runs: step times and both scores at each checkpoint."""
    lower, upper = np.zeros(2), np.ones(2)
    density = example_density(lower, upper, (100, 100))
    basis = CosineBasis(lower, upper, N_COEFFS)
    phik = basis.coefficients_from_grid(density)
    step_ms, scores = [], {f"{kind}_{t:g}s": [] for kind in ("score", "bench")
                           for t in CHECKPOINTS}
    for i, start in enumerate(STARTS):
        out = tmp / f"{dynamics}-{backend}-{i}"
        # u_max None: the model's own bounds, as the command line without --u-max (1 for the
        # double integrator; speed 1 and turn rate 3 rad/s for the unicycle).
        metrics = run_cover(out, dynamics=dynamics, dt=DT, u_max=None, duration=DURATION,
                            x0=start, n_coeffs=N_COEFFS, backend=backend)
        step_ms.append(metrics["step_ms_median"])
        t, positions = read_trajectory(out / "trajectory.csv")
        for c in CHECKPOINTS:
            scores[f"score_{c:g}s"].append(standard_score(positions[t <= c + 1e-9], density))
            scores[f"bench_{c:g}s"].append(
                trajectory_metric(basis, positions[:int(round(c / DT))], phik))
    result = {"step_ms_median": float(np.median(step_ms)),
              "step_ms_per_start": [float(s) for s in step_ms]}
    for key, values in scores.items():
        result[f"{key}_mean"] = float(np.mean(values))
        result[f"{key}_worst"] = float(np.max(values))
    return result


def main() -> dict:
    start_clock = time.perf_counter()
    backends = ("numpy", "numba") if HAVE_NUMBA else ("numpy",)
    result = {"benchmark": "ergodic_coverage",
              "settings": {"dt": DT, "duration": DURATION, "starts": [list(s) for s in STARTS],
                           "n_coeffs": N_COEFFS, "controller": "ErgodicSAC defaults",
                           "command": "ergoloc cover --x0 X,Y --duration 100",
                           "backends": list(backends)}}
    with tempfile.TemporaryDirectory() as tmp:
        for dynamics, targets in TARGETS.items():
            runs = {b: cover_runs(dynamics, b, Path(tmp)) for b in backends}
            default = runs[backends[-1]]  # what `ergoloc cover` uses (compiled when installed)
            runs["targets"] = targets
            runs["meets_targets"] = all(default[k] <= v for k, v in targets.items())
            result[dynamics] = runs
    rng = np.random.default_rng(0)
    density = example_density((0.0, 0.0), (1.0, 1.0), (100, 100))
    result["sanity"] = {"iid_target_1000": standard_score(mixture_samples(1000, rng), density),
                        "uniform_1000": standard_score(rng.random((1000, 2)), density)}
    result["wall_seconds"] = time.perf_counter() - start_clock
    # Timings are wall-clock: the 1-minute load average at the end says how busy the machine was.
    result["load_average_1min"] = os.getloadavg()[0]
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
