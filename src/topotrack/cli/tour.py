"""``topotrack tour``: the least-cost closed walk that drives the edges asked for (the windy postman)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import printable
from .common import (
    MapFormat,
    MapGraph,
    MapLevel,
    check_output,
    err_console,
    map_options,
    out_console,
    print_json,
    print_walk,
    reports_errors,
    split_list,
)
from .mission_options import MapArg

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


def planned_tour(m, cover: str, start: str | None, avoid: str | None = None, time_limit_s: float = 60.0):
    """The tour the options ask for: ``--cover`` all or edge ids, from ``--start`` or the map's first node."""
    from ..planning.tours import cover_tour

    wanted = None if cover.strip().lower() == "all" else split_list(cover)
    return cover_tour(
        m,
        start if start is not None else m.nodes[0].name,
        cover=wanted,
        blocked=split_list(avoid),
        time_limit_s=time_limit_s,
    )


@reports_errors
def tour_command(
    map_: MapArg,
    cover: Annotated[
        str, typer.Option("--cover", help="The edges to drive at least once: all, or ids comma separated (T1,T5,...).")
    ] = "all",
    start: Annotated[
        str | None, typer.Option("--start", help="Node the walk starts and ends at (default: the map's first node).")
    ] = None,
    avoid: Annotated[str | None, typer.Option("--avoid", help="Blocked edges, comma separated.")] = None,
    time_limit: Annotated[
        float,
        typer.Option(
            "--time-limit", min=0.1, help="Seconds for the solver; past them the best walk found and its bound."
        ),
    ] = 60.0,
    png: Annotated[Path | None, typer.Option("--png", help="Draw the tour over the map into this PNG file.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """A coverage tour: the least-cost closed walk from START that drives every edge asked for at least
    once, each way at its own weight (one-way edges respected); proved optimal by integer programming."""
    from ..maps import load_map

    check_output(png, "--png")  # before any work, as every command's outputs
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    t = planned_tour(m, cover, start, avoid, time_limit)
    if png is not None:
        from ..plotting.maps import draw_map, save_map_png

        save_map_png(
            draw_map(
                m,
                route=t.route(),
                directions=True,
                title=f"{printable(m.name)}: tour from {printable(t.start)}, cost {t.cost:.6g} "
                "(an arrow per traversal: green the edge's cheaper way, orange the dearer)",
            ),
            png,
        )
        err_console.print(f"drawing -> {png}")
    if json_out:
        print_json(t.to_dict())
        return
    proof = "optimal" if t.optimal else f"best found, the optimum is ≥ {t.lower_bound:.6g}"
    out_console.print(
        f"{printable(m.name)}: tour from {printable(t.start)} covering {len(t.covered)} edges  "
        f"cost {t.cost:.6g}  ({proof}; {t.solver}, {t.wall_s:.2f} s)"
    )
    print_walk(t.nodes, t.edges)
