"""Ergodic coverage benchmark (paper Sec. IV, Algorithm 1).

A 2-D double integrator (dt = 0.1 s, |u_i| <= 1, hard walls) covers the
example three-component Gaussian mixture on [0, 1]^2 from five starts at rest,
with the default :class:`ergoloc.ergodic.ErgodicSAC` settings.

Score: Eq. 3 with 10 x 10 coefficients, closed-form h_k,
Lambda_k = (1 + ||k||^2)^(-3/2), phi_k by quadrature on a 100 x 100 grid and
c_k the plain time average of the visited positions (independent of the
controller's internal cost weighting), after 20 s and 100 s.  Also reported:
the controller's median and 95th-percentile step time, and as a sanity check
the score of 1000 iid samples of the target and of 1000 uniform samples.

Run: ``python benchmarks/bench_ergodic.py`` (prints one JSON object).  Arguments
``name=value`` change one controller setting from its default, e.g.
``python benchmarks/bench_ergodic.py horizon=0.5`` or ``dt=0.05`` or
``cost_scaling=normalized``; they are recorded under ``settings``.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from ergoloc.dynamics import DoubleIntegrator
from ergoloc.ergodic import CosineBasis, ErgodicSAC
from ergoloc.experiments.cover import (
    MIXTURE_COVARIANCES,
    MIXTURE_MEANS,
    MIXTURE_WEIGHTS,
    example_density,
    simulate_coverage,
    trajectory_metric,
)

STARTS = ((0.2, 0.2), (0.8, 0.2), (0.5, 0.5), (0.2, 0.8), (0.8, 0.8))
DT = 0.1
U_MAX = 1.0
CHECKPOINTS = (20.0, 100.0)
TARGETS = {"score_20s_mean": 0.005, "score_100s_mean": 0.0005, "step_ms_median": 0.2}


def mixture_samples(n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` iid samples of the example mixture restricted to the unit box."""
    out = np.empty((0, 2))
    while len(out) < n:
        comp = rng.choice(len(MIXTURE_WEIGHTS), size=2 * n, p=MIXTURE_WEIGHTS)
        draws = np.stack([rng.multivariate_normal(MIXTURE_MEANS[c], MIXTURE_COVARIANCES[c])
                          for c in comp])
        out = np.vstack([out, draws[np.all((draws >= 0) & (draws <= 1), axis=1)]])
    return out[:n]


def parse_overrides(args: list[str]) -> dict:
    """``name=value`` arguments as keyword arguments (numbers where they parse as one)."""
    out = {}
    for arg in args:
        name, sep, text = arg.partition("=")
        if not sep:
            raise SystemExit(f"{arg}: expected name=value")
        try:
            out[name] = float(text)
        except ValueError:
            out[name] = text
    return out


def main(overrides: dict | None = None) -> dict:
    params = dict(overrides or {})
    dt = params.pop("dt", DT)
    if "line_search_steps" in params:
        params["line_search_steps"] = int(params["line_search_steps"])
    lower, upper = np.zeros(2), np.ones(2)
    basis = CosineBasis(lower, upper, 10)
    phik = basis.coefficients_from_grid(example_density(lower, upper, (100, 100)))
    scores = {t: [] for t in CHECKPOINTS}
    step_ms = []
    start_clock = time.perf_counter()
    for start in STARTS:
        dyn = DoubleIntegrator(2, U_MAX)
        controller = ErgodicSAC(dyn, basis, dt, **params)
        controller.set_target(phik)
        run = simulate_coverage(dyn, controller, dyn.initial_state(start), max(CHECKPOINTS),
                                lower, upper)
        positions = run["states"][:, dyn.explore_index]
        for t in CHECKPOINTS:
            scores[t].append(trajectory_metric(basis, positions[:int(round(t / dt))], phik))
        step_ms.append(1e3 * run["step_seconds"])
    step_ms = np.concatenate(step_ms)
    rng = np.random.default_rng(0)
    result = {
        "benchmark": "ergodic_coverage",
        "settings": {"dynamics": "double_integrator", "dt": dt, "u_max": U_MAX,
                     "starts": [list(s) for s in STARTS], "n_coeffs": 10,
                     "controller": {"ErgodicSAC defaults but": params}, "plant": "hard walls"},
        "step_ms_median": float(np.median(step_ms)),
        "step_ms_p95": float(np.percentile(step_ms, 95)),
        "steps": int(step_ms.size),
        "sanity": {
            "iid_target_1000": trajectory_metric(basis, mixture_samples(1000, rng), phik),
            "uniform_1000": trajectory_metric(basis, rng.random((1000, 2)), phik),
        },
        "wall_seconds": time.perf_counter() - start_clock,
    }
    for t in CHECKPOINTS:
        key = f"score_{t:g}s"
        result[f"{key}_mean"] = float(np.mean(scores[t]))
        result[f"{key}_worst"] = float(np.max(scores[t]))
        result[f"{key}_per_start"] = [float(s) for s in scores[t]]
    result["targets"] = TARGETS
    result["meets_targets"] = all(result[k] <= v for k, v in TARGETS.items())
    return result


if __name__ == "__main__":
    print(json.dumps(main(parse_overrides(sys.argv[1:])), indent=2))
