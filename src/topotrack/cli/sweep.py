"""``topotrack sweep``: run a campaign file into a folder (local processes or a Ray cluster), resumably."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from .common import check_output, err_console, print_json, reports_errors

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


@reports_errors
def sweep_command(
    campaign: Annotated[Path, typer.Argument(metavar="CAMPAIGN.toml", help="The campaign file.")],
    out: Annotated[Path, typer.Option("--out", help="Results folder (rerun with the same one to resume).")],
    backend: Annotated[str, typer.Option("--backend", help="local (process pool) or ray.")] = "local",
    address: Annotated[
        str | None,
        typer.Option(
            "--address", help="HOST:PORT of a Ray cluster to join (--backend ray; without it a local Ray runs)."
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(
            "--workers",
            min=1,
            help="local: processes (default 1: this one, "
            "each simulation using every core); "
            "a local Ray: its CPUs (default: every "
            "core).",
        ),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Discard the results of a different campaign in --out.")
    ] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object at the end.")] = False,
) -> None:
    """Run every mission (or fleet shift) × grid cell × seed of CAMPAIGN into --out: runs.parquet, summary.md,
    summary.png."""
    check_output(out, "--out", folder=True)
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..campaigns import load_campaign, run_sweep
    from ..campaigns.store import require_pyarrow

    c = load_campaign(campaign)
    require_pyarrow()
    with Progress(
        TextColumn(f"sweep {c.name}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("runs"),
        TextColumn("{task.fields[rate]}"),
        TimeRemainingColumn(),
        console=err_console,
    ) as bar:
        task = bar.add_task("sweep", total=c.runs, rate="")
        state = {"t0": None, "n0": 0}

        def progress(done: int, total: int) -> None:
            now = time.perf_counter()
            if state["t0"] is None:
                state["t0"], state["n0"] = now, done
            rate = (done - state["n0"]) / (now - state["t0"]) if now > state["t0"] else 0.0
            bar.update(task, completed=done, rate=f"{rate:.1f}/s" if rate else "")

        result = run_sweep(
            c,
            out,
            backend=backend,
            workers=workers,
            address=address,
            force=force,
            progress=progress,
            log=lambda m: err_console.print(m, markup=False),
        )
    if (out / "runs.parquet").exists():
        from ..campaigns import summary_groups
        from ..plotting.sweep import draw_fleet_summary, draw_summary

        draw = draw_fleet_summary if c.fleets else draw_summary
        draw(c.name, summary_groups(out / "runs.parquet"), out / "summary.png")
    if json_out:
        print_json(result)
        if result["failed"]:
            raise typer.Exit(1)
        return
    err_console.print(
        f"{result['ran']} run(s) ran, {result['skipped']} already done, {result['failed']} failed, "
        f"in {result['wall_s']:.1f} s on {backend}"
    )
    print(out / "runs.parquet")
    if result["failed"]:
        raise typer.Exit(1)
