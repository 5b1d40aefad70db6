"""Command-line interface: a thin layer over :mod:`ergoloc.experiments`.

Vector options take their numbers space-separated after the flag, e.g.
``--lower 0 0 --upper 1 1``.  A failure prints one line per problem,
``Error: <field>: <problem>``, writes no file and exits with code 2 for bad
input or 3 for a runtime failure (see :mod:`ergoloc.experiments.failures`);
the global ``--debug`` flag adds the traceback.

Recommended import::

    from ergoloc.cli import app
"""

from __future__ import annotations

import contextlib
import dataclasses
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Annotated

import typer
from typer.core import TyperCommand, TyperGroup

from ergoloc import __version__
from ergoloc.experiments.choices import (
    DEMO_OUT,
    DEMO_SCENARIO,
    Controller,
    Dynamics,
    Learner,
    SensorMode,
    SimulatedBackend,
    Stage,
)
from ergoloc.experiments.failures import exit_code, problem_lines

# The experiments (numpy, scikit-learn, matplotlib) are imported inside the commands that
# run them, so that `ergoloc --help` starts fast.


def _usage_problem(err: typer.TyperException) -> str:
    """One line for an option the parser refused: ``<option>: <problem> See ... --help.``"""
    param = getattr(err, "param", None)
    line = err.format_message()
    if param is not None and param.name:
        line = f"{param.name}: {line}"
    ctx = getattr(err, "ctx", None)
    if ctx is None:
        return line
    return f"{line}{'' if line.endswith('.') else '.'} See '{ctx.command_path} --help'."


class ErrorReportingGroup(TyperGroup):
    """The command group: reports a failing command as one line per problem and an exit code.

    An option the parser refuses and other bad input exit with 2, a runtime
    failure with 3 (:func:`ergoloc.experiments.failures.exit_code`) and an
    unexpected error with 1.  The traceback is printed only with the global
    ``--debug``.
    """

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except (typer.Exit, typer.Abort, BrokenPipeError):
            raise
        except typer.TyperException as err:
            typer.echo(f"Error: {_usage_problem(err)}", err=True)
            raise typer.Exit(code=err.exit_code) from None
        except Exception as err:
            code, debug = exit_code(err), ctx.params.get("debug")
            if debug:
                traceback.print_exception(err)
            lines = problem_lines(err)
            if code is None:
                code = 1
                hint = "the traceback above" if debug else "--debug for the traceback"
                lines = [f"unexpected {type(err).__name__}: {lines[0]} (a bug; please report "
                         f"it with {hint})"]
            for line in lines:
                typer.echo(f"Error: {line}", err=True)
            raise typer.Exit(code=code) from None


app = typer.Typer(help="Ergodic active sensing and localization (Abraham et al., RSS 2018).",
                  cls=ErrorReportingGroup, no_args_is_help=True, add_completion=True)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"ergoloc {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[bool, typer.Option(
        "--version", callback=_print_version, is_eager=True,
        help="Print the version and exit.")] = False,
    debug: Annotated[bool, typer.Option(
        "--debug", help="Print the traceback of a failure.")] = False,
) -> None:
    """Ergodic active sensing and localization."""
    # --debug is read by ErrorReportingGroup from the context's parameters.


def _when(seconds: float | None, at: str = "at ") -> str:
    """A time of convergence for a message: ``at 6.4 s``, or ``never``."""
    return "never" if seconds is None else f"{at}{seconds:.1f} s"


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


class VectorOptionCommand(TyperCommand):
    """A command whose ``vector_options`` take several space-separated numbers.

    Before click parses the arguments, the numbers following such a flag are
    joined into one value (``--lower 0 0`` becomes ``--lower "0 0"``); the
    command then splits it with :func:`parse_vector`.
    """

    vector_options = ("--lower", "--upper", "--x0", "--u-max")

    def parse_args(self, ctx, args):
        joined, i = [], 0
        while i < len(args):
            joined.append(args[i])
            if args[i] in self.vector_options:
                j = i + 1
                while j < len(args) and _is_number(args[j]):
                    j += 1
                if j > i + 1:
                    joined.append(" ".join(args[i + 1:j]))
                i = j
            else:
                i += 1
        return super().parse_args(ctx, joined)


def parse_vector(name: str, text: str | None) -> list[float] | None:
    """Numbers of a vector option, or ``None`` when it was not given."""
    if text is None:
        return None
    try:
        return [float(tok) for tok in text.replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"{name}: expected numbers, got {text!r}") from None


