"""The web app's HTTP server: the standard library's threaded server, bound to 127.0.0.1 by default,
serving the page and its assets from package data (nothing from a CDN) and the JSON API of
:mod:`topotrack.web.api`.

A local service is still reachable from any page the user's browser opens, so every request is
checked before it is answered:

- ``Host`` must name this server (127.0.0.1, localhost, [::1] or the ``--host`` given, with its
  port): a DNS-rebinding page, whose requests carry its own host name, is refused (421);
- a write (``POST``) must come from the page itself: an ``Origin`` (or ``Sec-Fetch-Site``) of
  another site is refused (403), and the body must be ``application/json`` (which another site
  cannot send without the browser asking first);
- a request must arrive whole within :data:`REQUEST_TIMEOUT_S` (a half-sent one cannot hold a
  thread); at most :data:`MAX_CONNECTIONS` are served at once, the rest wait their turn (up to
  :data:`QUEUE_WAIT_S`, then 503 with a JSON error), never a reset connection;
- a browser that drops a connection is not an error worth a traceback.
"""

from __future__ import annotations

import ipaddress
import json
import socket
import sys
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from .api import MAX_BODY_BYTES, MapRegistry, handle, loads_strict

__all__ = ["make_server", "STATIC", "REQUEST_TIMEOUT_S", "MAX_CONNECTIONS", "is_loopback"]

#: The files of the page, by URL path, with their content types.
STATIC = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/app.js": ("app.js", "text/javascript; charset=utf-8"),
    "/style.css": ("style.css", "text/css; charset=utf-8"),
}
#: how long a request may take to arrive, head and body [s]
REQUEST_TIMEOUT_S = 20.0
#: connections served at once; more wait their turn up to QUEUE_WAIT_S, then get 503 (simulations
#: themselves run one at a time)
MAX_CONNECTIONS = 32
QUEUE_WAIT_S = 30.0
#: connections the operating system holds before we accept them
LISTEN_BACKLOG = 128
_GONE = (BrokenPipeError, ConnectionResetError, ConnectionAbortedError, TimeoutError, socket.timeout)


def _address_literal(host: str, port: int) -> bool:
    """``host`` is ``ADDRESS:port`` with an IP address (a DNS-rebinding page always uses a name)."""
    name, _, p = host.rpartition(":")
    try:
        ipaddress.ip_address(name.strip("[]"))
    except ValueError:
        return False
    return p == str(port)


def _asset(name: str) -> bytes:
    return resources.files("topotrack").joinpath(f"web/static/{name}").read_bytes()


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


