"""``topotrack reproduce``: run the thesis' experiments, draw their figures, write the report."""

from __future__ import annotations

import platform
import shlex
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from .common import err_console, fail, out_console, reports_errors, split_list

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

#: rough relative cost, to hand the long experiments to the workers first
_COST = {
    "line-laws": 10,
    "tours": 6,
    "gain-sweep": 9,
    "weight-sweep": 9,
    "sensitivity": 8,
    "rose": 7,
    "inspection": 5,
    "transport": 4,
    "aid-points": 1,
    "routes": 1,
    "calibration": 0,
}


def _job(item: tuple[str, Any, Path | None]) -> tuple[dict[str, Any], list[tuple[str, str]]]:
    """Run one experiment and draw its figures into ``out`` (a local worker or this process); with ``out``
    None (a Ray worker, maybe on another machine) the figures are left to the caller."""
    from ..experiments.reproduce import run_experiment
    from ..plotting.reproduce import draw_figures

    name, cfg, out = item
    r = run_experiment(name, cfg)
    if out is None:
        return r, []
    figs = draw_figures(r, out)
    r.pop("series", None)
    return r, figs


@reports_errors
def reproduce_command(
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="Folder for report.md, results.json, the PNGs and CSVs "
            "(default reproduce/, with --quick reproduce-quick/).",
        ),
    ] = None,
    seeds: Annotated[
        int | None, typer.Option("--seeds", min=1, help="Trials per case (seeds 1…N); default 20, 4 with --quick.")
    ] = None,
    only: Annotated[
        str | None,
        typer.Option(
            "--only",
            help="Experiments to run, comma separated (default all): "
            "calibration, aid-points, aid-table, routes, transport, "
            "inspection, gain-sweep, weight-sweep, rose, sensitivity, "
            "line-laws, tours, fleet-flow.",
        ),
    ] = None,
    quick: Annotated[
        bool, typer.Option("--quick", help="Few seeds, coarser sweeps, fewer cases (well under a minute).")
    ] = False,
    workers: Annotated[
        int,
        typer.Option(
            "--workers",
            min=1,
            help="Processes to spread the experiments over (each simulation already uses every core).",
        ),
    ] = 1,
    noise_hold: Annotated[
        float,
        typer.Option(
            "--noise-hold", help="How long a fault noise value is held, in seconds (the thesis does not say)."
        ),
    ] = 0.05,
    backend: Annotated[
        str, typer.Option("--backend", help="local (processes) or ray (the sweep's machinery).")
    ] = "local",
    address: Annotated[
        str | None, typer.Option("--address", help="HOST:PORT of a Ray cluster (--backend ray).")
    ] = None,
) -> None:
    """Rerun the thesis' experiments with many seeds; write a report comparing them with the thesis."""
    from ..campaigns.backends import check_backend
    from ..experiments.reproduce import EXPERIMENTS, ReproduceConfig
    from ..outputs import atomic_folder, check_outputs

    # a quick run never lands where the full report lives unless asked to
    out = out if out is not None else Path("reproduce-quick" if quick else "reproduce")
    check_outputs(_output(out))
    if only is not None and not split_list(only):
        raise fail(
            f"--only: no experiment named; choose from {', '.join(EXPERIMENTS)} (or leave --only out for all)", 2
        )
    names = split_list(only) or list(EXPERIMENTS)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise fail(f"--only: unknown experiment(s) {', '.join(unknown)}; choose from {', '.join(EXPERIMENTS)}")
    names = [n for n in EXPERIMENTS if n in names]  # report order, no repeats
    n_seeds = seeds if seeds is not None else (4 if quick else 20)
    cfg = ReproduceConfig(seeds=tuple(range(1, n_seeds + 1)), quick=quick, noise_hold_s=noise_hold)
    check_backend(backend, address)  # before the folder is made: a bad option changes nothing
    # everything is written into a folder beside --out and moved into place when the report is whole
    with atomic_folder(_output(out)) as stage:
        written = _reproduce(names, cfg, stage, backend, address, workers)
    err_console.print(
        f"reproduce: {len(names)} experiment(s), {written['figures']} figure(s) in {written['total_s']:.0f} s"
    )
    out_console.print(str(out / written["report"].name))


def _output(out: Path):
    from ..outputs import Output

    return Output("--out", out, kind="reproduce")


def _reproduce(names: list[str], cfg, out: Path, backend: str, address: str | None, workers: int) -> dict[str, Any]:
    """Run the experiments ``names`` into the folder ``out``; returns what was written, the figure count and time."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from .. import __version__
    from ..campaigns.backends import execute
    from ..experiments.report import write_outputs
    from ..experiments.reproduce import config_dict

    t0 = time.perf_counter()
    done: dict[str, tuple[dict[str, Any], list[tuple[str, str]]]] = {}
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=err_console, transient=False) as progress:
        task = progress.add_task("reproduce", total=len(names))
        failures: list[str] = []

        def finished(item, result) -> None:
            r, figs = result
            if not figs and item[2] is None:  # ran on Ray: draw here
                from ..plotting.reproduce import draw_figures

                figs = draw_figures(r, out)
                r.pop("series", None)
            done[item[0]] = (r, figs)
            progress.update(task, description=f"reproduce: {item[0]} done")
            progress.advance(task)

        order = sorted(names, key=lambda n: -_COST.get(n, 5))
        progress.update(task, description=f"reproduce: {len(names)} experiment(s) on {backend}")
        execute(
            [(n, cfg, None if backend == "ray" else out) for n in order],
            backend,
            finished,
            lambda item, msg: failures.append(f"{item[0]}: {msg}"),
            workers=workers,
            address=address,
            fn=_job,
        )
    if failures:
        raise fail("reproduce: " + "; ".join(failures))
    total = time.perf_counter() - t0
    import numpy
    import scipy

    meta = {
        "software": {
            "name": "topotrack",
            "version": __version__,
            "python": platform.python_version(),
            "numpy": numpy.__version__,
            "scipy": scipy.__version__,
        },
        "config": config_dict(cfg) | {"workers": workers, "backend": backend, "experiments": names},
        "timing": {"total_s": total},
        "command": "topotrack reproduce " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        if Path(sys.argv[0]).name == "topotrack"
        else "topotrack reproduce",
    }
    written: dict[str, Any] = write_outputs([done[n][0] for n in names], {n: done[n][1] for n in names}, out, meta)
    return written | {"figures": sum(len(done[n][1]) for n in names), "total_s": total}
