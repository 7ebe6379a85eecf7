"""``topotrack fleet``: K robots share one map for a shift, carrying transport jobs under a traffic policy."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..errors import FleetError, printable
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
)
from .mission_options import Json, MapArg, Robot

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

Broker = Annotated[
    str | None,
    typer.Option(
        "--broker",
        help="HOST:PORT of an MQTT broker: drive the VDA 5050 vehicles there (serials --serial-prefix 1…K) "
        "with this traffic control, live, for --hours of wall time, instead of simulating (needs topotrack[vda5050]).",
    ),
]
Interface = Annotated[str, typer.Option("--interface-name", help="--broker: the topics' first level.")]
Manufacturer = Annotated[str, typer.Option("--manufacturer", help="--broker: the vehicles' manufacturer.")]
SerialPrefix = Annotated[str, typer.Option("--serial-prefix", help="--broker: their serials, this and 1…K.")]
VdaVersion = Annotated[str, typer.Option("--vda-version", help="--broker: 2.0, 2.1 or 3.0.")]


Robots = Annotated[int, typer.Option("--robots", min=1, max=64, help="How many robots share the map.")]
Hours = Annotated[float, typer.Option("--hours", min=0.001, max=168, help="Length of the shift [h].")]
ShiftSeed = Annotated[int, typer.Option("--seed", min=0, help="The run's seed (jobs, each robot's noise, delays).")]
Traffic = Annotated[
    str,
    typer.Option(
        "--traffic",
        help="none, node-locks (one robot per node, the next node taken before the edge) or reservations (ours).",
    ),
]
Nu = Annotated[
    str,
    typer.Option(
        "--nu",
        help="on: routes use the map's two-way weights (preferred directions, ν); off: each edge's length both ways.",
    ),
]
Jobs = Annotated[
    Path | None,
    typer.Option("--jobs", help="Jobs file, TOML ([[jobs]] pickup, drop, release_s, id) or CSV with those columns."),
]
JobRate = Annotated[
    float | None,
    typer.Option(
        "--job-rate",
        min=0.0,
        help="Jobs per hour, drawn at random (default 60 per robot: more than the fleet carries).",
    ),
]
JobNodes = Annotated[
    str | None, typer.Option("--job-nodes", help="Nodes jobs are drawn between, comma separated (default all).")
]
Homes = Annotated[
    str | None, typer.Option("--homes", help="Each robot's home node, comma separated (default spread over the map).")
]
ShiftMode = Annotated[str, typer.Option("--mode", help="kinematic or dynamic.")]
ShiftFaults = Annotated[str, typer.Option("--faults", help="none, light or severe, for every robot.")]
FaultyRobot = Annotated[int | None, typer.Option("--faulty-robot", min=0, help="Robot (0…K-1) given the severe fault.")]
Delays = Annotated[
    float,
    typer.Option("--delays", min=0.0, help="Random stops per robot and hour (5–30 s each, at the robot's next node)."),
]
ShiftPng = Annotated[
    Path | None,
    typer.Option("--png", help="Draw the robots' paths, waits and collisions over the map into this PNG file."),
]
ShiftMcap = Annotated[
    Path | None,
    typer.Option(
        "--mcap",
        help="Write the shift for Foxglove: every robot's pose, "
        "state and outline, the reservations, the events (needs "
        "topotrack[mcap]).",
    ),
]
Orders = Annotated[
    Path | None,
    typer.Option(
        "--vda5050-orders",
        help="Write every stretch the traffic control "
        "granted as a VDA 5050 order or update (base: the stretch, horizon: "
        "the rest of the trip), one JSON object a line.",
    ),
]


@reports_errors
def fleet_command(
    map_: MapArg,
    robots: Robots = 4,
    hours: Hours = 1.0,
    seed: ShiftSeed = 0,
    traffic: Traffic = "reservations",
    nu: Nu = "on",
    jobs: Jobs = None,
    job_rate: JobRate = None,
    job_nodes: JobNodes = None,
    homes: Homes = None,
    mode: ShiftMode = "kinematic",
    faults: ShiftFaults = "light",
    faulty_robot: FaultyRobot = None,
    delays: Delays = 0.0,
    robot: Robot = "asuro",
    png: ShiftPng = None,
    mcap: ShiftMcap = None,
    orders: Orders = None,
    json_out: Json = False,
    start_time: StartTime = None,
    broker: Broker = None,
    interface: Interface = "uagv",
    manufacturer: Manufacturer = "topotrack",
    serial_prefix: SerialPrefix = "asuro-",
    vda_version: VdaVersion = "2.1",
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Run a shift of K robots on one map: jobs (pickup → drop) handed to the nearest idle robot, every
    robot driving its stretches in the simulator, the traffic policy deciding who may enter which
    node; counts jobs, collisions (robot outlines touching), deadlocks (cycles of waits) and waits."""
    from ..fleet.options import FleetOptions
    from ..fleet.orders import OrderLog
    from ..fleet.runner import run_fleet
    from ..maps import load_map
    from ..outputs import Output, check_outputs
    from ..robot import load_profile

    check_outputs(Output("--png", png), Output("--mcap", mcap), Output("--vda5050-orders", orders))
    started_ns = start_time_ns(start_time)
    if mcap is not None:
        from ..export import require_mcap

        require_mcap()
    if nu not in ("on", "off"):
        raise FleetError(f"--nu must be on or off [got {nu!r}]")
    if jobs is not None and job_rate is not None:
        raise FleetError("give --jobs FILE or --job-rate R, not both")
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    profile = load_profile(robot)
    if broker is not None:
        if png is not None or mcap is not None or homes is not None:
            raise FleetError("--broker drives vehicles that report only their states: no --png, --mcap or --homes")
        _live(
            m,
            profile,
            broker,
            (robots, hours, seed, traffic, nu == "on"),
            (jobs, job_rate, job_nodes),
            (interface, manufacturer, serial_prefix, vda_version),
            orders,
            json_out,
        )
        return
    home_list = split_list(homes)
    options = FleetOptions(
        robots=robots,
        hours=hours,
        seed=seed,
        traffic=traffic,
        nu=nu == "on",
        mode=mode,
        faults=faults,
        faulty_robot=faulty_robot,
        delays_per_h=delays,
        homes=tuple(home_list) if home_list else None,
    )
    job_list = _job_list(m, (jobs, job_rate, job_nodes), robots, hours, seed)
    log = OrderLog(m) if orders is not None else None
    with leg_progress(f"{printable(m.name)}: {robots} robots, {hours:g} h") as progress:
        result = run_fleet(m, options, job_list, profile, progress=lambda f: progress(traffic, f), orders=log)
    title = f"{printable(m.name)}: {robots} robots, {hours:g} h, {traffic}, ν {nu}, seed {seed}"
    _write_files(m, result, log, (png, mcap, orders), profile, started_ns, title)
    if json_out:
        print_json(result.to_dict())
    else:
        _print_shift(m, result.to_dict(), f"{robots} robots, {hours:g} h, traffic {traffic}, ν {nu}")


