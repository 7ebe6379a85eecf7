"""``topotrack compare``: one transport driven with several values of its options (the same seed), overlaid."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Annotated

import typer

from ..errors import printable
from ..robot import DEFAULT_PROFILE
from .common import MapFormat, MapGraph, MapLevel, err_console, map_options, out_console, print_json, reports_errors
from .mission_options import DEFAULT_WEIGHTS, DEFAULTS, RECORD_DRAWN_S, MapArg, Obstacle, Robot, Seed, mission_options
from .mission_report import check_exports

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

#: the most runs one comparison draws (the figure's colours stay apart; a campaign is for more)
MAX_VARIANTS = 12


def _values(flag: str, text: str, sep: str = ",") -> list[str]:
    values = [v.strip() for v in text.split(sep) if v.strip()]
    if not values:
        raise typer.BadParameter("no value given", param_hint=flag)
    return values


def _variants(kr: str, faults: str, mode: str, line_law: str, precision: str, weights: str) -> list[dict]:
    lists = {
        "kr": [_number("--kr", v) for v in _values("--kr", kr)],
        "faults": _values("--faults", faults),
        "mode": _values("--mode", mode),
        "line_law": _values("--line-law", line_law),
        "precision": _values("--precision", precision),
        "weights": _values("--weights", weights, ";"),
    }
    count = 1
    for v in lists.values():
        count *= len(v)
    if count > MAX_VARIANTS:
        raise typer.BadParameter(
            f"{count} combinations; compare draws at most {MAX_VARIANTS} (a campaign file runs "
            "any grid: topotrack sweep)",
            param_hint="--kr/--faults/--mode/…",
        )
    return [dict(zip(lists, combo)) for combo in itertools.product(*lists.values())]


def _number(flag: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise typer.BadParameter(f"{text!r} is not a number", param_hint=flag) from None


_NAMES = {
    "kr": "K_R",
    "faults": "faults",
    "mode": "mode",
    "line_law": "line law",
    "precision": "precision",
    "weights": "weights",
}


@reports_errors
def compare_command(
    map_: MapArg,
    start: Annotated[str, typer.Argument(help="Start node.")],
    goal: Annotated[str, typer.Argument(help="Goal node.")],
    kr: Annotated[
        str, typer.Option("--kr", help="Follow-line gains K_R to compare, comma separated: 2,5,20.")
    ] = f"{DEFAULTS.k_r:g}",
    faults: Annotated[str, typer.Option("--faults", help="Motor faults, comma separated: none,light,severe.")] = str(
        DEFAULTS.faults
    ),
    mode: Annotated[
        str, typer.Option("--mode", help="kinematic, dynamic or both: kinematic,dynamic.")
    ] = DEFAULTS.sim.mode,
    line_law: Annotated[
        str, typer.Option("--line-law", help="Follow-line laws, comma separated: p,pd,pid,kalman.")
    ] = DEFAULTS.sim.controller.line_law,
    precision: Annotated[
        str, typer.Option("--precision", help="Waypoints, comma separated: low,high,dense.")
    ] = DEFAULTS.precision,
    weights: Annotated[
        str, typer.Option("--weights", help="Free-path weight pairs P_goal,P_line separated by ';': '0.8,0.2;0.5,0.5'.")
    ] = DEFAULT_WEIGHTS,
    seed: Seed = 0,
    obstacle: Obstacle = None,
    robot: Robot = DEFAULT_PROFILE,
    png: Annotated[
        Path | None,
        typer.Option("--png", help="Draw the runs' paths over the map and their lateral errors along the distance."),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print exactly one JSON object.")] = False,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Drive START→GOAL once per combination of the option values given (the same seed and faults draw for
    each), and compare them: a table, --png an overlay of paths and lateral errors, --json every run."""
    check_exports(png, None, None, None, None)
    from ..maps import load_map
    from ..missions import parse_obstacles, run_transport
    from ..robot import load_profile

    variants = _variants(kr, faults, mode, line_law, precision, weights)
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    profile = load_profile(robot)
    obstacles = parse_obstacles(m, obstacle or [])
    varied = [k for k in _NAMES if len({str(v[k]) for v in variants}) > 1]
    runs, results, labels = [], [], []
    for v in variants:  # every variant checked before the first run
        v["options"] = mission_options(
            v["faults"],
            v["mode"],
            v["kr"],
            v["weights"],
            v["precision"],
            DEFAULTS.corners,
            DEFAULTS.sim.offset_source,
            RECORD_DRAWN_S,
            line_law=v["line_law"],
        )
    for i, v in enumerate(variants):
        label = (
            ", ".join(f"{_NAMES[k]} {v[k]:g}" if isinstance(v[k], float) else f"{_NAMES[k]} {v[k]}" for k in varied)
            or "as given"
        )
        with err_console.status(f"run {i + 1}/{len(variants)}: {label}"):
            (r,) = run_transport(
                m, start, goal, seeds=[seed], obstacles=obstacles, options=v["options"], profile=profile
            )
        results.append(r)
        labels.append(label)
        runs.append({"label": label, "options": {k: v[k] for k in _NAMES}} | r.to_dict())
    if png is not None:
        from ..plotting.compare import draw_comparison
        from ..plotting.maps import save_map_png

        title = f"{printable(m.name)}: {printable(start)}→{printable(goal)}, seed {seed}"
        save_map_png(draw_comparison(m, results, labels, obstacles, title=title), png)
        err_console.print(f"drawing -> {png}")
    if json_out:
        print_json({"map": m.name, "start": start, "goal": goal, "seed": seed, "varied": varied, "runs": runs})
        return
    for d in runs:
        out_console.print(
            f"{printable(d['label'])}: {d['outcome']}{' — goal reached' if d['reached'] else ''}, "
            f"max error {d['max_error_m'] * 1000:.2f} mm, rms {d['lateral_rms_m'] * 1000:.2f} mm, "
            f"time {d['time_s']:.1f} s, re-plans {d['replans']}"
        )
