"""``topotrack view``: serve the web app on this machine and open it in a browser."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import err_console, fail, out_console, reports_errors

# Imported inside the command functions, for start-up time: `topotrack --help` and the other commands start
# without loading this command's work.


@reports_errors
def view_command(
    maps: Annotated[
        list[Path] | None, typer.Argument(metavar="[MAP]...", help="Map files to offer besides the built-in maps.")
    ] = None,
    port: Annotated[int, typer.Option("--port", min=0, max=65535, help="Port (0: a free one).")] = 8765,
    host: Annotated[str, typer.Option("--host", help="Address to bind (default this machine only).")] = "127.0.0.1",
    no_browser: Annotated[bool, typer.Option("--no-browser", help="Do not open a browser.")] = False,
) -> None:
    """Serve the web app: the map drawn, routes planned by clicking, missions simulated and replayed."""
    from ..web.api import MapRegistry
    from ..web.server import is_loopback, make_server

    if not host.strip():
        # the socket library reads "" as every interface: say so, do not do it silently
        raise fail(
            "--host '': an empty address would listen on every interface; give 127.0.0.1 (this machine), "
            "or 0.0.0.0 to be reached from the network",
            2,
        )
    if not is_loopback(host):
        err_console.print(
            f"warning: --host {host}: the app will be reachable from other machines on the network; "
            "it has no login (requests naming another host are still refused)"
        )
    registry = MapRegistry(list(maps or []))
    try:
        server = make_server(registry, host, port)
    except OSError as err:
        raise fail(f"--port {port}: cannot listen on {host}:{port} ({err.strerror or err})") from None
    h, p = server.server_address[:2]
    url = f"http://{h}:{p}/"
    out_console.print(url)
    if not no_browser:
        import webbrowser

        webbrowser.open(url)
    err_console.print("serving; Ctrl-C to stop")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
