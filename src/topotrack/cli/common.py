"""Helpers shared by the command modules: error reporting and stdout/stderr discipline."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import wraps
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from ..errors import TopotrackError, printable

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.

F = TypeVar("F", bound=Callable[..., Any])

#: Logs, tables meant for people and progress go to stderr; stdout carries results only.
err_console = Console(stderr=True, highlight=False, soft_wrap=True, markup=False)
out_console = Console(highlight=False, soft_wrap=True, markup=False)


def show_map_warnings() -> None:
    """Print map warnings as ``warning: FILE: ITEM: message`` lines on stderr, as ``map validate``
    does, instead of Python's warning format with a source path and a code line."""
    import warnings

    from ..errors import MapWarning

    def show(message: Any, category: type, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
        if issubclass(category, MapWarning):
            text = str(message)
        else:  # a library's warning can quote a name too (matplotlib's missing glyphs)
            text = warnings.formatwarning(message, category, filename, lineno, line).rstrip("\n")
        err_console.print("\n".join(printable(part, MESSAGE_LINE_MAX) for part in text.split("\n")))

    warnings.showwarning = show


#: the longest line of an error message printed [characters]
MESSAGE_LINE_MAX = 2000


#: The options that say how to read a map file of another tool (``load_map``'s ``format``, ``level``, ``graph``).
MapFormat = Annotated[
    str | None,
    typer.Option(
        "--format",
        help="Read the map as toml, yaml, geojson (Nav2), rmf "
        "(Open-RMF nav graph or .building.yaml), tmap2 or lif "
        "(default: by suffix and content).",
    ),
]
MapLevel = Annotated[
    str | None, typer.Option("--level", help="The RMF level or LIF layout to read (default the first with lanes).")
]
MapGraph = Annotated[
    int | None,
    typer.Option("--graph", min=0, help="The RMF building's lane graph (graph_idx) to read (default the lowest)."),
]


def map_options(fmt: str | None, level: str | None, graph: int | None) -> dict[str, Any]:
    """``load_map``'s keyword options from the CLI's --format, --level and --graph."""
    return {"format": fmt, "level": level, "graph": graph}


def fail(message: str, code: int = 1) -> typer.Exit:
    # the message is plain text: "[got 0.2]" must print as written, not be taken for markup; each of
    # its lines goes through printable, so nothing in it can drive the terminal or run on for pages
    text = "\n".join(printable(line, MESSAGE_LINE_MAX) for line in str(message).split("\n"))
    err_console.print(f"[bold red]error:[/] {escape(text)}", markup=True, highlight=False)
    return typer.Exit(code)


def reports_errors(func: F) -> F:
    """Turn topotrack's own exceptions into one clear line on stderr and exit status 1."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except TopotrackError as err:
            raise fail(str(err)) from None
        except ValueError as err:  # bad option values that reached the library
            raise fail(str(err)) from None
        except OSError as err:  # a file that could not be written after all (disk full, ...)
            raise fail(f"{err.filename or 'output'}: {err.strerror or err}") from None

    return wrapper  # type: ignore[return-value]


def check_output(path: Path | None, option: str, *, folder: bool = False, kind: str | None = None) -> None:
    """Refuse an output path that cannot be written, before any work is done (the rule of
    :mod:`topotrack.outputs`: missing folders are made when the output is written; a folder output
    (``folder``, or a ``kind``) that holds files topotrack did not write is refused)."""
    from ..outputs import Output, check_outputs

    check_outputs(Output(option, path, kind=kind, folder=folder))


def print_walk(nodes: Any, edges: Any) -> None:
    """A route's or a tour's nodes and edges (with direction: ``-T7`` driven end→start), two lines on stdout."""
    out_console.print("nodes: " + " - ".join(map(printable, nodes)))
    out_console.print("edges: " + " ".join(printable(str(e)) for e in edges) + ("" if edges else "(none)"))


def print_json(obj: Any) -> None:
    """Exactly one JSON object on stdout."""
    sys.stdout.write(json.dumps(obj, allow_nan=False) + "\n")


@contextmanager
def leg_progress(title: str) -> Iterator[Callable[[str, float], None]]:
    """A progress bar on stderr for a mission: yields the ``progress(leg, fraction)`` callback."""
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
    )

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TaskProgressColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=True,
    ) as bar:
        tasks: dict[str, Any] = {}

        def update(leg: str, fraction: float) -> None:
            if leg not in tasks:
                tasks[leg] = bar.add_task(f"{title}: {leg}", total=1.0)
            bar.update(tasks[leg], completed=fraction)

        yield update


def split_list(value: str | None) -> list[str]:
    return [v.strip() for v in value.split(",") if v.strip()] if value else []


def with_feature_ids(m, d: dict) -> dict:
    """Each edge driven also by the id of its Nav2 directed feature (``nav2_id``: the file's own for a Nav2
    graph, else the one ``map export --geojson`` writes)."""
    from ..maps.geojson import feature_ids

    ids = feature_ids(m)
    d["edges"] = [e | {"nav2_id": ids[(e["id"], e["reversed"])]} for e in d["edges"]]
    return d


StartTime = Annotated[
    str | None,
    typer.Option(
        "--start-time",
        help="The wall time of simulated t = 0 in --mcap/--rosbag files, ISO 8601 "
        "(2026-05-04T09:00:00+02:00; UTC without an offset); default: when the command starts.",
    ),
]


def start_time_ns(text: str | None) -> int:
    """``--start-time`` as ns since 1970 (now when not given); a clear error for anything else."""
    import time
    from datetime import UTC, datetime

    if text is None:
        return time.time_ns()
    try:
        when = datetime.fromisoformat(text)
    except ValueError:
        raise typer.BadParameter(
            f"{text!r} is not an ISO 8601 time such as 2026-05-04T09:00:00+02:00", param_hint="--start-time"
        ) from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=UTC)
    if not 0 <= when.timestamp() < 2**63 / 1e9 - 10**6:
        raise typer.BadParameter(f"{text!r} is before 1970", param_hint="--start-time")
    seconds = int(when.timestamp())
    return seconds * 1_000_000_000 + when.microsecond * 1000
