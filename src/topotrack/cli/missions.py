"""``topotrack run`` (transport) and ``topotrack inspect`` (inspection tour)."""

from __future__ import annotations

import typer

from ..errors import printable
from ..robot import DEFAULT_PROFILE
from .common import (
    MapFormat,
    MapGraph,
    MapLevel,
    StartTime,
    err_console,
    leg_progress,
    map_options,
    reports_errors,
    split_list,
)
from .mission_options import (
    DEFAULT_WEIGHTS,
    DEFAULTS,
    RECORD_DRAWN_S,
    RECORD_PLAIN_S,
    Avoid,
    BackOff,
    Corners,
    Cover,
    Faults,
    Gif,
    GoalArg,
    Json,
    KeepOrder,
    Kr,
    Layout,
    LineLaw,
    MapArg,
    Mcap,
    Memory,
    Mode,
    NoMemory,
    NoRecovery,
    Obstacle,
    Offset,
    OpenRotations,
    Png,
    Precision,
    Robot,
    Rosbag,
    Seed,
    StartArg,
    Tour,
    TourStart,
    Via,
    Weights,
    mission_options,
    options_meta,
)
from .mission_report import check_exports, export_run, report_run

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


def _set_up(where: tuple, robot: str, obstacle: list[str] | None, drawn: bool, given: tuple) -> tuple:
    """The map (``where`` = MAP and its --format/--level/--graph), the robot profile, the mission options
    (``given`` = the options' values as typed, recorded at 50 Hz when the run is ``drawn``) and the
    obstacles of ``run`` and ``inspect``, every one checked before any work."""
    from ..maps import load_map
    from ..missions import parse_obstacles
    from ..robot import load_profile

    map_, map_format, map_level, map_graph = where
    faults, mode, kr, weights, precision, corners, offset, no_recovery, open_rotations, line_law, back_off = given
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    profile = load_profile(robot)
    opts = mission_options(
        faults,
        mode,
        kr,
        weights,
        precision,
        corners,
        offset,
        RECORD_DRAWN_S if drawn else RECORD_PLAIN_S,
        not no_recovery,
        not open_rotations,
        line_law,
        back_off,
    )
    return m, profile, opts, parse_obstacles(m, obstacle or [])


