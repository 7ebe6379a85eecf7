"""The route memory — the thesis' "tabela de reminiscência" (section 3.3).

The robot keeps, per map, a table of the (at most) 10 routes it uses most, each with its
start, goal, nodes and weekly use count, plus the 3 routes used most in the current week
that are not in the table (the candidates). Before planning a trip it looks the trip up in
the table and uses the stored route unless one of its edges is known to be blocked; only
otherwise does it run Dijkstra. Rules, as implemented:

- every trip driven is recorded: its route's count for the current ISO week goes up by one;
- while the table has fewer than 10 routes a new route joins it at once; otherwise it is a
  candidate, and only the 3 candidates used most this week are kept (ties: most recent);
- at the first use in a new week the ended week's counts become the weekly use counts, and
  the table is re-ranked over table ∪ candidates: the 10 highest counts stay (ties keep the
  routes already in the table, then the most recently used); the candidates start afresh;
- routes are stored per map *fingerprint*: once a map's nodes, edges or weights change, its
  old routes are no longer offered.

It is an SQLite file (stdlib ``sqlite3``). Every read-modify-write runs in one
``BEGIN IMMEDIATE`` transaction, so processes sharing the file lose no update. A file that
is not a topotrack route memory (not SQLite, another program's database, a damaged file)
raises :class:`~topotrack.errors.RouteMemoryError` and is never touched.
"""

from __future__ import annotations

import json
import os
import sqlite3
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import platformdirs

from ..errors import RouteMemoryError, printable
from .graph import blocked_set
from .routes import Route, RouteEdge, plan_route, route_cost

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = ["RouteMemory", "default_memory_path", "plan", "TABLE_SIZE", "CANDIDATES"]

TABLE_SIZE = 10
CANDIDATES = 3
#: how long a process waits for another one's lock on the file [s]
LOCK_TIMEOUT_S = 30.0
_ROUTE_COLUMNS = {
    "id",
    "map",
    "fingerprint",
    "start",
    "goal",
    "nodes",
    "edges",
    "in_table",
    "weekly_uses",
    "week_uses",
    "total_uses",
    "last_used",
}
_APPLICATION_ID = 0x54545231  # "TTR1"
_SCHEMA_VERSION = 1
_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE routes (
    id INTEGER PRIMARY KEY,
    map TEXT NOT NULL,
    fingerprint TEXT NOT NULL,
    start TEXT NOT NULL,
    goal TEXT NOT NULL,
    nodes TEXT NOT NULL,
    edges TEXT NOT NULL,
    in_table INTEGER NOT NULL DEFAULT 0,
    weekly_uses INTEGER NOT NULL DEFAULT 0,
    week_uses INTEGER NOT NULL DEFAULT 0,
    total_uses INTEGER NOT NULL DEFAULT 0,
    last_used TEXT NOT NULL,
    UNIQUE (map, fingerprint, start, edges)
);
CREATE INDEX routes_trip ON routes (map, fingerprint, start, goal);
"""


def default_memory_path() -> Path:
    """``$TOPOTRACK_MEMORY`` if set, else ``route_memory.sqlite3`` in the user's data directory."""
    env = os.environ.get("TOPOTRACK_MEMORY")
    if env:
        return Path(env)

    return platformdirs.user_data_path("topotrack") / "route_memory.sqlite3"


def _week(t: datetime) -> str:
    y, w, _ = t.isocalendar()
    return f"{y:04d}-W{w:02d}"


