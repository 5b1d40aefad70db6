"""Command-line interface: a thin layer over :mod:`ergoloc.experiments`.

Vector options take their numbers space-separated after the flag, e.g.
``--lower 0 0 --upper 1 1``.  Invalid input prints a one-line error and
exits with code 2 without writing any file.

Recommended import::

    from ergoloc.cli import app
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from typer.core import TyperCommand

from ergoloc.experiments.cover import load_density, run_cover

app = typer.Typer(help="Ergodic active sensing and localization (Abraham et al., RSS 2018).",
                  no_args_is_help=True, add_completion=False)


@app.callback()
def main() -> None:
    """Ergodic active sensing and localization."""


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


def _fail(message: str) -> None:
    typer.echo(f"Error: {message}", err=True)
    raise typer.Exit(code=2)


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
    dynamics: Annotated[str, typer.Option(
        help="single_integrator | double_integrator | unicycle.")] = "double_integrator",
    dt: Annotated[float, typer.Option(help="Sampling time in seconds.")] = 0.1,
    u_max: Annotated[str | None, typer.Option(
        "--u-max", help="Input bound: one number, or one per input (default: the "
                        "model's).")] = None,
    duration: Annotated[float, typer.Option(help="Simulated time in seconds.")] = 100.0,
    x0: Annotated[str | None, typer.Option(
        help="Start position, v numbers (at rest). Default: drawn from the middle of the "
             "box with --seed.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the default start position.")] = 0,
    out: Annotated[Path, typer.Option(help="Run directory to create.")] = Path("cover_run"),
) -> None:
    """Ergodic coverage of a density by a simulated robot (paper Algorithm 1)."""
    bar = Progress(TextColumn("cover"), BarColumn(),
                   TextColumn("{task.completed}/{task.total} steps"), TimeRemainingColumn(),
                   transient=True)
    tasks = []

    def progress(step: int, steps: int) -> None:
        if not tasks:
            bar.start()
            tasks.append(bar.add_task("cover", total=steps))
        bar.update(tasks[0], completed=step)

    try:
        dens = None if density is None else load_density(density)
        bound = parse_vector("u_max", u_max)
        metrics = run_cover(
            out, density=dens, lower=parse_vector("lower", lower),
            upper=parse_vector("upper", upper), dynamics=dynamics, dt=dt,
            u_max=None if bound is None else (bound[0] if len(bound) == 1 else bound),
            duration=duration, x0=parse_vector("x0", x0), seed=seed, progress=progress)
    except ValueError as err:
        _fail(str(err))
    finally:
        if tasks:
            bar.stop()
    typer.echo(f"ergodic metric {metrics['ergodic_metric']:.3g} after {metrics['steps']} steps, "
               f"{metrics['step_ms_median']:.3f} ms/step (median); wrote {out}")
