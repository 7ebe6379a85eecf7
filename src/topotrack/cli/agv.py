"""``topotrack agv``: simulated VDA 5050 vehicles on an MQTT broker."""

from __future__ import annotations

from typing import Annotated

import typer

from ..errors import printable
from .common import MapFormat, MapGraph, MapLevel, err_console, fail, map_options, reports_errors, split_list
from .mission_options import MapArg

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


@reports_errors
def agv_command(
    map_: MapArg,
    broker: Annotated[str, typer.Option("--broker", help="The MQTT broker, HOST:PORT.")] = "127.0.0.1:1883",
    robots: Annotated[int, typer.Option("--robots", min=1, max=64, help="How many vehicles.")] = 1,
    homes: Annotated[
        str | None, typer.Option("--homes", help="Their start nodes, comma separated (default: spread over the map).")
    ] = None,
    manufacturer: Annotated[str, typer.Option("--manufacturer", help="The vehicles' manufacturer.")] = "topotrack",
    serial_prefix: Annotated[str, typer.Option("--serial-prefix", help="Serial numbers: this and 1, 2, …")] = "asuro-",
    interface: Annotated[str, typer.Option("--interface-name", help="The topics' first level.")] = "uagv",
    version: Annotated[str, typer.Option("--vda-version", help="2.0, 2.1 or 3.0 (the topics' vN: v2, v3).")] = "2.1",
    speedup: Annotated[
        float, typer.Option("--speedup", min=0.01, max=1000.0, help="Simulated seconds per wall second.")
    ] = 1.0,
    mode: Annotated[str, typer.Option("--mode", help="kinematic or dynamic.")] = "kinematic",
    faults: Annotated[str, typer.Option("--faults", help="none, light or severe.")] = "none",
    seed: Annotated[int, typer.Option("--seed", help="The first vehicle's seed (the next ones count up).")] = 0,
    duration: Annotated[
        float | None,
        typer.Option("--duration", min=0.0, help="Stop after this many wall seconds (default: at Ctrl-C)."),
    ] = None,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Run simulated VDA 5050 vehicles on MAP: each takes orders and instant actions on
    INTERFACE/v2/MANUFACTURER/SERIAL/{order,instantActions} (v3 for --vda-version 3.0) and publishes its
    state, visualization, connection and factsheet."""
    from ..agv import make_vehicles
    from ..agv.link import AgvLoop, Link, topic_root
    from ..fleet.driving import check_homes, spread_homes
    from ..maps import load_map
    from ..robot import load_profile
    from ..simulation.params import FAULTS, MODES
    from ..vda5050.orders import PROTOCOL_VERSIONS

    if version not in PROTOCOL_VERSIONS:
        raise fail(f"--vda-version: {version!r} is not one of {', '.join(PROTOCOL_VERSIONS)}", 2)
    if mode not in MODES:
        raise fail(f"--mode: {mode!r} is not one of {', '.join(MODES)}", 2)
    if faults not in FAULTS:
        raise fail(f"--faults: {faults!r} is not one of {', '.join(FAULTS)}", 2)
    host, _, port = broker.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise fail(f"--broker: {broker!r} is not HOST:PORT", 2)
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    start = check_homes(m, split_list(homes), robots) if homes else spread_homes(m, robots)
    vehicles = make_vehicles(
        m,
        start,
        manufacturer=manufacturer,
        serial_prefix=serial_prefix,
        version=version,
        mode=mode,
        faults=faults,
        seed=seed,
    )
    profile = load_profile()
    links = [Link(v, topic_root(interface, version, manufacturer, v.serial)) for v in vehicles]
    loop = AgvLoop(links, speedup, log=lambda s: err_console.print(printable(s, 400), markup=False))
    try:
        for link in links:
            link.connect(host, int(port), profile)
            err_console.print(f"{printable(link.root)}: at {printable(link.vehicle.node)}", markup=False)
        loop.run(duration)
    except KeyboardInterrupt:
        pass
    except (ConnectionError, OSError) as err:
        raise fail(f"--broker {broker}: {err}") from None
    finally:
        for link in links:
            if getattr(link, "client", None) is not None:
                link.close()
