"""The mission options of ``run``, ``inspect``, ``compare`` and ``firmware``: typer's option types and
their translation into :class:`~topotrack.missions.options.MissionOptions` (whose rules they are)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from ..execution.weights import SchemaWeights
from ..missions import MISSION_SIM
from ..missions.options import MissionOptions, option_problem
from ..simulation.params import LINE_LAWS, MODES, OFFSET_SOURCES

# the defaults are the library's (MissionOptions, its SimConfig and weight table), not repeated here
DEFAULTS = MissionOptions()
DEFAULT_WEIGHTS = f"{DEFAULTS.weights.free.goal:g},{DEFAULTS.weights.free.line:g}"
#: recording period [s] of a run that is drawn, animated or exported (50 Hz), and of one that is not
RECORD_DRAWN_S, RECORD_PLAIN_S = DEFAULTS.sim.record_every_s, 0.05

Faults = Annotated[str, typer.Option("--faults", help="Motor faults: none, light or severe (thesis 4.6).")]
Seed = Annotated[int, typer.Option("--seed", help="Random seed of the run.")]
Mode = Annotated[str, typer.Option("--mode", help="kinematic or dynamic (motors, PID, dead band).")]
Kr = Annotated[float, typer.Option("--kr", help="Follow-line gain K_R, in (0, 100].")]
Weights = Annotated[str, typer.Option("--weights", help="Free-path weights P_goal,P_line (Table 4.6: 0.8,0.2).")]
Obstacle = Annotated[
    list[str] | None, typer.Option("--obstacle", help="An obstacle EDGE@FRACTION, e.g. T5@0.5 (repeatable).")
]
Precision = Annotated[str, typer.Option("--precision", help="Waypoints: low, high or dense.")]
Corners = Annotated[str, typer.Option("--corners", help="At corners: aid-points or rotate.")]
Offset = Annotated[str, typer.Option("--offset", help="What follow-line sees: sensors, cdrt-axle or cdrt-sensor.")]
Png = Annotated[Path | None, typer.Option("--png", help="Draw the driven path over the map.")]
Gif = Annotated[Path | None, typer.Option("--gif", help="Animate the robot with its sensor readings and state.")]
Json = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")]
Mcap = Annotated[
    Path | None, typer.Option("--mcap", help="Write the run as an MCAP file for Foxglove (needs topotrack[mcap]).")
]
Rosbag = Annotated[
    Path | None,
    typer.Option("--rosbag", help="Write the run as a rosbag2 folder for ros2 bag play (needs topotrack[ros])."),
]
Layout = Annotated[
    Path | None,
    typer.Option("--foxglove-layout", help="Write the Foxglove layout that shows these outputs (3D, plots, events)."),
]
Robot = Annotated[str, typer.Option("--robot", help="Robot profile name or .toml file.")]
NoRecovery = Annotated[
    bool,
    typer.Option(
        "--no-recovery", help="On a lost line stop and alert at once (the thesis), without searching for it first."
    ),
]
LineLaw = Annotated[
    str,
    typer.Option(
        "--line-law",
        help="Follow-line law: p (eq. 3.15-3.16, the thesis), pd, pid "
        "or kalman (its future work; see reproduce's line-laws).",
    ),
]
BackOff = Annotated[
    str,
    typer.Option(
        "--back-off",
        help="After an obstruction: turn (round, and follow the line "
        "back to the last node) or reverse (drive back blind).",
    ),
]
OpenRotations = Annotated[
    bool,
    typer.Option(
        "--open-rotations", help="Rotate in place by the encoders alone (the thesis), not ending on the line."
    ),
]


def mission_options(
    faults,
    mode,
    kr,
    weights,
    precision,
    corners,
    offset,
    record,
    recovery=True,
    close_rotations=True,
    line_law=None,
    back_off=None,
):
    line_law = line_law or MISSION_SIM.controller.line_law
    back_off = back_off or DEFAULTS.back_off
    for name, value, choices in (
        ("--mode", mode, MODES),
        ("--line-law", line_law, LINE_LAWS),
        ("--offset", offset, OFFSET_SOURCES),
    ):  # SimConfig's choices
        if value not in choices:
            raise typer.BadParameter(f"{value!r} is not one of {', '.join(choices)}", param_hint=name)
    try:
        pg, pl = (float(v) for v in weights.split(","))
    except ValueError:
        raise typer.BadParameter(f"{weights!r} is not two numbers P_goal,P_line", param_hint="--weights") from None
    # the mission options' own rules (missions.options.option_problem), as the web API and campaigns apply them
    for flag, key, value, given in (
        ("--faults", "faults", faults, repr(faults)),
        ("--back-off", "back_off", back_off, repr(back_off)),
        ("--precision", "precision", precision, repr(precision)),
        ("--corners", "corners", corners, repr(corners)),
        ("--kr", "k_r", kr, repr(kr)),
        ("--weights", "weights", [pg, pl], weights),
    ):
        problem = option_problem(key, value)
        if problem:
            raise typer.BadParameter(f"{problem} [got {given}]", param_hint=flag)
    return MissionOptions(
        precision=precision,
        corners=corners,
        faults=faults,
        k_r=kr,
        back_off=back_off,
        weights=SchemaWeights.free_path(pg, pl),
        sim=replace(MISSION_SIM, mode=mode, offset_source=offset, record_every_s=record).with_controller(
            recovery=recovery and MISSION_SIM.controller.recovery,
            close_rotations=close_rotations and MISSION_SIM.controller.close_rotations,
            line_law=line_law,
        ),
    )


def options_meta(opts: MissionOptions, obstacle: list[str] | None) -> dict:
    """The mission's options as plain values (the exports' metadata)."""
    sim = opts.sim
    return {
        "mode": sim.mode,
        "faults": str(opts.faults),
        "k_r": opts.k_r,
        "weights": [opts.weights.free.goal, opts.weights.free.line],
        "precision": opts.precision,
        "corners": opts.corners,
        "offset": sim.offset_source,
        "line_law": sim.controller.line_law,
        "recovery": sim.controller.recovery,
        "close_rotations": sim.controller.close_rotations,
        "back_off": opts.back_off,
        "obstacles": list(obstacle or []),
        "record_every_s": sim.record_every_s,
    }


MapArg = Annotated[str, typer.Argument(metavar="MAP", help="A built-in map name or a map file path.")]
StartArg = Annotated[str, typer.Argument(help="Start node.")]
GoalArg = Annotated[str, typer.Argument(help="Goal node.")]
Memory = Annotated[Path | None, typer.Option("--memory", help="Route memory file.")]
NoMemory = Annotated[bool, typer.Option("--no-memory", help="Do not use the route memory.")]
Via = Annotated[
    str | None,
    typer.Option(
        "--via",
        help="Nodes to pass on the way, comma separated, in the order of least total cost (plan --via); "
        "the route is driven as a tour: an obstructed stretch is detoured to its next node.",
    ),
]
KeepOrder = Annotated[bool, typer.Option("--keep-order", help="Pass the --via nodes in the order given.")]
Avoid = Annotated[
    str | None,
    typer.Option(
        "--avoid",
        help="Edges closed from the start, comma separated (as "
        "plan --avoid): the route and every re-plan go around them.",
    ),
]
Tour = Annotated[
    str,
    typer.Option(
        "--tour",
        help="Nodes of the tour, comma separated (B,C,M,J,...), or auto: "
        "the least-cost tour covering the --cover edges (topotrack tour).",
    ),
]
Cover = Annotated[
    str, typer.Option("--cover", help="With --tour auto: the edges to cover, all or ids comma separated.")
]
TourStart = Annotated[
    str | None,
    typer.Option(
        "--start", help="With --tour auto: the node the tour starts and ends at (default: the map's first node)."
    ),
]