@reports_errors
def run_command(
    map_: MapArg,
    start: StartArg,
    goal: GoalArg,
    faults: Faults = str(DEFAULTS.faults),
    seed: Seed = 0,
    mode: Mode = DEFAULTS.sim.mode,
    kr: Kr = DEFAULTS.k_r,
    weights: Weights = DEFAULT_WEIGHTS,
    obstacle: Obstacle = None,
    precision: Precision = DEFAULTS.precision,
    corners: Corners = DEFAULTS.corners,
    offset: Offset = DEFAULTS.sim.offset_source,
    robot: Robot = DEFAULT_PROFILE,
    memory: Memory = None,
    no_memory: NoMemory = False,
    no_recovery: NoRecovery = False,
    open_rotations: OpenRotations = False,
    line_law: LineLaw = DEFAULTS.sim.controller.line_law,
    back_off: BackOff = DEFAULTS.back_off,
    png: Png = None,
    gif: Gif = None,
    json_out: Json = False,
    mcap: Mcap = None,
    rosbag: Rosbag = None,
    foxglove_layout: Layout = None,
    start_time: StartTime = None,
    via: Via = None,
    keep_order: KeepOrder = False,
    avoid: Avoid = None,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Transport: plan START→GOAL, drive it with the schema controller, re-plan around obstacles."""
    check_exports(png, gif, mcap, rosbag, foxglove_layout, start_time)
    from ..missions import run_transport
    from ..planning.memory import RouteMemory

    m, profile, opts, obstacles = _set_up(
        (map_, map_format, map_level, map_graph),
        robot,
        obstacle,
        bool(png or gif or mcap or rosbag),
        (faults, mode, kr, weights, precision, corners, offset, no_recovery, open_rotations, line_law, back_off),
    )
    closed = split_list(avoid)
    for eid in closed:
        m.edge(eid)  # UnknownEdgeError with close names, before any work
    if closed and (via is not None or keep_order):
        raise typer.BadParameter("--avoid does not go with --via yet: plan the via route with plan --avoid")
    if via is not None or keep_order:
        _run_via(
            m,
            (start, goal, split_list(via), keep_order),
            (seed, obstacles, opts, profile),
            (png, gif, json_out, mcap, rosbag, foxglove_layout, obstacle),
        )
        return
    with leg_progress(f"simulating {printable(m.name)}") as progress:
        if no_memory or closed:
            (result,) = run_transport(
                m,
                start,
                goal,
                seeds=[seed],
                obstacles=obstacles,
                options=opts,
                profile=profile,
                progress=progress,
                avoid=closed,
            )
        else:
            with RouteMemory(memory) as mem:
                (result,) = run_transport(
                    m,
                    start,
                    goal,
                    seeds=[seed],
                    obstacles=obstacles,
                    options=opts,
                    profile=profile,
                    memory=mem,
                    progress=progress,
                )
    export_run(
        m,
        result,
        profile,
        mcap,
        rosbag,
        foxglove_layout,
        {"mission": "transport", "start": start, "goal": goal, "options": options_meta(opts, obstacle)},
        obstacles,
    )
    report_run(m, result, obstacles, png, gif, json_out, profile=profile)


def _auto_tour(m, cover: str, start: str | None):
    """``inspect --tour auto``: the least-cost tour covering ``cover`` (``topotrack tour``), as a Route."""
    from .tour import planned_tour

    t = planned_tour(m, cover, start)
    err_console.print(
        f"tour: {' '.join(map(printable, t.nodes))} (cost {t.cost:.6g}{', optimal' if t.optimal else ''})"
    )
    return t.route()


def _run_via(m, trip: tuple, run: tuple, out: tuple) -> None:
    """``run --via``: the route through the via nodes (``plan_via``) driven as a tour. ``trip`` = (start,
    goal, via nodes, keep their order), ``run`` = (seed, obstacles, options, profile), ``out`` = the
    outputs asked for (png, gif, json, mcap, rosbag, layout, the --obstacle texts)."""
    from ..missions import run_inspection
    from ..planning.multistop import plan_via

    start, goal, via, keep_order = trip
    seed, obstacles, opts, profile = run
    png, gif, json_out, mcap, rosbag, foxglove_layout, obstacle = out
    if not via:
        raise typer.BadParameter("give at least one node with --via", param_hint="--via")
    route, order = plan_via(m, start, goal, via, keep_order=keep_order, tie_break=opts.tie_break)
    with leg_progress(f"simulating {printable(m.name)} via {', '.join(map(printable, order.via))}") as progress:
        (result,) = run_inspection(
            m, route, seeds=[seed], obstacles=obstacles, options=opts, profile=profile, progress=progress
        )
    export_run(
        m,
        result,
        profile,
        mcap,
        rosbag,
        foxglove_layout,
        {
            "mission": "transport",
            "start": start,
            "goal": goal,
            "via": list(order.via),
            "options": options_meta(opts, obstacle),
        },
        obstacles,
    )
    report_run(m, result, obstacles, png, gif, json_out, {"via_order": list(order.via)}, profile=profile)


@reports_errors
def inspect_command(
    map_: MapArg,
    tour: Tour,
    faults: Faults = str(DEFAULTS.faults),
    seed: Seed = 0,
    mode: Mode = DEFAULTS.sim.mode,
    kr: Kr = DEFAULTS.k_r,
    weights: Weights = DEFAULT_WEIGHTS,
    obstacle: Obstacle = None,
    precision: Precision = DEFAULTS.precision,
    corners: Corners = DEFAULTS.corners,
    offset: Offset = DEFAULTS.sim.offset_source,
    robot: Robot = DEFAULT_PROFILE,
    no_recovery: NoRecovery = False,
    open_rotations: OpenRotations = False,
    line_law: LineLaw = DEFAULTS.sim.controller.line_law,
    back_off: BackOff = DEFAULTS.back_off,
    png: Png = None,
    gif: Gif = None,
    json_out: Json = False,
    mcap: Mcap = None,
    rosbag: Rosbag = None,
    foxglove_layout: Layout = None,
    start_time: StartTime = None,
    cover: Cover = "all",
    start: TourStart = None,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Inspection: drive a tour on dense control points (an obstructed edge is detoured)."""
    check_exports(png, gif, mcap, rosbag, foxglove_layout, start_time)
    from ..missions import run_inspection

    m, profile, opts, obstacles = _set_up(
        (map_, map_format, map_level, map_graph),
        robot,
        obstacle,
        bool(png or gif or mcap or rosbag),
        (faults, mode, kr, weights, precision, corners, offset, no_recovery, open_rotations, line_law, back_off),
    )
    planned = _auto_tour(m, cover, start) if tour.strip().lower() == "auto" else split_list(tour)
    nodes = list(planned.nodes) if not isinstance(planned, list) else planned
    with leg_progress(f"simulating the {printable(m.name)} tour") as progress:
        (result,) = run_inspection(
            m, planned, seeds=[seed], obstacles=obstacles, options=opts, profile=profile, progress=progress
        )
    export_run(
        m,
        result,
        profile,
        mcap,
        rosbag,
        foxglove_layout,
        {
            "mission": "inspection",
            "tour": nodes,
            "start": nodes[0],
            "goal": nodes[-1],
            "options": options_meta(opts, obstacle),
        },
        obstacles,
    )
    report_run(m, result, obstacles, png, gif, json_out, profile=profile)
