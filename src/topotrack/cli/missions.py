"""``topotrack run`` (transport) and ``topotrack inspect`` (inspection tour)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from ..errors import printable
from ..missions.options import MissionOptions
from ..robot import DEFAULT_PROFILE
from .common import (
    MapFormat,
    MapGraph,
    MapLevel,
    StartTime,
    err_console,
    leg_progress,
    map_options,
    out_console,
    print_json,
    reports_errors,
    split_list,
    start_time_ns,
    with_feature_ids,
)

# the defaults are the library's (MissionOptions, its SimConfig and weight table), not repeated here
_D = MissionOptions()
_WEIGHTS = f"{_D.weights.free.goal:g},{_D.weights.free.line:g}"
#: recording period [s] of a run that is drawn, animated or exported (50 Hz), and of one that is not
_RECORD_DRAWN_S, _RECORD_PLAIN_S = _D.sim.record_every_s, 0.05


#: the wall time [ns since 1970] the command started its run (set by :func:`_check_exports`)
_STARTED_NS: int | None = None


def _check_exports(png: Path | None, gif: Path | None, mcap: Path | None, rosbag: Path | None,
                   layout: Path | None, start_time: str | None = None) -> None:
    """Before any work: the outputs can be written, name distinct paths, and their extras are installed."""
    from ..export import require_mcap, require_ros
    from ..export.rosbag import ROSBAG_KIND
    from ..outputs import Output, check_outputs

    check_outputs(Output("--png", png), Output("--gif", gif), Output("--mcap", mcap),
                  Output("--rosbag", rosbag, kind=ROSBAG_KIND), Output("--foxglove-layout", layout))

    if mcap is not None:
        require_mcap()
    if rosbag is not None:
        require_ros()
    global _STARTED_NS
    _STARTED_NS = start_time_ns(start_time)  # the run's start (or --start-time): the files' log time of t = 0


def _export(m, result, profile, mcap: Path | None, rosbag: Path | None, layout: Path | None, meta: dict,
            obstacles: dict | None = None, started_ns: int | None = None) -> None:
    from .. import __version__
    from ..export import foxglove_layout, write_missions

    if mcap is not None or rosbag is not None:
        write_missions(m, [result], mcap=mcap, rosbag=rosbag, profile=profile, obstacles=obstacles,
                       start_ns=started_ns if started_ns is not None else _STARTED_NS,
                       metadata=meta | {"seed": result.seed, "version": __version__, "profile": profile.name})
        for kind, p in (("MCAP", mcap), ("rosbag2", rosbag)):
            if p is not None:
                err_console.print(f"{kind} -> {p}")
    if layout is not None:
        from ..outputs import atomic_text

        atomic_text(layout, foxglove_layout())
        err_console.print(f"Foxglove layout -> {layout}")

Faults = Annotated[str, typer.Option("--faults", help="Motor faults: none, light or severe (thesis 4.6).")]
Seed = Annotated[int, typer.Option("--seed", help="Random seed of the run.")]
Mode = Annotated[str, typer.Option("--mode", help="kinematic or dynamic (motors, PID, dead band).")]
Kr = Annotated[float, typer.Option("--kr", help="Follow-line gain K_R, in (0, 100].")]
Weights = Annotated[str, typer.Option("--weights", help="Free-path weights P_goal,P_line (Table 4.6: 0.8,0.2).")]
Obstacle = Annotated[list[str] | None, typer.Option("--obstacle", help="An obstacle EDGE@FRACTION, e.g. T5@0.5 "
                                                                      "(repeatable).")]
Precision = Annotated[str, typer.Option("--precision", help="Waypoints: low, high or dense.")]
Corners = Annotated[str, typer.Option("--corners", help="At corners: aid-points or rotate.")]
Offset = Annotated[str, typer.Option("--offset", help="What follow-line sees: sensors, cdrt-axle or cdrt-sensor.")]
Png = Annotated[Path | None, typer.Option("--png", help="Draw the driven path over the map.")]
Gif = Annotated[Path | None, typer.Option("--gif", help="Animate the robot with its sensor readings and state.")]
Json = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")]
Mcap = Annotated[Path | None, typer.Option("--mcap", help="Write the run as an MCAP file for Foxglove (needs "
                                                          "topotrack[mcap]).")]
Rosbag = Annotated[Path | None, typer.Option("--rosbag", help="Write the run as a rosbag2 folder for ros2 bag play "
                                                              "(needs topotrack[ros]).")]
Layout = Annotated[Path | None, typer.Option("--foxglove-layout", help="Write the Foxglove layout that shows these "
                                                                       "outputs (3D, plots, events).")]
Robot = Annotated[str, typer.Option("--robot", help="Robot profile name or .toml file.")]
NoRecovery = Annotated[bool, typer.Option("--no-recovery", help="On a lost line stop and alert at once (the "
                                                                 "thesis), without searching for it first.")]
LineLaw = Annotated[str, typer.Option("--line-law", help="Follow-line law: p (eq. 3.15-3.16, the thesis), pd, pid "
                                                        "or kalman (its future work; see reproduce's line-laws).")]
BackOff = Annotated[str, typer.Option("--back-off", help="After an obstruction: turn (round, and follow the line "
                                                           "back to the last node) or reverse (drive back blind).")]
OpenRotations = Annotated[bool, typer.Option("--open-rotations", help="Rotate in place by the encoders alone (the "
                                                                      "thesis), not ending on the line.")]


def _options(faults, mode, kr, weights, precision, corners, offset, record, recovery=True, close_rotations=True,
             line_law=None, back_off=None):
    from ..execution.weights import SchemaWeights
    from ..missions import MISSION_SIM
    from ..missions.options import option_problem
    from ..simulation.params import LINE_LAWS, MODES, OFFSET_SOURCES

    line_law = line_law or MISSION_SIM.line_law
    back_off = back_off or _D.back_off
    for name, value, choices in (("--mode", mode, MODES), ("--line-law", line_law, LINE_LAWS),
                                 ("--offset", offset, OFFSET_SOURCES)):  # SimConfig's choices
        if value not in choices:
            raise typer.BadParameter(f"{value!r} is not one of {', '.join(choices)}", param_hint=name)
    try:
        pg, pl = (float(v) for v in weights.split(","))
    except ValueError:
        raise typer.BadParameter(f"{weights!r} is not two numbers P_goal,P_line", param_hint="--weights") from None
    # the mission options' own rules (missions.options.option_problem), as the web API and campaigns apply them
    for flag, key, value, given in (("--faults", "faults", faults, repr(faults)),
                                    ("--back-off", "back_off", back_off, repr(back_off)),
                                    ("--precision", "precision", precision, repr(precision)),
                                    ("--corners", "corners", corners, repr(corners)), ("--kr", "k_r", kr, repr(kr)),
                                    ("--weights", "weights", [pg, pl], weights)):
        problem = option_problem(key, value)
        if problem:
            raise typer.BadParameter(f"{problem} [got {given}]", param_hint=flag)
    return MissionOptions(precision=precision, corners=corners, faults=faults, k_r=kr, back_off=back_off,
                          weights=SchemaWeights.free_path(pg, pl),
                          sim=replace(MISSION_SIM, mode=mode, offset_source=offset, record_every_s=record,
                                      recovery=recovery and MISSION_SIM.recovery,
                                      close_rotations=close_rotations and MISSION_SIM.close_rotations,
                                      line_law=line_law))


def _meta(opts: MissionOptions, obstacle: list[str] | None) -> dict:
    """The mission's options as plain values (the exports' metadata)."""
    sim = opts.sim
    return {"mode": sim.mode, "faults": str(opts.faults), "k_r": opts.k_r,
            "weights": [opts.weights.free.goal, opts.weights.free.line], "precision": opts.precision,
            "corners": opts.corners, "offset": sim.offset_source, "line_law": sim.line_law,
            "recovery": sim.recovery, "close_rotations": sim.close_rotations, "back_off": opts.back_off,
            "obstacles": list(obstacle or []),
            "record_every_s": sim.record_every_s}


def _report(m, result, obstacles, png, gif, json_out, extra: dict | None = None, profile=None) -> None:
    if png is not None:
        from ..plotting.maps import save_map_png
        from ..plotting.missions import draw_mission

        save_map_png(draw_mission(m, result, obstacles), png)
        err_console.print(f"drawing -> {png}")
    if gif is not None:
        from ..plotting.missions import animate_mission

        with err_console.status("rendering the animation …"):
            animate_mission(m, result, gif, obstacles=obstacles, profile=profile)
        err_console.print(f"animation -> {gif}")
    d = with_feature_ids(m, result.to_dict()) | (extra or {})
    if json_out:
        print_json(d)
        return
    print_mission(m.name, d)
    if d["replans"] or d["blocked"]:
        out_console.print(f"re-plans {d['replans']}, blocked: {', '.join(map(printable, d['blocked'])) or '-'}")
    for ev in result.events:
        out_console.print("  " + ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={printable(str(v))}"
                                           for k, v in ev.items()))


def print_mission(name: str, d: dict, how: str = "") -> None:
    """The three lines of a mission's text report from its ``run --json`` object ``d``."""
    out_console.print(f"{printable(name)}: {d['outcome']}{' — goal reached' if d['reached'] else ''}{how}")
    out_console.print(f"route driven: {' - '.join(map(printable, d['route']))}")
    out_console.print(f"time {d['time_s']:.2f} s, distance {d['distance_m']:.2f} m, max error "
                      f"{d['max_error_m'] * 1000:.2f} mm, rms {d['lateral_rms_m'] * 1000:.2f} mm, eq. 4.1 error "
                      f"{d['eq41_error_m'] * 1000:.4f} mm")