class RouteMemory:
    """The route memory in an SQLite file; use as a context manager or call :meth:`close`.

    Parameters:
        path: the file (created if missing, with its folder); default :func:`default_memory_path`.
        clock: returns the current time (tests pass a fake clock to cross weeks).
    """

    def __init__(
        self, path: str | Path | None = None, *, clock: Callable[[], datetime] | None = None, read_only: bool = False
    ):
        self.path = Path(path) if path is not None else default_memory_path()
        self._clock = clock or (lambda: datetime.now(UTC))
        self.read_only = read_only
        if str(path) == ":memory:" or str(path).startswith("file:"):
            # SQLite's own names: an in-memory database keeps nothing, a URI is not a file path
            raise RouteMemoryError(
                f"{printable(str(path))}: SQLite's in-memory database keeps no route; give a "
                "file path for --memory, or --no-memory"
            )
        self._conn = self._open_read_only() if read_only else self._open()

    def _open_read_only(self) -> sqlite3.Connection | None:
        """Open an existing memory for reading only (nothing is created); None when there is no file."""
        if not self.path.exists():
            return None
        if self.path.is_dir():
            raise self._fail("is a folder, not a route memory file")
        try:
            conn = sqlite3.connect(
                f"{self.path.resolve().as_uri()}?mode=ro", uri=True, timeout=LOCK_TIMEOUT_S, isolation_level=None
            )
            app_id = conn.execute("PRAGMA application_id").fetchone()[0]
            if app_id != _APPLICATION_ID:
                conn.close()
                raise self._fail("is not a topotrack route memory")
            self._check_schema(conn)
        except sqlite3.DatabaseError as err:
            raise self._fail("cannot be read (not a route memory, or damaged)", err) from err
        return conn

    # -- file handling -------------------------------------------------------------------
    def _fail(self, what: str, err: BaseException | None = None) -> RouteMemoryError:
        hint = "; move it away, or choose another file with --memory PATH (or --no-memory)"
        return RouteMemoryError(f"{self.path}: {what}{hint}" + (f" [{err}]" if err else ""))

    def _open(self) -> sqlite3.Connection:
        if self.path.is_dir():
            raise self._fail("is a folder, not a route memory file")
        existed = self.path.exists() and self.path.stat().st_size > 0
        if not self.path.exists():
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise self._fail("cannot create its folder", err) from err
        try:
            conn = sqlite3.connect(self.path, timeout=LOCK_TIMEOUT_S, isolation_level=None)
        except sqlite3.Error as err:
            raise self._fail("cannot be opened", err) from err
        try:
            app_id = conn.execute("PRAGMA application_id").fetchone()[0]
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if app_id == _APPLICATION_ID:
                version = conn.execute("PRAGMA user_version").fetchone()[0]
                if version != _SCHEMA_VERSION:
                    raise self._fail(
                        f"is a route memory of schema version {version}, this topotrack reads version {_SCHEMA_VERSION}"
                    )
                check = conn.execute("PRAGMA quick_check").fetchone()[0]
                if check != "ok" or not {"meta", "routes"} <= tables:
                    raise self._fail(f"is a damaged route memory ({check})")
                self._check_schema(conn)
            elif (
                app_id == 0
                and conn.execute("PRAGMA user_version").fetchone()[0] == 0
                and not conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0]
            ):
                # an empty database (a new file): nothing in it, not even a view or a version mark
                conn.execute("BEGIN IMMEDIATE")
                if conn.execute("PRAGMA application_id").fetchone()[0] == 0:  # nobody raced us
                    for statement in _SCHEMA.split(";"):  # executescript would commit early
                        if statement.strip():
                            conn.execute(statement)
                    conn.execute(f"PRAGMA application_id = {_APPLICATION_ID}")
                    conn.execute(f"PRAGMA user_version = {_SCHEMA_VERSION}")
                    conn.execute("INSERT INTO meta VALUES ('week', ?)", (_week(self._clock()),))
                conn.execute("COMMIT")
            else:
                what = "another program's SQLite database" if existed else "not a route memory"
                raise self._fail(f"is {what}, not a topotrack route memory")
        except sqlite3.OperationalError as err:
            conn.close()
            if "locked" in str(err):
                raise self._fail(f"is locked by another process (waited {LOCK_TIMEOUT_S:g} s); try again", err) from err
            raise self._fail("cannot be read or written", err) from err
        except sqlite3.DatabaseError as err:
            conn.close()
            raise self._fail("is not a topotrack route memory (not an SQLite database, or damaged)", err) from err
        except RouteMemoryError:
            conn.close()
            raise
        return conn

    def _check_schema(self, conn: sqlite3.Connection) -> None:
        """A route memory of our schema: its ``routes`` columns and the ``meta`` row of the week."""
        columns = {r[1] for r in conn.execute("PRAGMA table_info(routes)")}
        if columns != _ROUTE_COLUMNS:
            missing = ", ".join(sorted(_ROUTE_COLUMNS - columns)) or "none"
            raise self._fail(f"is a damaged route memory (routes columns missing: {missing})")
        if conn.execute("SELECT value FROM meta WHERE key = 'week'").fetchone() is None:
            raise self._fail("is a damaged route memory (no 'week' entry in meta)")

    def close(self) -> None:
        if self._conn is not None:
            self._conn.close()

    def __enter__(self) -> RouteMemory:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        c = self._conn
        if self.read_only:
            raise RouteMemoryError(f"{self.path}: opened for reading only")
        try:
            c.execute("BEGIN IMMEDIATE")
        except sqlite3.Error as err:
            raise self._fail("cannot be locked for writing", err) from err
        try:
            self._roll_over(c)
            yield c
            c.execute("COMMIT")
        except sqlite3.Error as err:  # e.g. a read-only file or folder, a full disk
            if c.in_transaction:
                c.execute("ROLLBACK")
            raise self._fail("cannot be written", err) from err
        except BaseException:
            if c.in_transaction:
                c.execute("ROLLBACK")
            raise

    # -- the table ----------------------------------------------------------------------
    def _roll_over(self, c: sqlite3.Connection) -> None:
        now = _week(self._clock())
        stored = c.execute("SELECT value FROM meta WHERE key = 'week'").fetchone()[0]
        if now == stored:
            return
        c.execute("UPDATE routes SET weekly_uses = week_uses")
        for map_name, fingerprint in c.execute("SELECT DISTINCT map, fingerprint FROM routes").fetchall():
            ranked = c.execute(
                "SELECT id FROM routes WHERE map = ? AND fingerprint = ?"
                " ORDER BY weekly_uses DESC, in_table DESC, last_used DESC, id",
                (map_name, fingerprint),
            ).fetchall()
            keep = [r[0] for r in ranked[:TABLE_SIZE]]
            drop = [r[0] for r in ranked[TABLE_SIZE:]]
            c.executemany("UPDATE routes SET in_table = 1 WHERE id = ?", [(i,) for i in keep])
            c.executemany("DELETE FROM routes WHERE id = ?", [(i,) for i in drop])
        c.execute("UPDATE routes SET week_uses = 0")
        c.execute("UPDATE meta SET value = ? WHERE key = 'week'", (now,))

    def record(self, m: TopoMap, route: Route) -> None:
        """Count one use of ``route`` on map ``m`` this week (adds it to the table or candidates)."""
        edges = json.dumps([[e.id, e.reversed] for e in route.edges])
        now = self._clock().isoformat()
        with self._transaction() as c:
            c.execute(
                """INSERT INTO routes (map, fingerprint, start, goal, nodes, edges, week_uses, total_uses, last_used)
                   VALUES (?, ?, ?, ?, ?, ?, 1, 1, ?)
                   ON CONFLICT (map, fingerprint, start, edges) DO UPDATE SET
                       week_uses = week_uses + 1, total_uses = total_uses + 1, last_used = excluded.last_used""",
                (m.name, m.fingerprint, route.start, route.goal, json.dumps(list(route.nodes)), edges, now),
            )
            # one table per map *content*: two different maps that share a name share nothing
            in_table = c.execute(
                "SELECT COUNT(*) FROM routes WHERE map = ? AND fingerprint = ? AND in_table = 1",
                (m.name, m.fingerprint),
            ).fetchone()[0]
            if in_table < TABLE_SIZE:
                c.execute(
                    "UPDATE routes SET in_table = 1 WHERE map = ? AND fingerprint = ? AND start = ? AND edges = ?",
                    (m.name, m.fingerprint, route.start, edges),
                )
            extra = c.execute(
                "SELECT id FROM routes WHERE map = ? AND fingerprint = ? AND in_table = 0"
                " ORDER BY week_uses DESC, last_used DESC, id LIMIT -1 OFFSET ?",
                (m.name, m.fingerprint, CANDIDATES),
            ).fetchall()
            c.executemany("DELETE FROM routes WHERE id = ?", extra)

    def lookup(self, m: TopoMap, start: str, goal: str, blocked: Iterable[str] = ()) -> Route | None:
        """The stored route of the table for this trip, skipping any that crosses a ``blocked`` edge."""
        blocked = set(blocked)
        with self._transaction() as c:
            rows = c.execute(
                """SELECT nodes, edges FROM routes
                   WHERE map = ? AND fingerprint = ? AND start = ? AND goal = ? AND in_table = 1
                   ORDER BY weekly_uses DESC, week_uses DESC, last_used DESC, id""",
                (m.name, m.fingerprint, start, goal),
            ).fetchall()
        for nodes_json, edges_json in rows:
            edges = tuple(RouteEdge(i, bool(r)) for i, r in json.loads(edges_json))
            if any(e.id in blocked for e in edges):
                continue
            cost = route_cost(m, edges)
            return Route(
                m.name, tuple(json.loads(nodes_json)), edges, cost, from_memory=True, blocked=tuple(sorted(blocked))
            )
        return None

    def table(self, map_name: str | None = None) -> list[dict]:
        """The stored routes (table and candidates), most used first, as plain dicts (read only: the
        counts as stored, a new week's re-ranking is left to the next use)."""
        if self._conn is None:
            return []
        query = (
            """SELECT map, start, goal, nodes, in_table, weekly_uses, week_uses, total_uses, last_used, fingerprint
                   FROM routes WHERE ? IS NULL OR map = ?
                   ORDER BY map, fingerprint, in_table DESC, weekly_uses DESC, week_uses DESC, last_used DESC, id""",
            (map_name, map_name),
        )
        if self.read_only:
            rows = self._conn.execute(*query).fetchall()
        else:
            with self._transaction() as c:
                rows = c.execute(*query).fetchall()
        keys = (
            "map",
            "start",
            "goal",
            "nodes",
            "in_table",
            "weekly_uses",
            "week_uses",
            "total_uses",
            "last_used",
            "fingerprint",
        )
        out = []
        for r in rows:
            d = dict(zip(keys, r))
            d["nodes"] = json.loads(d["nodes"])
            d["in_table"] = bool(d["in_table"])
            out.append(d)
        return out


def plan(
    m: TopoMap,
    start: str,
    goal: str,
    *,
    blocked: Iterable[str] = (),
    tie_break: str = "default",
    memory: RouteMemory | None = None,
) -> Route:
    """Plan a trip as the robot does: the route memory first, Dijkstra otherwise; the use is recorded.

    With ``memory=None`` this is :func:`~topotrack.planning.routes.plan_route`. Start, goal and
    the blocked edges are checked against the map before the memory is consulted.
    """
    blocked = tuple(blocked)
    m.node(start), m.node(goal)
    blocked_set(m, blocked)  # an unknown id is an error whether or not the memory has the trip
    route = memory.lookup(m, start, goal, blocked) if memory is not None else None
    if route is None:
        route = plan_route(m, start, goal, blocked=blocked, tie_break=tie_break)
    if memory is not None:
        memory.record(m, route)
    return route
