"""Fleets: jobs files, the traffic rules, scripted head-on meetings and cycles of waits, contacts, the command."""

import json

import numpy as np
import pytest

from topotrack.errors import FleetError
from topotrack.fleet.contacts import contacts
from topotrack.fleet.jobs import Job, generate_jobs, load_jobs
from topotrack.fleet.options import FleetOptions
from topotrack.fleet.runner import run_fleet
from topotrack.fleet.traffic import Traffic, junction_zones, stretch_of
from topotrack.maps import load_map
from topotrack.maps.io import build_map
from topotrack.planning.routes import RouteEdge

from _cli import run_cli

#: the keys of ``topotrack fleet --json`` the issue spells out
FLEET_KEYS = {
    "map",
    "robots",
    "hours",
    "traffic",
    "nu",
    "seed",
    "jobs_released",
    "jobs_done",
    "jobs_per_hour",
    "collisions",
    "deadlocks_detected",
    "deadlocks_resolved",
    "deadlocks_unresolved",
    "wait_s_mean",
    "wait_s_p95",
    "wait_s_max",
    "distance_m",
    "per_robot",
    "wall_s",
}
ROBOT_KEYS = {"robot", "jobs_done", "distance_m", "wait_s", "outcome"}


def _corridor():
    """A single line A — B — C with a stub B — D: two robots meeting on the line can only pass if
    one steps into the stub."""
    return build_map(
        "corridor",
        [("A", 0.0, 0.0), ("B", 2.0, 0.0), ("C", 4.0, 0.0), ("D", 2.0, 1.2)],
        [
            ("T1", "A", "B", 2.0, 2.0, [(0, 0), (2, 0)]),
            ("T2", "B", "C", 2.0, 2.0, [(2, 0), (4, 0)]),
            ("T3", "B", "D", 1.2, 1.2, [(2, 0), (2, 1.2)]),
        ],
    )


def _ring():
    """A ring A → B → C → A (preferred one way) with stubs A — D and B — E."""
    return build_map(
        "ring",
        [("A", 0.0, 0.0), ("B", 2.0, 0.0), ("C", 1.0, 1.8), ("D", -1.2, 0.0), ("E", 3.2, 0.0)],
        [
            ("T1", "A", "B", 2.0, 6.0, [(0, 0), (2, 0)]),
            ("T2", "B", "C", 2.0, 6.0, [(2, 0), (1, 1.8)]),
            ("T3", "C", "A", 2.0, 6.0, [(1, 1.8), (0, 0)]),
            ("T4", "A", "D", 1.2, 1.2, [(0, 0), (-1.2, 0)]),
            ("T5", "B", "E", 1.2, 1.2, [(2, 0), (3.2, 0)]),
        ],
    )


def _run(m, traffic, homes, jobs, hours=0.05, **kw):
    o = FleetOptions(robots=len(homes), hours=hours, seed=7, traffic=traffic, homes=tuple(homes), faults="none", **kw)
    return run_fleet(m, o, jobs)


# -- jobs -------------------------------------------------------------------------------------------