def _job_list(m, work: tuple, robots: int, hours: float, seed: int) -> list:
    """The shift's jobs: ``work`` = (--jobs file, --job-rate, --job-nodes), the file's or drawn at the rate."""
    from ..fleet.jobs import generate_jobs, load_jobs
    from ..fleet.options import JOBS_PER_ROBOT_HOUR

    jobs, job_rate, job_nodes = work
    if jobs is not None:
        return load_jobs(jobs, m)
    rate = JOBS_PER_ROBOT_HOUR * robots if job_rate is None else job_rate
    return generate_jobs(m, rate, hours, seed, split_list(job_nodes) or None) if rate > 0 else []


def _print_shift(m, d: dict, how: str) -> None:
    """The shift's text report from its ``fleet --json`` object ``d``."""
    out_console.print(
        f"{printable(m.name)}: {how}: {d['jobs_done']} of "
        f"{d['jobs_released']} jobs done ({d['jobs_per_hour']:g} per hour), {d['collisions']} collisions, "
        f"{d['deadlocks_detected']} deadlocks ({d['deadlocks_resolved']} resolved, {d['deadlocks_unresolved']} "
        f"unresolved), waits {d['wait_s_mean']:.1f} s mean / {d['wait_s_max']:.1f} s max, {d['wall_s']:.1f} s wall"
    )
    for r in d["per_robot"]:
        out_console.print(
            f"  robot {r['robot']} (home {printable(r['home'])}): {r['jobs_done']} "
            f"job{'' if r['jobs_done'] == 1 else 's'}, "
            f"{r['distance_m']:.1f} m, waited {r['wait_s']:.0f} s, {r['outcome']}"
        )


