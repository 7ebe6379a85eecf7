"""``topotrack sweep``: run a campaign into a folder, resumably, and summarise it.

The folder holds ``campaign.toml`` (a copy), ``campaign.json`` (what it runs), ``parts/`` (one
Parquet file per finished batch), ``runs.parquet`` (one row per run, in campaign order) and
``summary.md`` (a table per grid cell). The same campaign gives the same table on every backend
and worker count: every run owns its seed's random stream, and the table is sorted by mission,
cell and seed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..outputs import atomic_text
from .backends import check_backend, execute
from .campaign import Campaign
from .fleets import fleet_groups, fleet_summary_lines
from .runs import RUN_FIGURES, batches
from .store import SweepStore, require_pyarrow

__all__ = ["GROUP_FIGURES", "cell_axes", "run_sweep", "summary_groups", "write_summary"]


def run_sweep(
    c: Campaign,
    out: str | Path,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run what ``out`` does not hold yet; returns
    ``{"runs", "ran", "skipped", "failed", "backend", "wall_s", "out"}``."""
    require_pyarrow()
    check_backend(backend, address)
    t0 = time.perf_counter()
    store = SweepStore(out, c)
    store.prepare(force, log)
    every = batches(c)
    covered = store.covered(log)
    todo, skipped = [], 0
    for b in every:  # each batch's runs that no part holds yet: a grid grown or seeds added run only what is new
        have = covered.get(b.base, set())
        missing = tuple(s for s in b.seeds if s not in have)
        skipped += len(b.seeds) - len(missing)
        if missing:
            todo.append(b if len(missing) == len(b.seeds) else b.with_seeds(missing))
    counts = {"ran": 0, "failed": 0}
    if progress:
        progress(skipped, c.runs)

    def done(b, rows):
        store.write_part(b, rows)
        counts["ran"] += len(rows)
        if progress:
            progress(skipped + counts["ran"] + counts["failed"], c.runs)

    def failed(b, message):
        counts["failed"] += len(b.seeds)
        if log:
            log(f"batch {b.mission.label} {b.cell}: failed: {message}")
        if progress:
            progress(skipped + counts["ran"] + counts["failed"], c.runs)

    execute(todo, backend, done, failed, workers=workers, address=address)
    table = store.assemble(every)
    if table is not None:
        write_summary(c, table, Path(out) / "summary.md")
    return {
        "runs": c.runs,
        "ran": counts["ran"],
        "skipped": skipped,
        "failed": counts["failed"],
        "backend": backend,
        "wall_s": time.perf_counter() - t0,
        "out": str(out),
    }


#: the keys of a group (:func:`summary_groups`) that are not one of the cell's axes
GROUP_FIGURES = (
    "mission",
    "map",
    "runs",
    "line_half_width_m",
    "on_line_share",
    "reached_share",
    "max_error_p10_m",
    "max_error_p50_m",
    "max_error_p90_m",
    "max_error_max_m",
    "time_p50_s",
    "events",
)


def _events(events: list[str]) -> str:
    """Why the runs ended, most frequent first: ``"arrived 18, lost 2"``."""
    counts: dict[str, int] = {}
    for e in events:
        counts[e or "?"] = counts.get(e or "?", 0) + 1
    return ", ".join(f"{e} {n}" for e, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def cell_axes(groups: list[dict[str, Any]]) -> list[str]:
    """The grid axes of the groups' cells, in table order."""
    return [k for k in groups[0] if k not in GROUP_FIGURES] if groups else []


def summary_groups(table_path: str | Path) -> list[dict[str, Any]]:
    """Per mission × grid cell: runs, the share reached on the line, error percentiles, median time
    (a fleet campaign's table: :func:`~.fleets.fleet_groups`)."""
    _, pq = require_pyarrow()
    t = pq.read_table(table_path).to_pydict()
    if "jobs_per_hour" in t:
        return fleet_groups(t)
    keys = [k for k in t if k not in RUN_FIGURES]  # the cell's columns
    groups: dict[tuple, dict[str, Any]] = {}
    for i in range(len(t["seed"])):
        g = groups.setdefault(
            (t["mission_index"][i], t["cell_index"][i]),
            {"cell": {k: t[k][i] for k in keys}, "on_line": [], "reached": [], "max": [], "time": [], "event": []},
        )
        g["on_line"].append(bool(t["on_line"][i]))
        g["reached"].append(bool(t["reached"][i]))
        g["max"].append(float(t["max_error_m"][i]))
        g["time"].append(float(t["time_s"][i]))
        g["event"].append(t["event"][i] if "event" in t else "")
    out = []
    for _, g in sorted(groups.items()):
        mx = np.asarray(g["max"])
        out.append(
            g["cell"]
            | {
                "runs": len(mx),
                "on_line_share": float(np.mean(g["on_line"])),
                "reached_share": float(np.mean(g["reached"])),
                "max_error_p10_m": float(np.percentile(mx, 10)),
                "max_error_p50_m": float(np.percentile(mx, 50)),
                "max_error_p90_m": float(np.percentile(mx, 90)),
                "max_error_max_m": float(mx.max()),
                "time_p50_s": float(np.median(g["time"])),
                "events": _events(g["event"]),
            }
        )
    return out


def write_summary(c: Campaign, table_path: str | Path, path: Path) -> Path:
    groups = summary_groups(table_path)
    if c.fleets:
        lines = [
            f"# Sweep {c.name!r}",
            "",
            f"{c.runs} shifts: {len(c.fleets)} fleet(s) × {len(c.cells)} grid cell(s) × {len(c.seeds)} seed(s). "
            "Collisions and unresolved deadlocks are sums over the seeds; the knee is the K past which one "
            "robot more adds under 10 % to the mean jobs per hour (for the same fleet and other axes). Table: "
            "`runs.parquet` (one row per shift); figure: `summary.png`.",
            "",
            *fleet_summary_lines(groups),
        ]
        return atomic_text(path, "\n".join(lines) + "\n")
    axes = cell_axes(groups)
    head = [
        "mission",
        *axes,
        "runs",
        "reached on the line",
        "reached",
        "max error p50 [mm]",
        "p90 [mm]",
        "max [mm]",
        "time p50 [s]",
        "how the runs ended",
    ]
    lines = [
        f"# Sweep {c.name!r}",
        "",
        f"{c.runs} runs: {len(c.missions)} mission(s) × {len(c.cells)} grid cell(s) × {len(c.seeds)} seed(s). "
        "'Reached on the line': the goal reached and the axle never further from the line than half its width "
        "(the thesis' 'left the track'). Table: `runs.parquet` (one row per run); figure: `summary.png`.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + " --- |" * len(head),
    ]
    for g in groups:
        cells = [
            g["mission"],
            *(f"{g[a]:g}" if isinstance(g[a], float) else str(g[a]) for a in axes),
            str(g["runs"]),
            f"{100 * g['on_line_share']:.0f} %",
            f"{100 * g['reached_share']:.0f} %",
            f"{g['max_error_p50_m'] * 1000:.1f}",
            f"{g['max_error_p90_m'] * 1000:.1f}",
            f"{g['max_error_max_m'] * 1000:.1f}",
            f"{g['time_p50_s']:.1f}",
            g["events"],
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return atomic_text(path, "\n".join(lines) + "\n")