@contextlib.contextmanager
def progress_bar(label: str) -> Iterator[Callable[[int, int], None]]:
    """A rich progress bar, yielded as a ``progress(step, steps)`` callback.

    The bar appears on the first call and is removed when the block ends.
    """
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    bar = Progress(TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                   TimeRemainingColumn(), transient=True)
    tasks: list = []

    def progress(step: int, steps: int) -> None:
        if not tasks:
            bar.start()
            tasks.append(bar.add_task(label, total=steps))
        bar.update(tasks[0], completed=step)

    try:
        yield progress
    finally:
        if tasks:
            bar.stop()


OutOption = Annotated[Path, typer.Option(
    help="Run directory to create: absent or empty, unless --overwrite.")]
OverwriteOption = Annotated[bool, typer.Option(
    "--overwrite", help="Replace an existing, non-empty --out once the new one is complete.")]


@app.command(cls=VectorOptionCommand)
def cover(
    density: Annotated[Path | None, typer.Option(
        help="Target density .npy: non-negative 2-D (ny, nx) or 3-D (nz, ny, nx) array of "
             "cell-centred samples, row index increasing with y. Default: a built-in "
             "Gaussian mixture on [0,1]^2.")] = None,
    lower: Annotated[str | None, typer.Option(
        help="Lower box corner, v numbers (default 0 ...).")] = None,
    upper: Annotated[str | None, typer.Option(
        help="Upper box corner, v numbers (default 1 ...).")] = None,
    dynamics: Annotated[Dynamics, typer.Option(help="Robot model.")] = Dynamics.double_integrator,
    dt: Annotated[float, typer.Option(help="Sampling time in seconds.")] = 0.1,
    u_max: Annotated[str | None, typer.Option(
        "--u-max", help="Input bound: one number, or one per input (default: the "
                        "model's).")] = None,
    duration: Annotated[float, typer.Option(help="Simulated time in seconds.")] = 100.0,
    x0: Annotated[str | None, typer.Option(
        help="Start position, v numbers (at rest). Default: drawn from the middle of the "
             "box with --seed.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the default start position.")] = 0,
    out: OutOption = Path("cover_run"),
    overwrite: OverwriteOption = False,
) -> None:
    """Ergodic coverage of a density by a simulated robot (paper Algorithm 1)."""
    from ergoloc.experiments.cover import load_density, run_cover

    with progress_bar("cover") as progress:
        dens = None if density is None else load_density(density)
        bound = parse_vector("u_max", u_max)
        metrics = run_cover(
            out, density=dens, lower=parse_vector("lower", lower),
            upper=parse_vector("upper", upper), dynamics=dynamics, dt=dt,
            u_max=None if bound is None else (bound[0] if len(bound) == 1 else bound),
            duration=duration, x0=parse_vector("x0", x0), seed=seed, progress=progress,
            overwrite=overwrite)
    typer.echo(f"ergodic metric {metrics['ergodic_metric']:.3g} after {metrics['steps']} steps, "
               f"{metrics['step_ms_median']:.3f} ms/step (median); wrote {out}")


ScenarioOption = Annotated[str, typer.Option(
    help="Bundled scenario name (see `ergoloc scenarios`) or path of a scenario TOML file.")]
SeedOption = Annotated[int, typer.Option(help="Trial seed (sensor noise, learner, "
                                              "filter, controller randomness).")]
ControllerOption = Annotated[Controller, typer.Option(help="Controller.")]
DryRunOption = Annotated[bool, typer.Option(
    "--dry-run", help="Hardware backends (sphero, ros): run the whole hardware loop against "
                      "simulated stand-ins of the robot on a simulated clock; no robot, no "
                      "extra needed.")]
StageOption = Annotated[Stage, typer.Option(help="Stages to run.")]
ModelOption = Annotated[Path, typer.Option(help="model.npz written by `ergoloc explore`.")]
JobsOption = Annotated[int, typer.Option(help="Local worker processes (joblib).")]


def _load(ref: str):
    from ergoloc.experiments.scenario import load_scenario

    return load_scenario(ref)


def _stage_scenario(out: Path, overwrite: bool, scenario: str, **overrides):
    """Check the run directory ``out``, then load ``scenario`` with the command's overrides."""
    from ergoloc.experiments.rundir import check_target

    check_target(out, overwrite=overwrite)
    return _load(scenario).with_overrides(**overrides)


@app.command("scenarios")
def scenarios_command() -> None:
    """List the bundled scenarios (name and description), one a line, for --scenario."""
    from ergoloc.experiments.bundled import bundled_scenarios

    listed = bundled_scenarios()
    width = max(len(name) for name, _ in listed)
    typer.echo("\n".join(f"{name:<{width}}  {description}" for name, description in listed))