def _write_files(
    m, result, log, files: tuple[Path | None, Path | None, Path | None], profile, started_ns: int, title: str
) -> None:
    """The shift's files (``files``: the --png, --mcap and --vda5050-orders paths): each one asked for."""
    png, mcap, orders = files
    if log is not None:
        import json

        from ..outputs import atomic_text

        atomic_text(orders, "".join(json.dumps(msg) + "\n" for msg in log.messages))
        err_console.print(f"{len(log.messages)} VDA 5050 orders and updates -> {orders}")
    if png is not None:
        from ..plotting.fleet import draw_fleet
        from ..plotting.maps import save_map_png

        save_map_png(draw_fleet(m, result, title=title), png)
        err_console.print(f"drawing -> {png}")
    if mcap is not None:
        from .. import __version__
        from ..export.fleet_mcap import write_fleet_mcap

        write_fleet_mcap(
            mcap,
            m,
            result,
            profile.require("body").radius_m,
            metadata={"version": __version__, "profile": profile.name},
            start_ns=started_ns,
        )
        err_console.print(f"MCAP -> {mcap}")


def _live(
    m, profile, broker: str, shift: tuple, work: tuple, names: tuple, orders: Path | None, json_out: bool
) -> None:
    """``--broker``: the traffic control driving VDA 5050 vehicles live (:mod:`topotrack.fleet.live`)."""
    from ..fleet.broker import FleetLink
    from ..fleet.driving import Driver
    from ..fleet.live import LiveFleet
    from ..fleet.options import FleetOptions
    from ..vda5050.orders import PROTOCOL_VERSIONS

    robots, hours, seed, traffic, nu = shift
    jobs = work[0]
    interface, manufacturer, serial_prefix, version = names
    if version not in PROTOCOL_VERSIONS:
        raise FleetError(f"--vda-version must be one of {', '.join(PROTOCOL_VERSIONS)} [got {version!r}]")
    host, _, port = broker.rpartition(":")
    if not host or not port.isdigit():
        raise FleetError(f"--broker must be HOST:PORT [got {broker!r}]")
    options = FleetOptions(robots=robots, hours=hours, seed=seed, traffic=traffic, nu=nu)
    job_list = _job_list(m, work, robots, hours, seed)
    cfg = options.driving.sim_config()
    fleet = LiveFleet(
        m,
        [f"{serial_prefix}{k + 1}" for k in range(robots)],
        job_list,
        Driver(m, options.driving, profile, cfg, nu),
        policy=traffic,
        body_radius_m=profile.require("body").radius_m,
        version=version,
        manufacturer=manufacturer,
        serial_prefix=serial_prefix,
    )
    link = FleetLink(
        fleet,
        interface=interface,
        version=version,
        manufacturer=manufacturer,
        log=lambda s: err_console.print(s, markup=False),
    )
    link.connect(host, int(port))
    try:
        wall = link.run(hours * 3600.0, until_done=jobs is not None)
    except KeyboardInterrupt:
        wall = None
    finally:
        link.close()
    d = fleet.summary(wall if wall is not None else 0.0)
    if orders is not None:
        import json

        from ..outputs import atomic_text

        atomic_text(orders, "".join(json.dumps(msg) + "\n" for _, msg in link.sent))
    if json_out:
        print_json(d)
        return
    out_console.print(
        f"{printable(m.name)}: {robots} vehicles on {broker}, traffic {traffic}: {d['jobs_done']} of "
        f"{d['jobs_released']} jobs done in {d['wall_s']:.1f} s, {d['orders_sent']} orders sent, "
        f"{d['deadlocks_detected']} cycles of waits"
    )
