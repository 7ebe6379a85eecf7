"""``topotrack plan`` and ``topotrack memory``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..errors import printable
from .common import (
    MapFormat,
    MapGraph,
    MapLevel,
    err_console,
    map_options,
    out_console,
    print_json,
    print_walk,
    reports_errors,
    split_list,
    with_feature_ids,
)
from .mission_options import MapArg

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

memory_app = typer.Typer(help="Inspect the route memory (the thesis' table of most used routes).", no_args_is_help=True)

MemoryOpt = Annotated[
    Path | None,
    typer.Option("--memory", help="Route memory file (default: $TOPOTRACK_MEMORY or the user data folder)."),
]


@reports_errors
def plan_command(
    map_: MapArg,
    start: Annotated[str, typer.Argument(help="Start node.")],
    goal: Annotated[str, typer.Argument(help="Goal node.")],
    avoid: Annotated[str | None, typer.Option("--avoid", help="Blocked edges, comma separated (e.g. T5,T9).")] = None,
    tie_break: Annotated[
        str, typer.Option("--tie-break", help="Rule among equal-cost routes: default or thesis (annex F.1).")
    ] = "default",
    memory: MemoryOpt = None,
    no_memory: Annotated[bool, typer.Option("--no-memory", help="Do not read or update the route memory.")] = False,
    via: Annotated[
        str | None,
        typer.Option(
            "--via",
            help="Nodes to pass through on the way, comma separated, in the order of least total cost "
            "(exact up to 12 stops); the legs are planned with Dijkstra, not read from the route memory.",
        ),
    ] = None,
    keep_order: Annotated[bool, typer.Option("--keep-order", help="Pass the --via nodes in the order given.")] = False,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Plan a route with Dijkstra over the directed weights (the route memory first, unless --no-memory or
    --via)."""
    from ..maps import load_map
    from ..planning.memory import RouteMemory, plan
    from ..planning.routes import TIE_BREAKS

    if tie_break not in TIE_BREAKS:
        raise typer.BadParameter(f"{tie_break!r} is not one of {', '.join(TIE_BREAKS)}", param_hint="--tie-break")
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    blocked = split_list(avoid)
    if via is not None:
        _plan_via(m, start, goal, split_list(via), keep_order, blocked, tie_break, json_out)
        return
    if keep_order:
        raise typer.BadParameter("--keep-order orders the --via nodes; give them with --via", param_hint="--keep-order")
    if no_memory:
        route = plan(m, start, goal, blocked=blocked, tie_break=tie_break)
    else:
        with RouteMemory(memory) as mem:
            route = plan(m, start, goal, blocked=blocked, tie_break=tie_break, memory=mem)
    if json_out:
        print_json(with_feature_ids(m, route.to_dict()))
        return
    src = "route memory" if route.from_memory else "Dijkstra"
    out_console.print(f"{printable(m.name)}: {printable(start)} -> {printable(goal)}  cost {route.cost:.6g}  ({src})")
    print_walk(route.nodes, route.edges)


def _plan_via(
    m, start: str, goal: str, via: list[str], keep_order: bool, blocked: list[str], tie_break: str, json_out: bool
) -> None:
    """``plan --via``: the route through every via node, and the order chosen."""
    from ..planning.multistop import plan_via

    if not via:
        raise typer.BadParameter("give at least one node", param_hint="--via")
    route, order = plan_via(m, start, goal, via, keep_order=keep_order, blocked=blocked, tie_break=tie_break)
    if json_out:
        print_json(
            with_feature_ids(m, route.to_dict())
            | {
                "via_order": list(order.via),
                "lower_bound": order.lower_bound,
                "optimal": order.optimal,
                "via_method": order.method,
            }
        )
        return
    how = {
        "held-karp": "optimal order",
        "integer-programme": "optimal order, proved by integer programme",
        "given": "order as given",
        "heuristic": f"best order found, cost ≥ {order.lower_bound:.6g} for any",
    }[order.method]
    out_console.print(
        f"{printable(m.name)}: {printable(start)} -> {printable(goal)} via "
        f"{', '.join(map(printable, order.via))}  cost {route.cost:.6g}  ({how})"
    )
    print_walk(route.nodes, route.edges)


@memory_app.command("show")
@reports_errors
def memory_show(
    map_: Annotated[str | None, typer.Argument(metavar="[MAP]", help="Only this map's routes.")] = None,
    memory: MemoryOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
) -> None:
    """List the stored routes: the table (10 most used) and this week's candidates."""
    from ..planning.memory import RouteMemory

    with RouteMemory(memory, read_only=True) as mem:  # showing creates nothing
        rows = mem.table(map_)
        path = mem.path
    if json_out:
        print_json({"memory": str(path), "routes": rows})
        return
    err_console.print(f"route memory: {path}")
    table = Table("map", "trip", "route", "in table", "weekly uses", "this week", "total")
    for r in rows:
        table.add_row(
            printable(r["map"]),
            f"{printable(r['start'])}→{printable(r['goal'])}",
            "-".join(map(printable, r["nodes"])),
            "yes" if r["in_table"] else "candidate",
            str(r["weekly_uses"]),
            str(r["week_uses"]),
            str(r["total_uses"]),
        )
    out_console.print(table)