@app.command("schema")
def schema_command() -> None:
    """Print the JSON schema of a scenario file, for editors that check TOML against one."""
    import json

    from ergoloc.experiments.scenario import scenario_json_schema

    typer.echo(json.dumps(scenario_json_schema(), indent=2))


def demo_table(summary: dict):
    """The demo's two stages as a rich table."""
    from rich.table import Table

    e, lo = summary["explore"], summary["localize"]
    table = Table(title=f"ergoloc demo: {summary['scenario']}, seed {summary['seed']}")
    table.add_column("stage")
    table.add_column("result")
    table.add_column("wall time", justify="right")
    auc = "n/a" if e["auc"] is None else f"{e['auc']:.3f}"
    table.add_row("1: model construction",
                  f"AUC {auc}, Brier {e['brier']:.4f}, objects found "
                  f"{e['objects_found']}/{e['objects_total']}, {e['contacts']} contacts",
                  f"{e['wall_time_s']:.1f} s")
    est = ", ".join(f"{v:.3f}" for v in lo["theta_est"])
    true = ", ".join(f"{v:.3f}" for v in lo["theta_true"])
    table.add_row("2: localization",
                  f"theta [{est}] vs true [{true}]: error {lo['translation_error']:.4f}, "
                  f"{lo['rotation_error']:.4f} rad; converged {_when(lo['time_to_converge_s'])}",
                  f"{lo['wall_time_s']:.1f} s")
    return table


@app.command("explore")
def explore_command(
    scenario: ScenarioOption,
    out: OutOption,
    overwrite: OverwriteOption = False,
    seed: SeedOption = 0,
    duration: Annotated[float | None, typer.Option(
        help="Simulated seconds (default: the scenario's explore.duration).")] = None,
    learner: Annotated[Learner | None, typer.Option(
        help="Learner (default: the scenario's explore.learner).")] = None,
    controller: ControllerOption = Controller.ergodic,
    dry_run: DryRunOption = False,
) -> None:
    """Stage 1: explore and learn the contact likelihood p(y=1|s) (paper Algorithm 2).

    A hardware backend runs in real time on the robot; the scores are then against
    the layout written in the scenario.
    """
    from ergoloc.experiments.explore import explore, write_explore

    sc = _stage_scenario(out, overwrite, scenario, explore_duration=duration, learner=learner)
    with progress_bar("explore") as progress:
        result = explore(sc, seed=seed, controller=controller, progress=progress,
                         dry_run=dry_run)
    write_explore(result, out, overwrite=overwrite)
    m = result.metrics
    auc = "n/a" if m["auc"] is None else f"{m['auc']:.3f}"
    typer.echo(f"AUC {auc}, Brier {m['brier']:.4f}, IoU {m['iou']:.3f}, objects found "
               f"{m['objects_found']}/{m['objects_total']}, {m['contacts']} contacts in "
               f"{m['samples']} samples, {m['wall_time_s']:.1f} s wall; wrote {out}")


@app.command("predict")
def predict_command(
    model: ModelOption,
    points: Annotated[Path, typer.Option(
        help="CSV of points, one per row: x,y[,z], no header.")],
) -> None:
    """Print p(y=1|s) of a frozen model at each point, one number a line."""
    from ergoloc.experiments.predict import predict_points

    values = predict_points(model, points)
    typer.echo("\n".join(f"{v:.6g}" for v in values))


@app.command("localize")
def localize_command(
    scenario: ScenarioOption,
    model: ModelOption,
    out: OutOption,
    overwrite: OverwriteOption = False,
    seed: SeedOption = 0,
    duration: Annotated[float | None, typer.Option(
        help="Simulated seconds (default: the scenario's localize.duration).")] = None,
    particles: Annotated[int | None, typer.Option(
        help="Particles (default: the scenario's localize.particles).")] = None,
    controller: ControllerOption = Controller.ergodic,
    dry_run: DryRunOption = False,
) -> None:
    """Stage 2: localize the moved environment with the model (paper Algorithm 3).

    A hardware backend runs in real time on the robot; the errors are then against
    the pose localize.theta written in the scenario.
    """
    from ergoloc.experiments.localize import localize, write_localize
    from ergoloc.experiments.predict import load_model

    sc = _stage_scenario(out, overwrite, scenario, localize_duration=duration,
                         particles=particles)
    frozen = load_model(model)
    with progress_bar("localize") as progress:
        result = localize(sc, frozen, seed=seed, controller=controller, progress=progress,
                          dry_run=dry_run)
    write_localize(result, out, overwrite=overwrite)
    m = result.metrics
    est = ", ".join(f"{v:.3f}" for v in m["theta_est"])
    typer.echo(f"theta_est [{est}] (true {m['theta_true']}), translation error "
               f"{m['translation_error']:.4f}, rotation error {m['rotation_error']:.4f} rad, "
               f"converged {_when(m['time_to_converge_s'])}, {m['wall_time_s']:.1f} s wall; "
               f"wrote {out}")