class _Handler(BaseHTTPRequestHandler):
    registry: MapRegistry
    allowed_hosts: frozenset[str]
    port: int
    #: bound to every interface: any address literal of this machine may name it as well
    wildcard: bool
    server_version = "topotrack"
    timeout = REQUEST_TIMEOUT_S  # each read of the socket; the whole request is bounded by a watchdog

    def log_message(self, format: str, *args: Any) -> None:  # quiet: the terminal shows the URL only
        pass

    def handle(self) -> None:
        try:
            super().handle()
        except _GONE:
            self.close_connection = True

    def handle_one_request(self) -> None:
        # a request that has not arrived whole in time is cut off, however slowly its bytes trickle
        watchdog = threading.Timer(REQUEST_TIMEOUT_S, self._cut_off)
        watchdog.daemon = True
        self._watchdog = watchdog
        watchdog.start()
        try:
            super().handle_one_request()
        finally:
            watchdog.cancel()

    def _cut_off(self) -> None:
        try:
            self.connection.shutdown(socket.SHUT_RDWR)
        except OSError:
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

    def _refused(self, write: bool) -> tuple[int, str] | None:
        """Why this request is not answered (status, message), or None."""
        host = (self.headers.get("Host") or "").strip().lower()
        if host not in self.allowed_hosts and not (self.wildcard and _address_literal(host, self.port)):
            return HTTPStatus.MISDIRECTED_REQUEST, f"Host {host[:80]!r} is not this server's"
        if not write:
            return None
        origin = self.headers.get("Origin")
        if origin is not None and urlsplit(origin.lower()).netloc != host:
            return HTTPStatus.FORBIDDEN, "a write from another site's page is refused"
        if self.headers.get("Sec-Fetch-Site", "same-origin") not in ("same-origin", "none"):
            return HTTPStatus.FORBIDDEN, "a write from another site's page is refused"
        if (self.headers.get("Content-Type") or "").split(";")[0].strip().lower() != "application/json":
            return HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "the body must be sent as application/json"
        return None

    def _reply(self, method: str, url: Any, body: Any) -> None:
        """Answer through the API, the query's parameters each given once (a repeat is refused, as
        a repeated key of a map file is)."""
        try:
            pairs = parse_qsl(url.query, max_num_fields=100)
        except ValueError:
            self._json(HTTPStatus.BAD_REQUEST, {"error": "too many query parameters"})
            return
        q = dict(pairs)
        if len(q) != len(pairs):
            seen: set[str] = set()
            twice = next(k for k, _ in pairs if k in seen or seen.add(k))  # type: ignore[func-returns-value]
            self._json(HTTPStatus.BAD_REQUEST, {"error": f"query parameter {twice[:80]!r} given twice"})
            return
        self._json(*handle(self.registry, method, url.path, q, body))

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        refused = self._refused(write=False)
        if refused:
            self._json(refused[0], {"error": refused[1]})
            return
        url = urlsplit(self.path)
        if url.path in STATIC:
            name, ctype = STATIC[url.path]
            self._send(HTTPStatus.OK, _asset(name), ctype)
            return
        self._reply("GET", url, None)

    def do_POST(self) -> None:  # noqa: N802
        refused = self._refused(write=True)
        if refused:
            self._json(refused[0], {"error": refused[1]})
            return
        url = urlsplit(self.path)
        try:
            n = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            n = -1
        if not 0 <= n <= MAX_BODY_BYTES:
            self._json(HTTPStatus.BAD_REQUEST, {"error": f"a body of 0 to {MAX_BODY_BYTES} bytes is needed"})
            return
        raw = self.rfile.read(n)
        self._watchdog.cancel()  # the request is in: a simulation may take longer than its arrival
        try:
            body = loads_strict(raw or b"null")
        except ValueError as err:
            self._json(HTTPStatus.BAD_REQUEST, {"error": f"the body is not JSON ({err})"})
            return
        self._reply("POST", url, body)


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    request_queue_size = LISTEN_BACKLOG

    def __init__(self, *args: Any, **kwargs: Any):
        self._slots = threading.BoundedSemaphore(MAX_CONNECTIONS)
        super().__init__(*args, **kwargs)

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(timeout=QUEUE_WAIT_S):
            _busy(request)
            self.shutdown_request(request)
            return
        super().process_request(request, client_address)

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def handle_error(self, request: Any, client_address: Any) -> None:

        err = sys.exc_info()[1]
        if isinstance(err, _GONE):
            return  # the browser went away: nothing to say
        sys.stderr.write(f"topotrack view: a request failed: {type(err).__name__}: {str(err)[:200]}\n")


def _busy(request: socket.socket) -> None:
    body = json.dumps({"error": f"the server is busy ({MAX_CONNECTIONS} requests at once); try again"}).encode()
    head = (
        f"HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nContent-Length: {len(body)}\r\n"
        "Retry-After: 1\r\nConnection: close\r\n\r\n"
    ).encode()
    try:
        request.settimeout(1.0)
        _drain(request)  # read what the client sends first: closing on unread bytes would reset it
        request.sendall(head + body)
        request.shutdown(socket.SHUT_WR)
    except OSError:
        pass


def _drain(request: socket.socket, limit: int = 1 << 20) -> None:
    data = b""
    while b"\r\n\r\n" not in data and len(data) < limit:
        chunk = request.recv(65536)
        if not chunk:
            return
        data += chunk
    head, _, rest = data.partition(b"\r\n\r\n")
    length = next(
        (
            int(v)
            for k, _, v in (line.partition(b":") for line in head.split(b"\r\n"))
            if k.strip().lower() == b"content-length" and v.strip().isdigit()
        ),
        0,
    )
    left = min(length, limit) - len(rest)
    while left > 0:
        chunk = request.recv(min(left, 65536))
        if not chunk:
            return
        left -= len(chunk)


def make_server(registry: MapRegistry, host: str = "127.0.0.1", port: int = 0) -> ThreadingHTTPServer:
    """A server for ``registry``'s maps (``port`` 0: a free one; its URL from ``server.server_address``)."""
    server_cls: type[_Server] = _Server
    if ":" in host:
        server_cls = type("Server6", (_Server,), {"address_family": socket.AF_INET6})
    # the Host names it answers: loopback by name and address, and the address it was given
    names = {"127.0.0.1", "localhost", "[::1]", host.lower() if ":" not in host else f"[{host.lower()}]"}
    handler = type(
        "Handler",
        (_Handler,),
        {"registry": registry, "allowed_hosts": frozenset(), "port": 0, "wildcard": host in ("0.0.0.0", "::")},
    )
    server = server_cls((host, port), handler)
    bound = server.server_address[1]
    handler.port = bound
    handler.allowed_hosts = frozenset(f"{n}:{bound}" for n in names) | (
        frozenset(names) if bound == 80 else frozenset()
    )
    return server