def test_jobs_from_toml_and_csv(tmp_path):
    m = load_map("factory")
    (tmp_path / "j.toml").write_text(
        '[[jobs]]\npickup = "A"\ndrop = "H"\nrelease_s = 30\n\n[[jobs]]\npickup = "K"\ndrop = "C"\nid = "second"\n'
    )
    (tmp_path / "j.csv").write_text("pickup,drop,release_s,id\nA,H,30,\nK,C,,second\n")
    for name in ("j.toml", "j.csv"):
        jobs = load_jobs(tmp_path / name, m)
        assert jobs == [Job("second", "K", "C", 0.0), Job("J1", "A", "H", 30.0)]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ('[[jobs]]\npickup = "A"\ndrop = "Q"\n', ["j.toml", "job 1", "drop", "'Q'"]),
        ('[[jobs]]\npickup = "A"\n', ["job 1", "missing 'drop'"]),
        ('[[jobs]]\npickup = "A"\ndrop = "A"\n', ["same node"]),
        ('[[jobs]]\npickup = "A"\ndrop = "B"\nrelease_s = -1\n', ["release_s", "-1"]),
        ('[[jobs]]\npickup = "A"\ndrop = "B"\nrelease_s = true\n', ["release_s", "True"]),
        ('[[jobs]]\npickup = "A"\ndrop = "B"\nspeed = 2\n', ["unknown key", "speed"]),
        ('[[jobs]]\npickup = "A"\ndrop = "B"\nid = "x"\n[[jobs]]\npickup = "B"\ndrop = "A"\nid = "x"\n', ["two jobs"]),
        ("jobs = 3\n", ["array of [[jobs]]"]),
        ("[[jobs]\n", ["not valid TOML"]),
    ],
)
def test_bad_jobs_files_name_file_job_and_value(tmp_path, text, words):
    p = tmp_path / "j.toml"
    p.write_text(text)
    with pytest.raises(FleetError) as err:
        load_jobs(p, load_map("factory"))
    for w in words:
        assert w in str(err.value)


def test_generated_jobs_are_seeded_and_stay_on_the_nodes_asked():
    m = load_map("factory")
    a, b = (
        generate_jobs(m, 120.0, 2.0, seed=4, nodes=["A", "H", "K"]),
        generate_jobs(m, 120.0, 2.0, seed=4, nodes=["A", "H", "K"]),
    )
    assert a == b and 180 < len(a) < 300
    assert {j.pickup for j in a} | {j.drop for j in a} == {"A", "H", "K"}
    assert all(x.release_s <= y.release_s for x, y in zip(a, a[1:]))
    with pytest.raises(FleetError, match="not a node"):
        generate_jobs(m, 10.0, 1.0, seed=1, nodes=["A", "nowhere"])


# -- the traffic rules ------------------------------------------------------------------------------


def test_reservations_grant_as_far_as_free_but_never_stop_on_a_junction():
    m = load_map("factory")
    t = Traffic(m, "reservations", junction_zones(m, 0.18))
    t.occupy(0, "C")
    t.occupy(1, "G")
    edges = [RouteEdge("T3"), RouteEdge("T9"), RouteEdge("T10")]
    # C → M → G → H: G is held, and the robot may not stop on the hub M: it waits for G's holder
    assert t.request(0, edges, ["M", "G", "H"]) == 0
    assert t.waits == {0: "G"} and t.blocker(0) == 1
    t.release_all(1)
    assert t.request(0, edges, ["M", "G", "H"]) == 3 and t.holds(0) == ["C", "M", "G", "H"] and t.waits == {}
    # driving on: C is freed once the robot is out of its zone, M likewise, the last node stays held
    st = stretch_of(["C", "M", "G", "H"], ["T3", "T9", "T10"], [0.0, 6.1, 12.2, 15.6])
    assert t.driven(0, st, 0.1, [6.1, 6.1, 3.4]) == []
    assert t.driven(0, st, 6.1 + t.zones["M"] + 0.01, [6.1, 6.1, 3.4]) == ["C", "M"]
    assert t.driven(0, st, 15.6, [6.1, 6.1, 3.4]) == ["G"] and t.holds(0) == ["H"]


def test_node_locks_take_one_node_ahead_and_free_the_last_halfway():
    m = load_map("factory")
    t = Traffic(m, "node-locks")
    t.occupy(0, "C")
    assert t.request(0, [RouteEdge("T3"), RouteEdge("T9")], ["M", "G"]) == 1  # M only, even though G is free
    st = stretch_of(["C", "M"], ["T3"], [0.0, 6.1])
    assert t.driven(0, st, 3.0, [6.1]) == [] and t.driven(0, st, 3.1, [6.1]) == ["C"]