@reports_errors
def run_command(
    map_: Annotated[str, typer.Argument(metavar="MAP", help="A built-in map name or a map file path.")],
    start: Annotated[str, typer.Argument(help="Start node.")],
    goal: Annotated[str, typer.Argument(help="Goal node.")],
    faults: Faults = str(_D.faults), seed: Seed = 0, mode: Mode = _D.sim.mode, kr: Kr = _D.k_r,
    weights: Weights = _WEIGHTS, obstacle: Obstacle = None, precision: Precision = _D.precision,
    corners: Corners = _D.corners, offset: Offset = _D.sim.offset_source, robot: Robot = DEFAULT_PROFILE,
    memory: Annotated[Path | None, typer.Option("--memory", help="Route memory file.")] = None,
    no_memory: Annotated[bool, typer.Option("--no-memory", help="Do not use the route memory.")] = False,
    no_recovery: NoRecovery = False, open_rotations: OpenRotations = False, line_law: LineLaw = _D.sim.line_law,
    back_off: BackOff = _D.back_off, png: Png = None, gif: Gif = None, json_out: Json = False, mcap: Mcap = None,
    rosbag: Rosbag = None, foxglove_layout: Layout = None, start_time: StartTime = None,
    via: Annotated[str | None, typer.Option(
        "--via", help="Nodes to pass on the way, comma separated, in the order of least total cost (plan --via); "
        "the route is driven as a tour: an obstructed stretch is detoured to its next node.")] = None,
    keep_order: Annotated[bool, typer.Option("--keep-order", help="Pass the --via nodes in the order given.")] = False,
    avoid: Annotated[str | None, typer.Option("--avoid", help="Edges closed from the start, comma separated (as "
                                              "plan --avoid): the route and every re-plan go around them.")] = None,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Transport: plan START→GOAL, drive it with the schema controller, re-plan around obstacles."""
    _check_exports(png, gif, mcap, rosbag, foxglove_layout, start_time)
    from ..maps import load_map
    from ..missions import parse_obstacles, run_transport
    from ..planning.memory import RouteMemory
    from ..robot import load_profile

    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    profile = load_profile(robot)
    record = _RECORD_DRAWN_S if (png or gif or mcap or rosbag) else _RECORD_PLAIN_S
    opts = _options(faults, mode, kr, weights, precision, corners, offset, record, not no_recovery, not open_rotations,
                    line_law, back_off)
    obstacles = parse_obstacles(m, obstacle or [])
    closed = split_list(avoid)
    for eid in closed:
        m.edge(eid)  # UnknownEdgeError with close names, before any work
    if closed and (via is not None or keep_order):
        raise typer.BadParameter("--avoid does not go with --via yet: plan the via route with plan --avoid")
    if via is not None or keep_order:
        _run_via(m, (start, goal, split_list(via), keep_order), (seed, obstacles, opts, profile),
                 (png, gif, json_out, mcap, rosbag, foxglove_layout, obstacle))
        return
    with leg_progress(f"simulating {printable(m.name)}") as progress:
        if no_memory or closed:
            (result,) = run_transport(m, start, goal, seeds=[seed], obstacles=obstacles, options=opts, profile=profile,
                                      progress=progress, avoid=closed)
        else:
            with RouteMemory(memory) as mem:
                (result,) = run_transport(m, start, goal, seeds=[seed], obstacles=obstacles, options=opts,
                                          profile=profile, memory=mem, progress=progress)
    _export(m, result, profile, mcap, rosbag, foxglove_layout,
            {"mission": "transport", "start": start, "goal": goal, "options": _meta(opts, obstacle)}, obstacles)
    _report(m, result, obstacles, png, gif, json_out, profile=profile)


def _auto_tour(m, cover: str, start: str | None):
    """``inspect --tour auto``: the least-cost tour covering ``cover`` (``topotrack tour``), as a Route."""
    from .tour import planned_tour

    t = planned_tour(m, cover, start)
    err_console.print(f"tour: {' '.join(map(printable, t.nodes))} (cost {t.cost:.6g}"
                      f"{', optimal' if t.optimal else ''})")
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
        (result,) = run_inspection(m, route, seeds=[seed], obstacles=obstacles, options=opts,
                                   profile=profile, progress=progress)
    _export(m, result, profile, mcap, rosbag, foxglove_layout,
            {"mission": "transport", "start": start, "goal": goal, "via": list(order.via),
             "options": _meta(opts, obstacle)}, obstacles)
    _report(m, result, obstacles, png, gif, json_out, {"via_order": list(order.via)}, profile=profile)


@reports_errors
def inspect_command(
    map_: Annotated[str, typer.Argument(metavar="MAP", help="A built-in map name or a map file path.")],
    tour: Annotated[str, typer.Option("--tour", help="Nodes of the tour, comma separated (B,C,M,J,...), or auto: "
                                      "the least-cost tour covering the --cover edges (topotrack tour).")],
    faults: Faults = str(_D.faults), seed: Seed = 0, mode: Mode = _D.sim.mode, kr: Kr = _D.k_r,
    weights: Weights = _WEIGHTS, obstacle: Obstacle = None, precision: Precision = _D.precision,
    corners: Corners = _D.corners, offset: Offset = _D.sim.offset_source, robot: Robot = DEFAULT_PROFILE,
    no_recovery: NoRecovery = False, open_rotations: OpenRotations = False, line_law: LineLaw = _D.sim.line_law,
    back_off: BackOff = _D.back_off, png: Png = None, gif: Gif = None, json_out: Json = False, mcap: Mcap = None,
    rosbag: Rosbag = None, foxglove_layout: Layout = None, start_time: StartTime = None,
    cover: Annotated[str, typer.Option("--cover", help="With --tour auto: the edges to cover, all or ids comma "
                                       "separated.")] = "all",
    start: Annotated[str | None, typer.Option("--start", help="With --tour auto: the node the tour starts and "
                                              "ends at (default: the map's first node).")] = None,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Inspection: drive a tour on dense control points (an obstructed edge is detoured)."""
    _check_exports(png, gif, mcap, rosbag, foxglove_layout, start_time)
    from ..maps import load_map
    from ..missions import parse_obstacles, run_inspection
    from ..robot import load_profile

    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    profile = load_profile(robot)
    record = _RECORD_DRAWN_S if (png or gif or mcap or rosbag) else _RECORD_PLAIN_S
    opts = _options(faults, mode, kr, weights, precision, corners, offset, record, not no_recovery, not open_rotations,
                    line_law, back_off)
    obstacles = parse_obstacles(m, obstacle or [])
    planned = _auto_tour(m, cover, start) if tour.strip().lower() == "auto" else split_list(tour)
    nodes = list(planned.nodes) if not isinstance(planned, list) else planned
    with leg_progress(f"simulating the {printable(m.name)} tour") as progress:
        (result,) = run_inspection(m, planned, seeds=[seed], obstacles=obstacles, options=opts, profile=profile,
                                   progress=progress)
    _export(m, result, profile, mcap, rosbag, foxglove_layout,
            {"mission": "inspection", "tour": nodes, "start": nodes[0], "goal": nodes[-1],
             "options": _meta(opts, obstacle)}, obstacles)
    _report(m, result, obstacles, png, gif, json_out, profile=profile)
