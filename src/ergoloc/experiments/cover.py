"""Ergodic coverage of a given density (``ergoloc cover``; paper Sec. IV).

A simulated robot explores a box with the ergodic controller of Algorithm 1
so that the time it spends in each region matches a target density.  The
plant integrates the controller's own dynamics model and has hard walls
(positions clamped to the box, outward velocity stopped).

Outputs of :func:`run_cover` in the run directory:

- ``trajectory.csv``: ``t``, the position columns ``x, y[, z]``, then the
  rest of the state, one row per sampling time (``steps + 1`` rows);
- ``metrics.json``: ``ergodic_metric`` (Eq. 3 of the whole trajectory, every
  visited state weighted by ``dt``, against the target's ``phi_k``),
  ``steps``, ``step_ms_median`` and ``step_ms_p95`` (controller time per
  step), ``backend`` (the implementation of the control step, ``numpy`` or
  the compiled ``numba``) and the run settings;
- ``coverage.png``: the density with the trajectory over it.

The built-in example density is a three-component Gaussian mixture on
``[0, 1]^2``.

Recommended import::

    from ergoloc.experiments.cover import run_cover, simulate_coverage
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.stats import multivariate_normal

from ergoloc.dynamics import make_dynamics
from ergoloc.ergodic import CosineBasis, ErgodicSAC, ergodic_metric
from ergoloc.experiments.rundir import check_target, run_directory, write_csv, write_json
from ergoloc.experiments.threads import one_thread
from ergoloc.grids import as_box, grid_points
from ergoloc.validation import check_array, check_integer, check_positive
from ergoloc.viz.coverage import plot_coverage

#: Example target: weights, means and covariances of a 2-D Gaussian mixture.
MIXTURE_WEIGHTS = (0.5, 0.2, 0.3)
MIXTURE_MEANS = ((0.35, 0.38), (0.68, 0.25), (0.56, 0.64))
MIXTURE_COVARIANCES = (((0.01, 0.004), (0.004, 0.01)),
                       ((0.005, -0.003), (-0.003, 0.005)),
                       ((0.008, 0.0), (0.0, 0.004)))
#: Grid of the example density (image convention).
EXAMPLE_SHAPE = (100, 100)


def mixture_density(points) -> np.ndarray:
    """The example Gaussian mixture at points ``(N, 2)``, shape ``(N,)`` (not renormalized)."""
    pts = np.asarray(points, dtype=float)
    return sum(w * multivariate_normal(m, c).pdf(pts).reshape(-1)
               for w, m, c in zip(MIXTURE_WEIGHTS, MIXTURE_MEANS, MIXTURE_COVARIANCES,
                                  strict=True))


def example_density(lower=(0.0, 0.0), upper=(1.0, 1.0), shape=EXAMPLE_SHAPE) -> np.ndarray:
    """The example mixture sampled at the cell centres of a 2-D box, image convention.

    The mixture is defined in absolute coordinates (its mass lies in ``[0, 1]^2``).
    """
    return mixture_density(grid_points(lower, upper, shape)).reshape(shape)


def check_density(values, dim: int | None = None) -> np.ndarray:
    """Validate a gridded target density (2-D or 3-D, finite, non-negative, not all zero).

    Parameters
    ----------
    values : array_like
    dim : int, optional
        Required rank (the box dimension).

    Raises
    ------
    ValueError
        Naming the problem.
    """
    try:
        dens = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"density: must be a numeric array ({err})") from None
    if dens.ndim not in (2, 3):
        raise ValueError(f"density: must be a 2-D or 3-D array, got {dens.ndim}-D")
    if dim is not None and dens.ndim != dim:
        raise ValueError(f"density: is {dens.ndim}-D but the box is {dim}-D")
    if min(dens.shape) < 1:
        raise ValueError(f"density: must not be empty, got shape {dens.shape}")
    if not np.all(np.isfinite(dens)):
        raise ValueError("density: contains NaN or infinite values")
    if np.any(dens < 0):
        raise ValueError(f"density: must be non-negative, minimum is {dens.min():g}")
    if not np.any(dens > 0):
        raise ValueError("density: is zero everywhere")
    return dens


def load_density(path) -> np.ndarray:
    """Read a ``.npy`` density file (no pickles) and validate it with :func:`check_density`."""
    try:
        raw = np.load(Path(path), allow_pickle=False)
    except (OSError, ValueError) as err:
        raise ValueError(f"density: cannot read {str(path)!r} ({err})") from None
    return check_density(raw)


def simulate_coverage(dynamics, controller, x0, duration: float, lower, upper,
                      progress: Callable[[int, int], None] | None = None) -> dict:
    """Run the controller against a wall-bounded simulation of its dynamics.

    Parameters
    ----------
    dynamics : ControlAffine
        Plant model (the controller's own).
    controller : ErgodicSAC
        Reset to ``x0`` here; its target must be set.
    x0 : ndarray, shape (n,)
        Initial state.
    duration : float
        Simulated time in seconds; ``steps = round(duration / dt)``.
    lower, upper : ndarray, shape (v,)
        Walls of the plant.
    progress : callable, optional
        Called as ``progress(step, steps)`` after each step.

    Returns
    -------
    dict
        ``t (steps+1,)``, ``states (steps+1, n)``, ``controls (steps, m)`` and
        ``step_seconds (steps,)``, the controller's compute time per step.
    """
    dt = controller.dt
    steps = int(round(duration / dt))
    states = np.empty((steps + 1, dynamics.n_state))
    controls = np.empty((steps, dynamics.n_control))
    step_seconds = np.empty(steps)
    states[0] = x0
    controller.reset(x0)
    for i in range(steps):
        start = time.perf_counter()
        controls[i] = controller.control(states[i])
        step_seconds[i] = time.perf_counter() - start
        states[i + 1] = dynamics.confine(dynamics.step(states[i], controls[i], dt), lower, upper)
        if progress is not None:
            progress(i + 1, steps)
    return {"t": dt * np.arange(steps + 1), "states": states, "controls": controls,
            "step_seconds": step_seconds}


def trajectory_metric(basis: CosineBasis, positions: np.ndarray, phik: np.ndarray) -> float:
    """Eq. 3 for the plain time average of visited positions ``(T, v)`` (``q = 1``)."""
    return ergodic_metric(basis.coefficients_from_samples(positions), phik, basis.lambda_k)


@one_thread
def run_cover(out, density=None, lower=None, upper=None, dynamics: str = "double_integrator",
              dt: float = 0.1, u_max=1.0, duration: float = 100.0, x0=None, seed: int = 0,
              n_coeffs: int = 10, progress: Callable[[int, int], None] | None = None,
              overwrite: bool = False, **controller_params) -> dict:
    """Ergodic coverage run; writes the run directory ``out`` atomically.

    Parameters
    ----------
    out : path-like
        Run directory to create (must not exist, or be empty, unless
        ``overwrite``).
    density : array_like, optional
        Gridded target, shape ``(ny, nx)`` or ``(nz, ny, nx)`` (image
        convention, cell-centred, non-negative); default the example mixture
        sampled on the (2-D) box.
    lower, upper : array_like, shape (v,), optional
        Box; default the unit box of the density's dimension.
    dynamics : str
        ``single_integrator``, ``double_integrator`` or ``unicycle``.
    dt : float
        Sampling time, seconds.
    u_max : float or array_like
        Input bound.
    duration : float
        Simulated seconds.
    x0 : array_like, shape (v,), optional
        Start position (at rest); default drawn uniformly from the middle
        half of the box with ``numpy.random.default_rng(seed)``.
    seed : int
        Seed of the start-position draw.
    n_coeffs : int
        Basis frequencies per coordinate.
    progress : callable, optional
        ``progress(step, steps)``.
    overwrite : bool
        Replace an existing, non-empty ``out`` (see :mod:`~ergoloc.experiments.rundir`).
    **controller_params
        Passed to :class:`ErgodicSAC`.

    Returns
    -------
    dict
        The contents of ``metrics.json``.

    Raises
    ------
    ValueError
        For any invalid input, before anything is written.
    """
    dens, lo, hi = _cover_box(density, lower, upper)
    dt = check_positive("dt", dt)
    duration = check_positive("duration", duration)
    if duration < dt:
        raise ValueError(f"duration: must be at least one step of dt={dt}, got {duration}")
    check_integer("seed", seed, 0)
    dyn = make_dynamics(dynamics, lo.size, u_max)
    start = _cover_start(x0, seed, lo, hi)
    basis = CosineBasis(lo, hi, n_coeffs)
    phik = basis.coefficients_from_grid(dens)
    controller = ErgodicSAC(dyn, basis, dt, **controller_params)
    controller.set_target(phik)
    check_target(out, overwrite=overwrite)

    run = simulate_coverage(dyn, controller, dyn.initial_state(start), duration, lo, hi,
                            progress)
    header, table, positions = _trajectory_table(dyn, run)
    step_ms = 1e3 * run["step_seconds"]
    metrics = {
        "ergodic_metric": trajectory_metric(basis, positions[:-1], phik),
        "steps": int(step_ms.size),
        "step_ms_median": float(np.median(step_ms)),
        "step_ms_p95": float(np.percentile(step_ms, 95)),
        "dynamics": dynamics,
        "dt": dt,
        "duration": float(run["t"][-1]),
        "u_max": dyn.u_max.tolist(),
        "lower": lo.tolist(),
        "upper": hi.tolist(),
        "x0": start.tolist(),
        "seed": int(seed),
        "n_coeffs": int(n_coeffs),
        "density_shape": list(dens.shape),
        "backend": controller.backend,
    }
    with run_directory(out, overwrite=overwrite) as tmp:
        write_csv(tmp / "trajectory.csv", header, table)
        write_json(tmp / "metrics.json", metrics)
        plot_coverage(tmp / "coverage.png", dens, lo, hi, positions,
                      title=f"ergodic coverage, {dynamics}, E = {metrics['ergodic_metric']:.2e}")
    return metrics


def _cover_box(density, lower, upper) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The checked target density and box of :func:`run_cover` (defaults filled in)."""
    if density is None:
        dim = 2 if lower is None else np.asarray(lower, dtype=float).size
        if dim != 2:
            raise ValueError(f"density: the built-in example is 2-D, the box is {dim}-D; "
                             "pass a density")
    else:
        dens = check_density(density)
        dim = dens.ndim
    lo = np.zeros(dim) if lower is None else check_array("lower", lower, (dim,))
    hi = np.ones(dim) if upper is None else check_array("upper", upper, (dim,))
    lo, hi = as_box(lo, hi)
    if density is None:
        dens = example_density(lo, hi)
    return dens, lo, hi


def _cover_start(x0, seed: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``x0`` checked to lie in the box, or a draw from its middle half with ``seed``."""
    if x0 is None:
        return np.random.default_rng(seed).uniform(lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo))
    start = check_array("x0", x0, (lo.size,))
    if np.any(start < lo) or np.any(start > hi):
        raise ValueError(f"x0: {start.tolist()} is outside the box [{lo.tolist()}, "
                         f"{hi.tolist()}]")
    return start


def _trajectory_table(dyn, run: dict) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Header and rows of ``trajectory.csv`` (time, explored coordinates, the rest of the
    state) and the visited positions."""
    states = run["states"]
    positions = states[:, dyn.explore_index]
    rest = np.setdiff1d(np.arange(dyn.n_state), dyn.explore_index)
    header = ["t"] + [dyn.state_names[i] for i in dyn.explore_index] + \
        [dyn.state_names[i] for i in rest]
    table = np.column_stack([run["t"], positions, states[:, rest]])
    return header, table, positions
