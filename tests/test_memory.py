"""The route memory (tabela de reminiscência): persistence, ranking, weekly roll-over, sharing, bad files."""

import multiprocessing as mp
import sqlite3
from datetime import UTC, datetime, timedelta

import pytest

from topotrack.errors import RouteMemoryError
from topotrack.maps import load_map, map_from_dict, map_to_dict
from topotrack.planning.memory import CANDIDATES, TABLE_SIZE, RouteMemory, plan
from topotrack.planning.routes import plan_route


class Clock:
    def __init__(self, t=datetime(2026, 12, 7, 9, 0, tzinfo=UTC)):  # a Monday
        self.t = t

    def __call__(self):
        self.t += timedelta(seconds=1)
        return self.t

    def next_week(self):
        self.t += timedelta(days=7)


FACTORY = load_map("factory")
TRIPS = [(a, b) for a in "BCDEFGHIJKL" for b in "AKME" if a != b]


def test_plan_uses_the_memory_the_second_time_and_it_persists(tmp_path):
    path = tmp_path / "mem.sqlite3"
    with RouteMemory(path) as mem:
        first = plan(FACTORY, "B", "K", memory=mem)
        second = plan(FACTORY, "B", "K", memory=mem)
    assert not first.from_memory and second.from_memory
    assert (second.nodes, second.edges, second.cost) == (first.nodes, first.edges, first.cost)
    with RouteMemory(path) as mem:
        again = plan(FACTORY, "B", "K", memory=mem)
        assert again.from_memory
        (row,) = mem.table("factory")
    assert row["total_uses"] == 3 and row["week_uses"] == 3 and row["nodes"] == list(first.nodes)


def test_a_stored_route_over_a_blocked_edge_is_skipped(tmp_path):
    with RouteMemory(tmp_path / "m") as mem:
        plan(FACTORY, "B", "K", memory=mem)
        assert mem.lookup(FACTORY, "B", "K", blocked=["T13"]) is None
        r = plan(FACTORY, "B", "K", blocked=["T13"], memory=mem)
        assert not r.from_memory and "T13" not in [e.id for e in r.edges]
        # both routes are now stored; with T13 blocked the detour is the one offered
        assert mem.lookup(FACTORY, "B", "K", blocked=["T13"]).nodes == r.nodes


def test_routes_of_a_changed_map_are_not_offered(tmp_path):
    data = map_to_dict(FACTORY)
    data["edges"][2]["forward_weight"] = 9.0
    changed = map_from_dict(data)
    with RouteMemory(tmp_path / "m") as mem:
        plan(FACTORY, "B", "K", memory=mem)
        assert mem.lookup(changed, "B", "K") is None


def test_table_holds_ten_routes_and_three_candidates(tmp_path):
    with RouteMemory(tmp_path / "m", clock=Clock()) as mem:
        for a, b in TRIPS[:15]:
            mem.record(FACTORY, plan_route(FACTORY, a, b))
        rows = mem.table("factory")
    table = [r for r in rows if r["in_table"]]
    candidates = [r for r in rows if not r["in_table"]]
    assert len(table) == TABLE_SIZE and len(candidates) == CANDIDATES
    assert {(r["start"], r["goal"]) for r in table} == set(TRIPS[:10])
    assert {(r["start"], r["goal"]) for r in candidates} == set(TRIPS[12:15])  # the most recent of equal counts


def test_a_candidate_used_more_takes_a_table_place_at_the_week_roll_over(tmp_path):
    clock = Clock()
    with RouteMemory(tmp_path / "m", clock=clock) as mem:
        for a, b in TRIPS[:10]:
            mem.record(FACTORY, plan_route(FACTORY, a, b))
        for a, b in TRIPS[:9]:  # all but TRIPS[9] used twice
            mem.record(FACTORY, plan_route(FACTORY, a, b))
        busy = plan_route(FACTORY, *TRIPS[10])
        for _ in range(5):
            mem.record(FACTORY, busy)
        assert mem.lookup(FACTORY, *TRIPS[10]) is None  # a candidate is not looked up yet
        clock.next_week()
        assert mem.lookup(FACTORY, *TRIPS[10]).nodes == busy.nodes
        rows = {(r["start"], r["goal"]): r for r in mem.table("factory")}
    assert TRIPS[9] not in rows  # the least used table route made room
    assert rows[TRIPS[10]]["weekly_uses"] == 5 and rows[TRIPS[10]]["in_table"]
    assert rows[TRIPS[0]]["weekly_uses"] == 2 and rows[TRIPS[0]]["week_uses"] == 0
    assert sum(r["in_table"] for r in rows.values()) == TABLE_SIZE


