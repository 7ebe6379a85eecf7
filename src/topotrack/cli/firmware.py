"""``topotrack firmware``: the ASURO firmware for a transport, built with avr-gcc, run on a simulated chip."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from ..errors import printable
from ..robot import DEFAULT_PROFILE
from .common import err_console, leg_progress, out_console, print_json, reports_errors
from .mission_options import (
    DEFAULT_WEIGHTS,
    DEFAULTS,
    Corners,
    Faults,
    Json,
    Kr,
    Mode,
    Obstacle,
    Precision,
    Robot,
    Seed,
    Weights,
    mission_options,
)
from .mission_report import print_mission

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

Out = Annotated[Path | None, typer.Option("--out", help="Folder of the firmware project (created); needed.")]
Build = Annotated[
    bool, typer.Option("--build", help="Build it with avr-gcc -mmcu=atmega8 -Os; print flash and RAM use.")
]
Simulate = Annotated[
    bool,
    typer.Option(
        "--simulate",
        help="Build if needed and drive the mission with the firmware "
        "on a simulated ATmega8 (simavr) in the loop; print the "
        "topotrack run object.",
    ),
]
CloseRotations = Annotated[
    bool, typer.Option("--close-rotations", help="End rotations in place on the line (~0.4 KB of flash).")
]
Approach = Annotated[bool, typer.Option("--approach", help="Drive the last centimetres to the goal slowly (~0.3 KB).")]
Force = Annotated[
    bool,
    typer.Option(
        "--force", help="Write into --out even where it holds files topotrack did not write there (they are replaced)."
    ),
]
Recovery = Annotated[bool, typer.Option("--recovery", help="Search for a lost line before the alert (~1.2 KB).")]


SensorCheck = Annotated[
    bool,
    typer.Option(
        "--sensor-check",
        help="Instead of a transport (no MAP START GOAL): a "
        "firmware that sends the line, odometry and "
        "switch readings over the IR link every 250 ms, "
        "for topotrack calibrate.",
    ),
]


@reports_errors
def firmware_command(
    map_: Annotated[str | None, typer.Argument(metavar="MAP", help="A built-in map name or a map file path.")] = None,
    start: Annotated[str | None, typer.Argument(help="Start node.")] = None,
    goal: Annotated[str | None, typer.Argument(help="Goal node.")] = None,
    out: Out = None,
    build: Build = False,
    simulate: Simulate = False,
    faults: Faults = str(DEFAULTS.faults),
    seed: Seed = 0,
    mode: Mode = "dynamic",
    kr: Kr = DEFAULTS.k_r,
    weights: Weights = DEFAULT_WEIGHTS,
    obstacle: Obstacle = None,
    precision: Precision = DEFAULTS.precision,
    corners: Corners = DEFAULTS.corners,
    robot: Robot = DEFAULT_PROFILE,
    close_rotations: CloseRotations = False,
    approach: Approach = False,
    recovery: Recovery = False,
    json_out: Json = False,
    force: Force = False,
    sensor_check: SensorCheck = False,
) -> None:
    """Write the ASURO firmware that drives START→GOAL (the plan as C tables, the schema controller, a
    hardware layer shaped like AsuroLib's); --build it, or --simulate it on a simulated ATmega8.
    --sensor-check: the firmware that reports the sensors instead."""
    if out is None:
        raise typer.BadParameter("the project's folder is needed", param_hint="--out")
    if sensor_check:
        if map_ is not None:
            raise typer.BadParameter(
                "the sensor check drives no transport: give no MAP START GOAL", param_hint="--sensor-check"
            )
        _sensor_check(out, build, simulate, json_out, force)
        return
    if map_ is None or start is None or goal is None:
        raise typer.BadParameter("MAP START GOAL are needed (or --sensor-check)", param_hint="MAP START GOAL")
    from ..firmware.project import project_output
    from ..outputs import check_outputs

    check_outputs(project_output(out, force))
    if mode != "dynamic":
        raise typer.BadParameter(f"{mode!r}: the firmware drives the real (dynamic) robot", param_hint="--mode")
    from ..firmware import FIRMWARE_SIM, generate
    from ..maps import load_map
    from ..missions import parse_obstacles
    from ..robot import load_profile

    m = load_map(map_)
    profile = load_profile(robot)
    base = mission_options(
        faults, mode, kr, weights, precision, corners, FIRMWARE_SIM.offset_source, None, recovery, close_rotations
    )
    sim = base.sim.with_controller(approach_speed_m_s=DEFAULTS.sim.controller.approach_speed_m_s if approach else None)
    opts = replace(base, sim=sim)
    obstacles = parse_obstacles(m, obstacle or [])
    fp = generate(
        m,
        start,
        goal,
        opts,
        profile,
        out,
        {
            "faults": faults,
            "k_r": kr,
            "weights": weights,
            "precision": precision,
            "corners": corners,
            "close_rotations": close_rotations,
            "approach": approach,
            "recovery": recovery,
            "robot": profile.name,
        },
        force=force,
    )
    _build_and_run(m, fp, out, (build, simulate), (seed, obstacles), json_out)


def _build_and_run(m, fp, out: Path, what: tuple[bool, bool], run: tuple, json_out: bool) -> None:
    """After the project is written: report it, or --build it (``what`` = (build, simulate)), or --simulate
    it on the simulated chip (``run`` = (seed, obstacles))."""
    build, simulate = what
    seed, obstacles = run
    if not (build or simulate):
        _report_written(out, fp, json_out)
        return
    from ..firmware import build as build_project

    info = build_project(out)
    if not simulate:
        if json_out:
            print_json(
                {
                    "hex": info["hex"],
                    "flash_bytes": info["flash_bytes"],
                    "ram_bytes": info["ram_bytes"],
                    "segments": len(fp.plan.segments),
                }
            )
        else:
            out_console.print(
                f"{info['hex']}: flash {info['flash_bytes']} bytes, RAM {info['ram_bytes']} bytes "
                f"(.data + .bss) — {len(fp.plan.segments)} plan segments"
            )
        return
    from ..firmware.hil import run_hil

    with leg_progress(f"{printable(m.name)} on the simulated ATmega8") as progress:
        result, chip = run_hil(fp, Path(info["elf"]), seed, obstacles=obstacles, progress=progress)
    d = result.to_dict() | {
        "firmware": {"hex": info["hex"], "flash_bytes": info["flash_bytes"], "ram_bytes": info["ram_bytes"]} | chip
    }
    if json_out:
        print_json(d)
        return
    print_mission(m.name, d, " (firmware in the loop)")
    out_console.print(
        f"chip: {chip['steps']} steps of 1 ms, {chip['overruns']} over it; the longest "
        f"{chip['max_step_cycles']} cycles of 8000, mean {chip['mean_step_cycles']}"
    )


def _report_written(out: Path, fp, json_out: bool) -> None:
    if json_out:
        print_json({"out": str(out), "segments": len(fp.plan.segments), "route": list(fp.route.nodes)})
        return
    out_console.print(
        f"firmware project -> {out} ({len(fp.plan.segments)} plan segments, route "
        f"{' - '.join(map(printable, fp.route.nodes))}); build it with make -C {out} or --build"
    )
    err_console.print("flash it with: make -C " + str(out) + " flash PROGRAMMER=... PORT=...")


def _sensor_check(out: Path, build: bool, simulate: bool, json_out: bool, force: bool) -> None:
    """Write (and build, or run on the simulated chip for 2 s: a robot on a centred line, wheels still) the
    sensor-check firmware."""
    from ..firmware import build as build_project
    from ..firmware.project import project_output
    from ..firmware.sensor_check import write_sensor_check
    from ..outputs import check_outputs

    check_outputs(project_output(out, force))
    write_sensor_check(out, force)
    if not (build or simulate):
        if json_out:
            print_json({"out": str(out), "kind": "sensor-check"})
            return
        out_console.print(f"sensor-check project -> {out}; build it with make -C {out} or --build (see its README.md)")
        return
    info = build_project(out)
    text = None
    if simulate:
        from ..firmware.hil import line_millivolts
        from ..firmware.sensor_check import simulate_sensor_check

        still = [1000, 1000, line_millivolts(128), line_millivolts(128), 0]
        text = simulate_sensor_check(Path(info["elf"]), lambda k: still, 2000, out / "hil")
    if json_out:
        print_json(
            {"hex": info["hex"], "flash_bytes": info["flash_bytes"], "ram_bytes": info["ram_bytes"]}
            | ({"sent": text} if text is not None else {})
        )
        return
    out_console.print(f"{info['hex']}: flash {info['flash_bytes']} bytes, RAM {info['ram_bytes']} bytes")
    if text is not None:
        out_console.print("what it sends in its first 2 s on the simulated chip (robot on a centred line):")
        out_console.print(text.rstrip(), markup=False, highlight=False)