@app.command("demo")
def demo_command(
    out: Annotated[Path | None, typer.Option(
        help=f"Demo directory (default {DEMO_OUT}, replaced by every run; any other is "
             "absent or empty, unless --overwrite).")] = None,
    overwrite: OverwriteOption = False,
    scenario: ScenarioOption = DEMO_SCENARIO,
    seed: SeedOption = 0,
) -> None:
    """Stage 1 then stage 2 on one scenario (default: the paper's); prints a summary."""
    from rich.console import Console

    from ergoloc.experiments.demo import run_demo
    from ergoloc.experiments.figure_workers import default_workers

    bars: dict = {}
    with contextlib.ExitStack() as stack:
        def progress(stage: str, step: int, steps: int) -> None:
            if stage not in bars:
                bars[stage] = stack.enter_context(progress_bar(stage))
            bars[stage](step, steps)

        summary = run_demo(out, scenario=scenario, seed=seed, overwrite=overwrite,
                           progress=progress, workers=default_workers())
    Console().print(demo_table(summary))
    typer.echo(f"wrote {out or DEMO_OUT}")


@app.command("compare")
def compare_command(
    scenario: ScenarioOption,
    seeds: Annotated[int, typer.Option(help="Number of seeds (0 .. N-1).")],
    out: OutOption,
    overwrite: OverwriteOption = False,
    stage: StageOption = Stage.both,
    controller: Annotated[list[Controller] | None, typer.Option(
        help="Controller; repeat for several (default: all).")] = None,
    jobs: JobsOption = 1,
    dask_scheduler: Annotated[str | None, typer.Option(
        help="Run the trials on a Dask cluster at this address, e.g. "
             "tcp://127.0.0.1:8786.")] = None,
    explore_duration: Annotated[float | None, typer.Option(
        help="Override explore.duration (s).")] = None,
    localize_duration: Annotated[float | None, typer.Option(
        help="Override localize.duration (s).")] = None,
    particles: Annotated[int | None, typer.Option(
        help="Override localize.particles.")] = None,
) -> None:
    """Compare controllers on the same seeds in both stages (paper Sec. VII-C, Fig. 6)."""
    from ergoloc.experiments.compare import compare, summary_markdown, write_compare
    from ergoloc.experiments.rundir import check_target

    check_target(out, overwrite=overwrite)
    with progress_bar("trials") as progress:
        result = compare(scenario, seeds=seeds, stage=stage,
                         controllers=tuple(controller or Controller), jobs=jobs,
                         dask_scheduler=dask_scheduler, explore_duration=explore_duration,
                         localize_duration=localize_duration, particles=particles,
                         progress=progress)
    write_compare(result, out, scenario, overwrite=overwrite)
    typer.echo(summary_markdown(result["summary"]))
    typer.echo(f"wrote {out}")


@app.command("sweep")
def sweep_command(
    scenario: ScenarioOption,
    model: ModelOption,
    out: OutOption,
    overwrite: OverwriteOption = False,
    n: Annotated[int, typer.Option(help="Number of transforms drawn from the prior.")] = 20,
    seed: SeedOption = 0,
    duration: Annotated[float | None, typer.Option(
        help="Simulated seconds per run (default: localize.duration).")] = None,
    particles: Annotated[int | None, typer.Option(help="Particles per run.")] = None,
    jobs: JobsOption = 1,
) -> None:
    """Stage 2 over many true transforms drawn from the prior, with one model."""
    from ergoloc.experiments.predict import load_model
    from ergoloc.experiments.sweeps import transform_sweep, write_sweep

    sc = _stage_scenario(out, overwrite, scenario, localize_duration=duration,
                         particles=particles)
    frozen = load_model(model)
    with progress_bar("transforms") as progress:
        result = transform_sweep(sc, frozen, n=n, seed=seed, jobs=jobs, progress=progress)
    write_sweep(result, out, overwrite=overwrite)
    s = result["summary"]
    lo, hi = s["success_interval"]
    typer.echo(f"success {s['successes']}/{s['n']} (95 % Wilson {lo:.2f}-{hi:.2f}), median "
               f"errors {s['translation_error_median']:.4f} / {s['rotation_error_median']:.4f} "
               f"rad, median time to converge {_when(s['time_to_converge_median_s'], '')} "
               f"({s['converged']} converged); wrote {out}")


