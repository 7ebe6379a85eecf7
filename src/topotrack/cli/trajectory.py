"""``topotrack trajectory``: plan a route, its waypoints and one arc per waypoint."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import printable
from ..robot import DEFAULT_PROFILE
from .common import (
    MapFormat,
    MapGraph,
    MapLevel,
    check_output,
    err_console,
    map_options,
    out_console,
    print_json,
    reports_errors,
)
from .mission_options import MapArg

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


@reports_errors
def trajectory_command(
    map_: MapArg,
    start: Annotated[str, typer.Argument(help="Start node.")],
    goal: Annotated[str, typer.Argument(help="Goal node.")],
    precision: Annotated[
        str,
        typer.Option(
            "--precision",
            help="Waypoints: low (nodes), high (control points) or dense (every --spacing along the track).",
        ),
    ] = "low",
    aid_points: Annotated[
        bool,
        typer.Option("--aid-points/--rotate", help="At corners over 45°: aid points on the track, or rotate in place."),
    ] = True,
    tau: Annotated[
        float | None, typer.Option("--tau", help="Aid-point distance from the node [m] (default: the wheel base).")
    ] = None,
    spacing: Annotated[float, typer.Option("--spacing", help="Dense waypoint spacing [m].")] = 0.05,
    avoid: Annotated[str | None, typer.Option("--avoid", help="Blocked edges, comma separated.")] = None,
    robot: Annotated[str, typer.Option("--robot", help="Robot profile name or .toml file.")] = DEFAULT_PROFILE,
    speed_law: Annotated[
        str,
        typer.Option(
            "--speed-law", help="text: eq. 3.11, V = 0.2|R| + 0.05 m/s; code: annex F.2, V = 0.3|R| + 0.01 m/s."
        ),
    ] = "text",
    png: Annotated[Path | None, typer.Option("--png", help="Draw the planned arcs over the track.")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Plan START→GOAL and turn its waypoints into one circular arc each, with wheel speeds."""
    check_output(png, "--png")
    from ..maps import load_map
    from ..planning.routes import plan_route, start_heading
    from ..planning.trajectory import SPEED_LAWS, TrajectoryParams, plan_trajectory
    from ..planning.waypoints import PRECISIONS, route_waypoints
    from ..robot import load_profile
    from .common import split_list

    if precision not in PRECISIONS:
        raise typer.BadParameter(f"{precision!r} is not one of {', '.join(PRECISIONS)}", param_hint="--precision")
    if speed_law not in SPEED_LAWS:
        raise typer.BadParameter(f"{speed_law!r} is not one of {', '.join(SPEED_LAWS)}", param_hint="--speed-law")
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    profile = load_profile(robot)
    route = plan_route(m, start, goal, blocked=split_list(avoid))
    w = route_waypoints(
        m,
        route,
        precision=precision,
        corners="aid-points" if aid_points else "rotate",
        tau_m=tau,
        spacing_m=spacing,
        profile=profile,
    )
    heading = start_heading(m, route) if route.edges else None  # the robot sits on the line
    plan = plan_trajectory(w, start_heading=heading, profile=profile, params=TrajectoryParams.for_speed_law(speed_law))
    if png is not None:
        from ..plotting.maps import save_map_png
        from ..plotting.trajectory import draw_trajectory

        save_map_png(draw_trajectory(m, route, w, plan), png)
        err_console.print(f"drawing -> {png}")
    if json_out:
        print_json(plan.to_dict())
        return
    out_console.print(
        f"{printable(m.name)}: {printable(start)} -> {printable(goal)} via {' - '.join(map(printable, route.nodes))}"
    )
    out_console.print(
        f"{len(w)} waypoints ({precision}), {len(plan.segments)} segments, "
        f"{plan.length_m:.3f} m, {plan.duration_s:.2f} s"
    )
    for s in plan.segments[:200]:
        r = "straight" if s.radius_m is None else f"R={s.radius_m:+.3f} m"
        out_console.print(f"  {s.kind:8s} {r:14s} vL={s.v_left:+.3f} vR={s.v_right:+.3f} m/s  {s.duration_s:6.2f} s")
    if len(plan.segments) > 200:
        out_console.print(f"  … {len(plan.segments) - 200} more (use --json)")
