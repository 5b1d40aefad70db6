"""Speed of each compiled stage-2 kernel against its numpy reference.

Model: three smooth discs frozen into a 64 x 64 ``GridModel`` on [0, 1]^2;
1000 poses drawn over W = [0, 1.2] x [0, 1] x [-pi, pi); 700 history readings
(the size of a 60 s history after decorrelation); the EID on a 48 x 48 grid
over W with 100 particle samples; node bounds of a global search on 2000
nodes.  Each kernel runs once to warm up (compile or load the disk cache),
then the median of ``REPEATS`` runs is reported, in milliseconds, for both
backends, with the speedup.  Without the extra ``fast`` only numpy is timed.

Run: ``python benchmarks/bench_kernels.py`` (prints one JSON object).
"""

from __future__ import annotations

import json
import time

import numpy as np

from ergoloc.grids import grid_points
from ergoloc.localization import ContactLikelihood
from ergoloc.localization.backends import HAVE_NUMBA
from ergoloc.localization.eid import expected_information_matrix
from ergoloc.localization.global_search import GlobalSearch, _BoundReadings
from ergoloc.localization.prior import BoxPrior
from ergoloc.localization.synthetic import SmoothDiscsModel
from ergoloc.models.grid import GridModel

REPEATS = 7
BACKENDS = ("numpy", "numba") if HAVE_NUMBA else ("numpy",)


def _median_ms(fn) -> float:
    fn()
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return round(1e3 * float(np.median(times)), 3)


def _cases(rng):
    discs = SmoothDiscsModel([[0.3, 0.3], [0.7, 0.35], [0.5, 0.75]], [0.12, 0.08, 0.15], 0.01)
    model = GridModel.from_estimator(discs, discs.lower, discs.upper, (64, 64))
    theta = np.column_stack([rng.uniform(0, 1.2, 1000), rng.uniform(0, 1, 1000),
                             rng.uniform(-np.pi, np.pi, 1000)])
    points = rng.uniform([0, 0], [1.2, 1], (700, 2))
    readings = rng.random(700) < 0.15
    grid = grid_points(np.zeros(2), np.array([1.2, 1.0]), (48, 48))
    weights = np.full(1000, 1e-3)
    prior = BoxPrior([0.0, 0.0, -np.pi], [1.2, 1.0, np.pi])

    def cases(backend):
        lik = ContactLikelihood(model, 0.01, 0.05, backend=backend)
        search = GlobalSearch(lik, prior, backend=backend)
        g = search._grid(points.mean(axis=0))
        nodes = np.column_stack([np.full(2000, 2), np.full(2000, 2),
                                 rng.integers(0, g["n_u"] >> 2, 2000),
                                 rng.integers(0, g["n_u"] >> 2, 2000),
                                 rng.integers(0, g["n_phi"] >> 2, 2000)])
        xbar = points.mean(axis=0)
        history = _BoundReadings.of(points, readings, np.ones(700), xbar, search._maps)
        return {
            "log_likelihood_1000x700": lambda: lik.log_likelihood(theta, points, readings),
            "log_prob_1000x1": lambda: lik.log_prob(theta, points[:1], readings[:1]),
            "eid_matrix_48x48_100": lambda: expected_information_matrix(
                lik, theta, weights, grid, rng=np.random.default_rng(0)),
            "node_bounds_2000x700": lambda: search._bounds(nodes, g, xbar, history),
        }
    return cases


def main() -> dict:
    cases = _cases(np.random.default_rng(0))
    times = {b: {name: _median_ms(fn) for name, fn in cases(b).items()} for b in BACKENDS}
    out = {"repeats": REPEATS, "backends": list(BACKENDS), "ms": times}
    if HAVE_NUMBA:
        out["speedup"] = {name: round(times["numpy"][name] / times["numba"][name], 1)
                          for name in times["numpy"]}
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