def test_three_waits_in_a_ring_are_one_cycle():
    t = Traffic(load_map("factory"), "reservations")
    for r, n in enumerate("ABC"):
        t.occupy(r, n)
    for r, (n, e) in enumerate([("B", "T1"), ("C", "T2"), ("A", "T1")]):
        assert t.request(r, [RouteEdge(e)], [n]) == 0
    assert t.wait_cycles() == [(0, 1, 2)]
    t.occupy(3, "D")
    assert t.wait_cycles() == [(0, 1, 2)]  # a robot that does not wait is in no cycle


def test_junction_zones_grow_where_lines_meet_at_narrow_angles():
    z = junction_zones(load_map("factory"), 0.18)
    assert min(z.values()) >= 0.18 and z["M"] > 2 * z["A"]


def test_contacts_count_each_meeting_once():
    still = np.array([[0.0, 0.0, 0.0]])
    passing = np.array([[0.0, -1.0, 0.0], [10.0, 1.0, 0.0], [20.0, -1.0, 0.0]])  # through and back
    far = np.array([[0.0, 0.0, 5.0]])
    c = contacts([still, passing, far], [0.08, 0.08, 0.08], 20.0)
    assert [(x.a, x.b) for x in c] == [(0, 1), (0, 1)]
    assert c[0].t_s == pytest.approx(5 - 0.16 * 5 + 0.05, abs=0.06)


# -- scripted fleets --------------------------------------------------------------------------------


def test_head_on_on_one_line_collides_without_control_and_is_resolved_with_reservations():
    m = _corridor()
    jobs = [Job("east", "A", "C"), Job("west", "C", "A")]
    # alone, they meet on the line: the bump switches stop both, they wait, back off, come again...
    alone = _run(m, "none", ["A", "C"], jobs)
    assert len(alone.collisions) >= 1 and alone.jobs_done == 0
    assert all(r.bumps >= 1 and r.replans >= 1 for r in alone.per_robot)
    states = set(np.unique(alone.states).tolist())
    assert {1, 5} <= states  # driving and stopped by a bump ("bumped")
    ours = _run(m, "reservations", ["A", "C"], jobs)
    d = ours.to_dict()
    assert d["collisions"] == 0 and d["jobs_done"] == 2
    assert d["deadlocks_detected"] >= 1 and d["deadlocks_resolved"] == d["deadlocks_detected"]
    assert d["deadlocks_unresolved"] == 0 and sum(r["replans"] for r in d["per_robot"]) >= 1
    locks = _run(m, "node-locks", ["A", "C"], jobs, hours=0.1).to_dict()  # topological_simpy's rule jams
    assert locks["collisions"] == 0 and locks["jobs_done"] == 0 and locks["deadlocks_unresolved"] == 1


def test_a_robot_stopped_by_another_waits_and_goes_on_when_the_line_clears():
    m = _corridor()
    # robot 1 stands on B until its job takes it into the stub at 20 s; robot 0 drives A → C through B
    jobs = [Job("through", "A", "C"), Job("aside", "B", "D", release_s=20.0)]
    r = _run(m, "none", ["A", "B"], jobs, hours=35 / 3600)  # both jobs done, robot 1 not yet home again
    first = r.per_robot[0]
    assert r.jobs_done == 2 and first.bumps == 1 and first.replans == 0  # waited, did not back off
    assert [(c.a, c.b) for c in r.collisions] == [(0, 1)] and 8.0 < r.collisions[0].t_s < 10.0
    k = np.flatnonzero(r.states[:, 0] == 5)  # "bumped": standing on T1 before B until robot 1 has gone
    assert len(k) and k[0] * 0.25 < 10.0 and 20.0 <= (k[-1] + 1) * 0.25 < 25.0


def test_a_cycle_of_three_waits_is_detected_and_resolved():
    m = _ring()
    jobs = [Job("j0", "A", "B"), Job("j1", "B", "C"), Job("j2", "C", "A")]
    d = _run(m, "reservations", ["A", "B", "C"], jobs).to_dict()
    assert d["deadlocks_detected"] >= 1 and d["deadlocks_unresolved"] == 0
    assert d["jobs_done"] == 3 and d["collisions"] == 0
    assert {r["outcome"] for r in d["per_robot"]} == {"ok"}


