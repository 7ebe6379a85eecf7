"""The web app's HTTP server: the standard library's threaded server, bound to 127.0.0.1 by default,
serving the page and its assets from package data (nothing from a CDN) and the JSON API of
:mod:`topotrack.web.api`."""

from __future__ import annotations

import json
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from .api import MAX_BODY_BYTES, MapRegistry, handle

__all__ = ["make_server", "STATIC"]

#: The files of the page, by URL path, with their content types.
STATIC = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8")}


def _asset(name: str) -> bytes:
    return resources.files("topotrack").joinpath(f"web/static/{name}").read_bytes()


class _Handler(BaseHTTPRequestHandler):
    registry: MapRegistry
    server_version = "topotrack"

    def log_message(self, format: str, *args: Any) -> None:  # quiet: the terminal shows the URL only
        pass

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, payload: Any) -> None:
        self._send(status, json.dumps(payload, allow_nan=False).encode(), "application/json")

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        url = urlsplit(self.path)
        if url.path in STATIC:
            name, ctype = STATIC[url.path]
            self._send(HTTPStatus.OK, _asset(name), ctype)
            return
        self._json(*handle(self.registry, "GET", url.path, dict(parse_qsl(url.query)), None))

    def do_POST(self) -> None:  # noqa: N802
        url = urlsplit(self.path)
        try:
            n = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            n = -1
        if not 0 <= n <= MAX_BODY_BYTES:
            self._json(HTTPStatus.BAD_REQUEST, {"error": f"a body of 0 to {MAX_BODY_BYTES} bytes is needed"})
            return
        try:
            body = json.loads(self.rfile.read(n) or b"null")
        except (ValueError, UnicodeDecodeError):
            self._json(HTTPStatus.BAD_REQUEST, {"error": "the body is not JSON"})
            return
        self._json(*handle(self.registry, "POST", url.path, dict(parse_qsl(url.query)), body))


def make_server(registry: MapRegistry, host: str = "127.0.0.1", port: int = 0) -> ThreadingHTTPServer:
    """A server for ``registry``'s maps (``port`` 0: a free one; its URL from ``server.server_address``)."""
    handler = type("Handler", (_Handler,), {"registry": registry})
    server = ThreadingHTTPServer((host, port), handler)
    server.daemon_threads = True
    return server
