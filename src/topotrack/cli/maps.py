"""``topotrack maps`` and ``topotrack map show|validate|export``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from ..errors import printable
from ..outputs import default_file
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

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

map_app = typer.Typer(help="Show, check and convert topological maps.", no_args_is_help=True)

MapArg = Annotated[str, typer.Argument(help="A built-in map (factory, office, piping) or a map file path.")]


@reports_errors
def maps_command(
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object instead of a table.")] = False,
) -> None:
    """List the built-in maps (the thesis' environments and test tracks) with their node and edge counts."""
    from ..maps import builtin_maps, load_map
    from ..maps.io import TABLE_MAPS, TEST_TRACKS

    rows = []
    for name in builtin_maps():
        m = load_map(name)
        rows.append(
            {
                "name": name,
                "kind": "test track" if name in TEST_TRACKS else "table" if name in TABLE_MAPS else "environment",
                "nodes": len(m.nodes),
                "edges": len(m.edges),
                "corrections": len(m.corrections),
                "description": m.description,
            }
        )
    if json_out:
        print_json({"maps": rows})
        return
    table = Table("map", "kind", "nodes", "edges", "corrections", "description")
    for r in rows:
        table.add_row(
            printable(r["name"]),
            r["kind"],
            str(r["nodes"]),
            str(r["edges"]),
            str(r["corrections"]),
            printable(r["description"], 400),
        )
    out_console.print(table)


@map_app.command("show")
@reports_errors
def show(
    map_: MapArg,
    png: Annotated[
        Path | None, typer.Option("--png", help="Write the drawing here (default: the map's name.png in this folder).")
    ] = None,
    no_weights: Annotated[bool, typer.Option("--no-weights", help="Label edges with their names only.")] = False,
    print_pdf: Annotated[
        Path | None,
        typer.Option(
            "--print", help="Instead, write the track at 1:1 as a PDF tiled over pages (to tape on the floor)."
        ),
    ] = None,
    paper: Annotated[str, typer.Option("--paper", help="With --print: a4, a3 or letter.")] = "a4",
    robot: Annotated[
        str, typer.Option("--robot", help="With --print: the profile whose line width and node marks are printed.")
    ] = "asuro",
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Draw a map: nodes, the smooth track, control points, edge names and weights, preferred directions (or, with
    --print, the track at 1:1 over paper pages)."""
    from ..maps import load_map
    from ..plotting.maps import draw_map, save_map_png

    check_output(png, "--png")
    check_output(print_pdf, "--print")
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    if print_pdf is not None:
        _print(m, print_pdf, paper, robot)
        if png is None:
            return
    png = png or default_file(m.name, ".png")
    check_output(png, "--png")
    path = save_map_png(draw_map(m, weights=not no_weights), png)
    err_console.print(f"{printable(m.name)}: {len(m.nodes)} nodes, {len(m.edges)} edges -> {path}")
    out_console.print(str(path))


def _print(m, path: Path, paper: str, robot: str) -> None:
    from ..plotting.printing import PAPERS, print_map
    from ..robot import load_profile

    if paper not in PAPERS:
        from .common import fail

        raise fail(f"--paper: {paper!r} is not one of {', '.join(PAPERS)}", 2)
    written, pages = print_map(m, load_profile(robot), path, paper)
    err_console.print(f"{printable(m.name)}: 1:1 on {pages} {paper} page(s) -> {written}")
    out_console.print(str(written))


@map_app.command("validate")
@reports_errors
def validate(
    file: Annotated[
        str,
        typer.Argument(
            help="Map file (.toml, .yaml/.yml, .geojson/.json; Open-RMF, tmap2 and LIF files too) or built-in name."
        ),
    ],
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Check a map file and print every problem; exit status 1 if any is an error."""
    from ..maps import check_map_file

    problems = check_map_file(file, **map_options(map_format, map_level, map_graph))
    errors = [p for p in problems if p.severity == "error"]
    for p in problems:
        out_console.print(str(p), markup=False)
    summary = f"{printable(file, 240)}: {len(errors)} error(s), {len(problems) - len(errors)} warning(s)"
    if errors:
        err_console.print(summary)
        raise typer.Exit(1)
    err_console.print(summary + " — ok")


@map_app.command("export")
@reports_errors
def export(
    map_: MapArg,
    geojson: Annotated[Path | None, typer.Option("--geojson", help="Write a Nav2 Route Server GeoJSON graph.")] = None,
    yaml: Annotated[Path | None, typer.Option("--yaml", help="Write the human format as YAML.")] = None,
    toml: Annotated[Path | None, typer.Option("--toml", help="Write the human format as TOML.")] = None,
    rmf: Annotated[Path | None, typer.Option("--rmf", help="Write an Open-RMF nav graph (YAML).")] = None,
    tmap2: Annotated[Path | None, typer.Option("--tmap2", help="Write an L-CAS tmap2 map (YAML).")] = None,
    lif: Annotated[Path | None, typer.Option("--lif", help="Write a VDMA LIF layout (JSON).")] = None,
    map_format: MapFormat = None,
    map_level: MapLevel = None,
    map_graph: MapGraph = None,
) -> None:
    """Write a map in other formats (any combination of --geojson, --yaml, --toml, --rmf, --tmap2, --lif)."""
    from ..outputs import Output, atomic_text, check_outputs

    outs = {"--geojson": geojson, "--yaml": yaml, "--toml": toml, "--rmf": rmf, "--tmap2": tmap2, "--lif": lif}
    check_outputs(*(Output(k, v) for k, v in outs.items()))
    from ..maps import dumps_geojson, dumps_lif, dumps_rmf, dumps_tmap2, dumps_toml, dumps_yaml, load_map

    dumps = {
        "--geojson": dumps_geojson,
        "--yaml": dumps_yaml,
        "--toml": dumps_toml,
        "--rmf": dumps_rmf,
        "--tmap2": dumps_tmap2,
        "--lif": dumps_lif,
    }
    targets = [(p, dumps[k]) for k, p in outs.items() if p]
    if not targets:
        from .common import fail

        raise fail("give at least one of " + ", ".join(f"{k} FILE" for k in outs), 2)
    m = load_map(map_, **map_options(map_format, map_level, map_graph))
    texts = [(path, dump(m)) for path, dump in targets]  # every text made before any file is written
    for path, text in texts:
        atomic_text(path, text)
        err_console.print(f"{printable(m.name)} -> {printable(str(path))}")
        out_console.print(str(path))
