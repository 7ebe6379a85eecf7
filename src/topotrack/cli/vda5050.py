"""``topotrack vda5050 order|lint``: a VDA 5050 order for a planned route, and a message checked."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import printable
from .common import (
    MapFormat,
    MapGraph,
    MapLevel,
    err_console,
    fail,
    map_options,
    out_console,
    print_json,
    reports_errors,
    split_list,
)
from .mission_options import MapArg

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

vda5050_app = typer.Typer(
    help="VDA 5050 (AGV ↔ fleet manager): make an order for a route, check a message.", no_args_is_help=True
)

Version = Annotated[
    str | None,
    typer.Option(
        "--vda-version", help="The release: 2.0, 2.1 or 3.0 (order: default 2.1; lint: the message's own, else 2.1)."
    ),
]


@vda5050_app.command("order")
@reports_errors
def order_command(
    map_: MapArg,
    start: Annotated[str, typer.Argument(help="Start node.")],
    goal: Annotated[str, typer.Argument(help="Goal node.")],
    via: Annotated[
        str | None,
        typer.Option(
            "--via",
            help="Nodes to pass on the way, comma separated (in the order of least total cost unless --keep-order).",
        ),
    ] = None,
    keep_order: Annotated[bool, typer.Option("--keep-order", help="Pass the --via nodes in the order given.")] = False,
    avoid: Annotated[str | None, typer.Option("--avoid", help="Blocked edges, comma separated.")] = None,
    version: Version = None,
    manufacturer: Annotated[str, typer.Option("--manufacturer", help="The vehicle's manufacturer.")] = "topotrack",
    serial: Annotated[str, typer.Option("--serial", help="The vehicle's serial number.")] = "asuro-1",
    order_id: Annotated[str | None, typer.Option("--order-id", help="The order's id (default MAP:START-GOAL).")] = None,
    released: Annotated[
        int | None,
        typer.Option("--released", min=1, help="How many nodes form the base (the rest is the horizon); default all."),
    ] = None,
    json_out: Annotated[
        bool, typer.Option("--json", help="Print the order (one JSON object; it is printed so either way).")
    ] = False,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Print a VDA 5050 order for the route START → GOAL planned on MAP (Dijkstra over the directed weights)."""
    from ..maps import load_map
    from ..planning.memory import plan
    from ..planning.multistop import plan_via
    from ..vda5050.orders import PROTOCOL_VERSIONS, route_order

    v = version or "2.1"
    if v not in PROTOCOL_VERSIONS:
        raise fail(f"--vda-version: {v!r} is not one of {', '.join(PROTOCOL_VERSIONS)}", 2)
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    blocked = split_list(avoid)
    if via is not None:
        route, _ = plan_via(m, start, goal, split_list(via), keep_order=keep_order, blocked=blocked)
    else:
        route = plan(m, start, goal, blocked=blocked)
    if released is not None and released > len(route.nodes):
        raise fail(f"--released {released}: the route has {len(route.nodes)} nodes", 2)
    order = route_order(
        m, route, version=v, manufacturer=manufacturer, serial=serial, order_id=order_id, released=released
    )
    err_console.print(
        f"{printable(m.name)}: order {printable(order['orderId'])}, {len(order['nodes'])} nodes, "
        f"{len(order['edges'])} edges, VDA 5050 {order['version']}"
    )
    print_json(order)


def _messages(path: Path) -> list[Any]:
    """The messages of a file: one JSON object, a JSON array of them, or JSON Lines."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise fail(f"{printable(str(path))}: cannot read: {err}") from None
    try:
        doc = json.loads(text)
        return doc if isinstance(doc, list) else [doc]
    except json.JSONDecodeError:
        pass
    out = []
    for k, line in enumerate(text.splitlines(), 1):
        if line.strip():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError as err:
                raise fail(f"{printable(str(path))}: line {k}: not JSON: {err.msg}") from None
    if not out:
        raise fail(f"{printable(str(path))}: no message in the file")
    return out


@vda5050_app.command("lint")
@reports_errors
def lint_command(
    file: Annotated[Path, typer.Argument(help="A JSON file: one message, an array of them, or JSON Lines.")],
    topic: Annotated[
        str | None,
        typer.Option(
            "--topic",
            help="order, instantActions, state, connection, visualization or responses (3.0) (default: by the fields).",
        ),
    ] = None,
    version: Version = None,
    map_: Annotated[str | None, typer.Option("--map", help="Also check an order against this map.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Check VDA 5050 messages against their release's schema and the protocol; exit 1 if any has an error."""
    from ..vda5050.lint import lint
    from ..vda5050.messages import MESSAGES, VERSIONS

    if topic is not None and topic not in MESSAGES:
        raise fail(f"--topic: {topic!r} is not one of {', '.join(MESSAGES)}", 2)
    if version is not None and version not in VERSIONS:
        raise fail(f"--vda-version: {version!r} is not one of {', '.join(VERSIONS)}", 2)
    m = None
    if map_ is not None:
        from ..maps import load_map

        m = load_map(map_)
    rows = []
    for k, msg in enumerate(_messages(file)):
        t, release, found = lint(msg, topic=topic, version=version, m=m)
        rows.append(
            {
                "index": k,
                "topic": t,
                "release": release,
                "ok": not any(f.level == "error" for f in found),
                "findings": [vars(f) for f in found],
            }
        )
    errors = sum(f["level"] == "error" for r in rows for f in r["findings"])
    warnings = sum(f["level"] == "warning" for r in rows for f in r["findings"])
    if json_out:
        print_json({"file": str(file), "messages": rows, "errors": errors, "warnings": warnings})
    else:
        for r in rows:
            for f in r["findings"]:
                out_console.print(
                    f"{f['level']}: {printable(str(file))}: message {r['index']} ({r['topic']} "
                    f"{r['release']}): {f['rule']}: {printable(f['path'])}: {printable(f['message'], 2000)}",
                    markup=False,
                )
        err_console.print(
            f"{printable(str(file))}: {len(rows)} message(s), {errors} error(s), {warnings} warning(s)"
            + (" — ok" if not errors else "")
        )
    if errors:
        raise typer.Exit(1)
