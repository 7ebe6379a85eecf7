"""The ``topotrack`` command: each sub-command parses, calls one library function and writes the result.

Results go to stdout (``--json``: exactly one object); logs and progress go to stderr.
"""

from __future__ import annotations

from typing import Annotated

import typer

from .agv import agv_command
from .bench import bench_command
from .calibrate import calibrate_command
from .common import show_map_warnings
from .compare import compare_command
from .firmware import firmware_command
from .fleet import fleet_command
from .maps import map_app, maps_command
from .missions import inspect_command, run_command
from .plan import memory_app, plan_command
from .reproduce import reproduce_command
from .sweep import sweep_command
from .tour import tour_command
from .trajectory import trajectory_command
from .vda5050 import vda5050_app
from .view import view_command

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

app = typer.Typer(
    name="topotrack",
    help="Plan and simulate line-following robots on topological maps of painted tracks.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode=None,  # help texts are plain: "[m]" is a unit, not markup
)


def _version(value: bool) -> None:
    if value:
        from .. import __version__

        typer.echo(f"topotrack {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """Plan and simulate line-following robots on topological maps of painted tracks."""


app.command("maps")(maps_command)
app.add_typer(map_app, name="map")
app.command("plan")(plan_command)
app.add_typer(memory_app, name="memory")
app.command("tour")(tour_command)
app.command("trajectory")(trajectory_command)
app.command("run")(run_command)
app.command("inspect")(inspect_command)
app.command("compare")(compare_command)
app.command("fleet")(fleet_command)
app.command("calibrate")(calibrate_command)
app.command("bench")(bench_command)
app.command("reproduce")(reproduce_command)
app.command("sweep")(sweep_command)
app.command("view")(view_command)
app.command("firmware")(firmware_command)
app.add_typer(vda5050_app, name="vda5050")
app.command("agv")(agv_command)


def main() -> None:
    show_map_warnings()
    app()
