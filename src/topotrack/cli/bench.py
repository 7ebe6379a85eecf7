"""``topotrack bench``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from .common import check_output, err_console, fail, out_console, print_json, reports_errors

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


@reports_errors
def bench_command(
    quick: Annotated[bool, typer.Option("--quick", help="Small sizes: under a minute.")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
    results: Annotated[
        Path | None,
        typer.Option(
            "--results", help="Where a full run writes its table (default: bench/RESULTS.md if that folder exists)."
        ),
    ] = None,
) -> None:
    """Measure the simulator and planner against baselines run side by side (plain Python, rustworkx,
    networkx, scipy)."""
    check_output(results, "--results")
    try:
        import networkx  # noqa: F401
        import rustworkx  # noqa: F401
    except ImportError:
        raise fail("topotrack bench needs rustworkx and networkx: pip install 'topotrack[bench]'") from None
    from ..bench.main import run_bench
    from ..bench.results_md import table_rows, write_results_md

    r = run_bench(quick=quick, progress=lambda name: err_console.print(f"bench: {name} …"))
    if not quick:
        target = results or (Path("bench") / "RESULTS.md" if Path("bench").is_dir() else None)
        if target is not None:
            write_results_md(r, target)
            err_console.print(f"results -> {target}")
    if json_out:
        print_json(r)
        return
    table = Table(
        "figure",
        "measured",
        "target",
        title=f"topotrack bench{' --quick' if quick else ''} — {r['machine']}, commit {r['commit']}",
    )
    for row in table_rows(r):
        table.add_row(*row)
    out_console.print(table)
