"""How the cost of a stage-2 control step grows with its sizes.

One factor at a time is varied around paper-2d's defaults (1000 particles,
an information-density grid of 48 x 48 cells, 10 cosine basis functions per
axis), with the information density recomputed at every step so that its
cost shows in every step:

- ``particles``: 250 to 8000;
- ``eid_grid``: 32 to 128 cells per side;
- ``basis``: 5 to 20 basis functions per axis (``[ergodic] basis``);
- ``run_length``: one run of 1800 simulated seconds at the default
  information-density period, its step cost in the minute that ends at
  60, 300, 900 and 1800 s, and the process's resident memory then.

Each setting localizes for ``SECONDS`` simulated seconds (20 Hz) with a model
from a 60 s stage-1 run of paper-2d (seed 0).  A step's cost is its CPU time
(``time.process_time``), which does not depend on what else the machine runs;
the medians are printed in ms.  Each factor also gets the least-squares line
through its medians and the largest relative deviation of a median from it
(``linear_deviation``): small means linear.

Run: ``OMP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python benchmarks/bench_scaling.py``
(prints one JSON object).
"""

from __future__ import annotations

import json

import numpy as np
from _steps import rss_mb, timed_steps

from ergoloc.experiments.explore import explore
from ergoloc.experiments.localize_stepper import LocalizeStepper
from ergoloc.experiments.scenario import ErgodicConfig, load_scenario

SECONDS = 10.0
PARTICLES = (250, 500, 1000, 2000, 4000, 8000)
EID_GRIDS = (32, 48, 64, 96, 128)
BASES = (5, 10, 15, 20)
RUN_LENGTH = 1800.0
RUN_MARKS = (60.0, 300.0, 900.0, 1800.0)


def _step_ms(scenario, model, seconds: float) -> float:
    """Median CPU time (ms) of the control steps of one stage-2 run."""
    stepper = LocalizeStepper(scenario, model, seed=0, duration=seconds)
    times = [cpu for cpu, _ in timed_steps(stepper)]
    stepper.close()
    return 1e3 * float(np.median(times))


def _line(sizes, ms) -> dict:
    """Least-squares line ``ms = a + b size`` and the largest relative deviation from it."""
    x, y = np.asarray(sizes, dtype=float), np.asarray(ms)
    slope, intercept = np.polyfit(x, y, 1)
    deviation = np.max(np.abs(intercept + slope * x - y) / y)
    return {"intercept_ms": float(intercept), "slope_ms": float(slope),
            "linear_deviation": float(deviation)}


def _factor(model, name: str, values, make, size_of=lambda v: v) -> dict:
    """Step cost for each value of one factor; the line is fitted over ``size_of(value)``
    (particles, cells of the grid, coefficients of the basis)."""
    rows = [{name: v, "size": size_of(v), "step_ms_median": _step_ms(make(v), model, SECONDS)}
            for v in values]
    return {"rows": rows, **_line([r["size"] for r in rows], [r["step_ms_median"] for r in rows])}


def _basis(scenario, b: int):
    return scenario.model_copy(update={"ergodic": ErgodicConfig(basis=b)})


def _with_localize(scenario, **fields):
    return scenario.model_copy(update={"localize": scenario.localize.model_copy(update=fields)})


def _run_length(scenario, model) -> dict:
    stepper = LocalizeStepper(scenario, model, seed=0, duration=RUN_LENGTH)
    rows, times, marks = [], [], list(RUN_MARKS)
    for cpu, _ in timed_steps(stepper):
        times.append(cpu)
        if stepper.obs.t >= marks[0] - 1e-9 or stepper.done:
            minute = times[-int(round(60.0 / scenario.robot.dt)):]
            rows.append({"t": marks.pop(0), "step_ms_median": 1e3 * float(np.median(minute)),
                         "step_ms_mean": 1e3 * float(np.mean(minute)), "rss_mb": rss_mb(),
                         "history_size": len(stepper.pf.history)})
            if not marks:
                break
    stepper.close()
    first, last = rows[0], rows[-1]
    return {"rows": rows, "step_ms_ratio": last["step_ms_median"] / first["step_ms_median"],
            "rss_growth_mb": last["rss_mb"] - first["rss_mb"]}


def main() -> dict:
    scenario = load_scenario("paper-2d")
    model = explore(scenario, seed=0, duration=60.0).model
    every_step = _with_localize(scenario, eid_period=scenario.robot.dt)
    return {
        "scenario": scenario.name, "seconds_per_setting": SECONDS,
        "eid_every_step": True,
        "particles": _factor(model, "particles", PARTICLES,
                             lambda n: _with_localize(every_step, particles=n)),
        "eid_grid": _factor(model, "eid_grid", EID_GRIDS,
                            lambda g: _with_localize(every_step, eid_grid=g),
                            size_of=lambda g: g * g),
        "basis": _factor(model, "basis", BASES, lambda b: _basis(every_step, b),
                         size_of=lambda b: b * b),
        "run_length": _run_length(scenario, model),
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