def test_unused_table_routes_keep_their_place_until_beaten(tmp_path):
    clock = Clock()
    with RouteMemory(tmp_path / "m", clock=clock) as mem:
        mem.record(FACTORY, plan_route(FACTORY, "B", "K"))
        clock.next_week()
        clock.next_week()
        assert mem.lookup(FACTORY, "B", "K") is not None


def _hammer(path, trip, n):
    m = load_map("factory")
    route = plan_route(m, *trip)
    with RouteMemory(path) as mem:
        for _ in range(n):
            mem.record(m, route)
            mem.lookup(m, *trip)


def test_two_processes_sharing_the_file_lose_no_update(tmp_path):
    path = tmp_path / "shared.sqlite3"
    RouteMemory(path).close()
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_hammer, args=(path, trip, 60)) for trip in (("B", "K"), ("B", "K"), ("C", "E"))]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    with RouteMemory(path) as mem:
        uses = {(r["start"], r["goal"]): r["total_uses"] for r in mem.table("factory")}
    assert uses == {("B", "K"): 120, ("C", "E"): 60}


def test_a_file_that_is_not_sqlite_is_refused_and_untouched(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_bytes(b"my shopping list\n" * 100)
    with pytest.raises(RouteMemoryError, match="not a topotrack route memory") as err:
        RouteMemory(f)
    assert str(f) in str(err.value) and "--memory" in str(err.value)
    assert f.read_bytes() == b"my shopping list\n" * 100


def test_another_programs_database_is_refused_and_untouched(tmp_path):
    f = tmp_path / "other.db"
    con = sqlite3.connect(f)
    con.execute("CREATE TABLE photos (id INTEGER)")
    con.commit()
    con.close()
    before = f.read_bytes()
    with pytest.raises(RouteMemoryError, match="another program's SQLite database"):
        RouteMemory(f)
    assert f.read_bytes() == before


def test_a_damaged_memory_is_refused(tmp_path):
    f = tmp_path / "m.sqlite3"
    with RouteMemory(f) as mem:
        for a, b in TRIPS[:12]:
            mem.record(FACTORY, plan_route(FACTORY, a, b))
    data = bytearray(f.read_bytes())
    data[200:4000] = b"\xff" * 3800
    f.write_bytes(bytes(data))
    with pytest.raises(RouteMemoryError, match=str(f.name)):
        RouteMemory(f)
    assert f.read_bytes() == bytes(data)


def test_a_newer_schema_is_refused(tmp_path):
    f = tmp_path / "m.sqlite3"
    RouteMemory(f).close()
    con = sqlite3.connect(f)
    con.execute("PRAGMA user_version = 7")
    con.close()
    with pytest.raises(RouteMemoryError, match="schema version 7"):
        RouteMemory(f)


def test_default_path_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("TOPOTRACK_MEMORY", str(tmp_path / "x" / "mem.sqlite3"))
    with RouteMemory() as mem:
        assert mem.path == tmp_path / "x" / "mem.sqlite3"
    assert mem.path.exists()


def _sqlite(path, *statements):
    conn = sqlite3.connect(path)
    for st in statements:
        conn.execute(st)
    conn.commit()
    conn.close()


@pytest.mark.parametrize("statements", [("CREATE VIEW v AS SELECT 1",), ("PRAGMA user_version = 7",)])
def test_another_programs_nearly_empty_database_is_not_adopted(tmp_path, statements):
    f = tmp_path / "other.sqlite3"
    _sqlite(f, *statements)
    before = f.read_bytes()
    with pytest.raises(RouteMemoryError, match="another program's SQLite database"):
        RouteMemory(f)
    assert f.read_bytes() == before


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("DELETE FROM meta", "no 'week' entry in meta"),
        ("ALTER TABLE routes DROP COLUMN last_used", "routes columns missing: last_used"),
    ],
)
def test_a_route_memory_missing_its_parts_is_called_damaged(tmp_path, damage, message):
    f = tmp_path / "m.sqlite3"
    RouteMemory(f).close()
    _sqlite(f, damage)
    with pytest.raises(RouteMemoryError, match=message):
        RouteMemory(f)


def test_a_locked_route_memory_says_so(tmp_path, monkeypatch):
    from topotrack.planning import memory as mem

    f = tmp_path / "m.sqlite3"
    RouteMemory(f).close()
    holder = sqlite3.connect(f, isolation_level=None)
    holder.execute("BEGIN EXCLUSIVE")
    monkeypatch.setattr(mem, "LOCK_TIMEOUT_S", 0.2)
    try:
        with pytest.raises(RouteMemoryError, match="is locked by another process"):
            RouteMemory(f)
    finally:
        holder.execute("ROLLBACK")
        holder.close()