ObjectsOption = Annotated[tuple[int, int], typer.Option(
    help="Smallest and largest number of objects (2 to 6).")]
BackendOption = Annotated[SimulatedBackend, typer.Option(help="Robot backend.")]
ModeOption = Annotated[SensorMode | None, typer.Option(
    help="Sensor mode (default: overlap on kinematic, collision on mujoco).")]
GapOption = Annotated[float | None, typer.Option(
    help="Smallest gap between objects (default 0.03; mujoco: robot diameter + 1 cm).")]
ExploreDurationOption = Annotated[float | None, typer.Option(
    help="Stage 1 seconds (default 60; mujoco 120).")]
LocalizeDurationOption = Annotated[float | None, typer.Option(
    help="Stage 2 seconds (default 60; mujoco 130).")]
MoveAtOption = Annotated[list[float] | None, typer.Option(
    "--move-at", help="Stage 2 time (s) at which the world moves to a pose drawn from the "
                      "prior; repeat for several moves.")]
FalsePositiveOption = Annotated[float | None, typer.Option(
    help="Fixed false-positive rate (default: drawn per layout).")]
FalseNegativeOption = Annotated[float | None, typer.Option(
    help="Fixed false-negative rate (default: drawn per layout).")]


def _generate_options(values: dict):
    """The generator options (a ``GenerateOptions``) among a command's parameter values."""
    from ergoloc.experiments.generate import GenerateOptions

    return GenerateOptions(**{f.name: values[f.name] for f in dataclasses.fields(GenerateOptions)})


@app.command("generate")
def generate_command(
    seed: Annotated[int, typer.Option(help="Layout seed (tune below 1000, report from 1000).")],
    out: Annotated[Path, typer.Option(
        help="Scenario file to create (.toml): absent, unless --overwrite.")],
    overwrite: Annotated[bool, typer.Option(
        "--overwrite", help="Replace an existing --out file.")] = False,
    objects: ObjectsOption = (2, 6),
    backend: BackendOption = SimulatedBackend.kinematic,
    mode: ModeOption = None,
    min_gap: GapOption = None,
    explore_duration: ExploreDurationOption = None,
    localize_duration: LocalizeDurationOption = None,
    false_positive: FalsePositiveOption = None,
    false_negative: FalseNegativeOption = None,
    move_times: MoveAtOption = None,
) -> None:
    """Write one random, complete scenario (a generated layout) that a user can edit."""
    values = locals()
    from ergoloc.experiments.generate import write_layout

    write_layout(out, seed, _generate_options(values), overwrite=overwrite)
    typer.echo(f"wrote {out}")


@app.command("benchmark")
def benchmark_command(
    layouts: Annotated[int, typer.Option(help="Number of generated layouts.")],
    out: OutOption,
    overwrite: OverwriteOption = False,
    seed: Annotated[int, typer.Option(
        help="First layout seed; layout i has seed SEED + i, also its trial seed.")] = 1000,
    stage: StageOption = Stage.both,
    controller: Annotated[list[Controller] | None, typer.Option(
        help="Controller; repeat for several (default: ergodic).")] = None,
    objects: ObjectsOption = (2, 6),
    backend: BackendOption = SimulatedBackend.kinematic,
    mode: ModeOption = None,
    min_gap: GapOption = None,
    explore_duration: ExploreDurationOption = None,
    localize_duration: LocalizeDurationOption = None,
    false_positive: FalsePositiveOption = None,
    false_negative: FalseNegativeOption = None,
    move_times: MoveAtOption = None,
    jobs: JobsOption = 1,
    dask_scheduler: Annotated[str | None, typer.Option(
        help="Run the trials on a Dask cluster at this address.")] = None,
) -> None:
    """Both stages on many generated layouts, with failures classified and paired tests."""
    values = locals()
    from ergoloc.experiments import benchmark as bench
    from ergoloc.experiments.rundir import check_target

    check_target(out, overwrite=overwrite)
    options = _generate_options(values)
    with progress_bar("layouts") as progress:
        result = bench.benchmark(layouts=layouts, seed=seed, stage=stage,
                                 controllers=tuple(controller or (Controller.ergodic,)),
                                 options=options, jobs=jobs, dask_scheduler=dask_scheduler,
                                 progress=progress)
    bench.write_benchmark(result, out, overwrite=overwrite)
    typer.echo(bench.summary_markdown(result["summary"]))
    typer.echo(f"wrote {out}")