def test_a_shift_is_seeded_and_keeps_its_json_contract():
    m = load_map("factory")
    o = FleetOptions(robots=3, hours=0.1, seed=11)
    jobs = generate_jobs(m, 180.0, 0.1, seed=11)
    a, b = run_fleet(m, o, jobs).to_dict(), run_fleet(m, o, jobs).to_dict()
    assert FLEET_KEYS <= set(a) and all(ROBOT_KEYS <= set(r) for r in a["per_robot"])
    for d in (a, b):
        for k in ("wall_s", "kernel_s", "setup_s", "contacts_s", "traffic_share"):  # times
            d.pop(k)
    assert a == b
    assert a["collisions"] == 0 and a["jobs_done"] > 0 and a["nu"] == "on" and a["traffic"] == "reservations"


def test_fleet_options_name_what_is_wrong():
    with pytest.raises(FleetError, match="traffic must be one of"):
        FleetOptions(traffic="polite")
    with pytest.raises(FleetError, match="faulty robot"):
        FleetOptions(robots=2, faulty_robot=2)
    with pytest.raises(FleetError, match="share a home"):
        run_fleet(load_map("factory"), FleetOptions(robots=2, homes=("A", "A")), [])


# -- the command ------------------------------------------------------------------------------------


def test_fleet_command_prints_one_object_and_draws(tmp_path):
    png = tmp_path / "f.png"
    p = run_cli(
        "fleet", "factory", "--robots", "2", "--hours", "0.05", "--seed", "3", "--json", "--png", str(png), timeout=300
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert FLEET_KEYS <= set(d) and d["robots"] == 2 and len(d["per_robot"]) == 2
    assert png.stat().st_size > 10_000


def test_fleet_mcap_holds_every_robot_the_reservations_and_the_events(tmp_path):
    pytest.importorskip("foxglove", reason="the mcap extra (foxglove-sdk) is part of the test extra")
    from mcap.reader import make_reader

    from topotrack.export.fleet_mcap import write_fleet_mcap

    m = _corridor()
    r = _run(m, "reservations", ["A", "C"], [Job("east", "A", "C"), Job("west", "C", "A")])
    path = write_fleet_mcap(tmp_path / "f.mcap", m, r, 0.08, every_s=0.5)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        start = int(next(md.metadata for md in reader.iter_metadata())["start_time_ns"])
        assert start > 1.7e18 and summary.statistics.message_start_time == start  # a real epoch: when it was made
        counts = {c.topic: summary.statistics.channel_message_counts[i] for i, c in summary.channels.items()}
        logs = [
            json.loads(msg.data) if ch.message_encoding == "json" else None
            for _, ch, msg in reader.iter_messages(topics=["/robot_0/state"])
        ]
    n = int(r.options.hours * 3600 / 0.5) + 1
    assert counts["/robot_0/tf"] == counts["/robot_1/tf"] == counts["/robots"] == n
    assert counts["/reservations"] == len(r.holds) and counts["/events"] == len(r.events) >= 2
    assert {"robot": 0, "state": "waiting"} in logs and {"robot": 0, "state": "driving"} in logs


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--traffic", "polite"], ["traffic must be one of"]),
        (["--nu", "maybe"], ["--nu must be on or off"]),
        (["--homes", "A,Q"], ["home 'Q'"]),
        (["--jobs", "missing.toml"], ["missing.toml", "cannot read"]),
        (["--job-nodes", "A,Q"], ["'Q'"]),
    ],
)
def test_fleet_command_refuses_bad_input_in_one_line(tmp_path, args, words):
    p = run_cli("fleet", "factory", "--robots", "2", "--hours", "0.01", *args, timeout=300, cwd=tmp_path)
    assert p.returncode == 1 and "Traceback" not in p.stderr and p.stdout == ""
    for w in words:
        assert w in p.stderr
