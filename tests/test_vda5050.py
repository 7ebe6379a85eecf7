"""VDA 5050: our declared messages accept and refuse exactly what the official JSON schemas of 2.0.0, 2.1.0 and
3.0 (the repository's main)
do (``../shared/data/interop/vda5050``, skipped where absent) on generated and hand-made messages; the
protocol's rules on constructed orders; ``topotrack vda5050 order|lint`` as a user runs them."""

import copy
import json
from pathlib import Path

import pytest
from _docs import spots as doc_spots
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from topotrack.maps import load_map
from topotrack.planning.routes import plan_route
from topotrack.vda5050 import lint, message_spec, route_order
from topotrack.vda5050.model import check
from topotrack.vda5050.orders import PROTOCOL_VERSIONS
from topotrack.vda5050.rules import protocol_problems

from _cli import run_cli

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "interop" / "vda5050"
#: release → the folder of its official schemas
RELEASES = {"2.0": "2.0.0", "2.1": "2.1.0", "3.0": "main"}
TS = "2026-12-24T10:00:00.000Z"


def _schema(topic: str, release: str):
    jsonschema = pytest.importorskip("jsonschema")
    folder = DATA / RELEASES[release]
    if not folder.is_dir():
        pytest.skip(f"the VDA 5050 schemas are not here ({folder})")
    return jsonschema.Draft202012Validator(json.loads((folder / f"{topic}.schema").read_text()))


def _header(release):
    return {
        "headerId": 3,
        "timestamp": TS,
        "version": PROTOCOL_VERSIONS[release],
        "manufacturer": "topotrack",
        "serialNumber": "asuro-1",
    }


def _order(release, released=None):
    m = load_map("factory")
    o = route_order(m, plan_route(m, "B", "H"), version=release, timestamp=TS, released=released)
    o["nodes"][1]["actions"] = [
        {
            "actionId": "a1",
            "actionType": "pick",
            "blockingType": "HARD",
            "actionParameters": [{"key": "height", "value": 0.2}],
        }
    ]
    o["edges"][0]["trajectory"] = {
        "degree": 1,
        "knotVector": [0, 0, 1, 1],
        "controlPoints": [{"x": 0, "y": 0, "weight": 1}, {"x": 1, "y": 1, "weight": 1}],
    }
    return o


def _instant(release):
    key = "actionName" if release == "2.0" else "actionType"
    blocking = "NONE" if release == "3.0" else "HARD"  # 3.0's instant actions block nothing
    return _header(release) | {
        "actions": [
            {"actionId": "p1", key: "startPause", "blockingType": blocking},
            {
                "actionId": "c1",
                key: "cancelOrder",
                "blockingType": "NONE",
                "actionParameters": [{"key": "why", "value": "done"}],
            },
        ]
    }


def _state(release):
    pos = {"x": 1.0, "y": 2.0, "theta": 0.5, "mapId": "factory"}
    if release == "3.0":
        return _header(release) | {
            "orderId": "o1",
            "orderUpdateId": 0,
            "lastNodeId": "B",
            "lastNodeSequenceId": 0,
            "driving": True,
            "paused": False,
            "newBaseRequest": False,
            "distanceSinceLastNode": 0.4,
            "operatingMode": "AUTOMATIC",
            "nodeStates": [{"nodeId": "C", "sequenceId": 2, "released": True, "nodePosition": pos}],
            "edgeStates": [{"edgeId": "T2", "sequenceId": 1, "released": True}],
            "mobileRobotPosition": pos | {"localized": True, "localizationScore": 0.9},
            "velocity": {"vx": 0.2, "vy": 0.0, "omega": 0.1},
            "loads": [],
            "actionStates": [{"actionId": "a1", "actionStatus": "WAITING"}],
            "instantActionStates": [{"actionId": "p1", "actionType": "startPause", "actionStatus": "FINISHED"}],
            "powerSupply": {"stateOfCharge": 80.0, "charging": False, "batteryHealth": 90, "range": 300},
            "errors": [
                {
                    "errorType": "noRoute",
                    "errorLevel": "URGENT",
                    "errorReferences": [{"referenceKey": "nodeId", "referenceValue": "K"}],
                }
            ],
            "information": [],
            "safetyState": {"activeEmergencyStop": "NONE", "fieldViolation": False},
        }
    return _header(release) | {
        "orderId": "o1",
        "orderUpdateId": 0,
        "lastNodeId": "B",
        "lastNodeSequenceId": 0,
        "driving": True,
        "paused": False,
        "newBaseRequest": False,
        "distanceSinceLastNode": 0.4,
        "operatingMode": "AUTOMATIC",
        "nodeStates": [{"nodeId": "C", "sequenceId": 2, "released": True, "nodePosition": pos}],
        "edgeStates": [{"edgeId": "T2", "sequenceId": 1, "released": True}],
        "agvPosition": pos | {"positionInitialized": True, "localizationScore": 0.9},
        "velocity": {"vx": 0.2, "vy": 0.0, "omega": 0.1},
        "loads": [],
        "actionStates": [{"actionId": "a1", "actionStatus": "WAITING"}],
        "batteryState": {"batteryCharge": 80.0, "charging": False, "batteryHealth": 90, "reach": 300},
        "errors": [
            {
                "errorType": "noRoute",
                "errorLevel": "WARNING",
                "errorReferences": [{"referenceKey": "nodeId", "referenceValue": "K"}],
            }
        ],
        "information": [],
        "safetyState": {"eStop": "NONE", "fieldViolation": False},
    }


def _connection(release):
    return _header(release) | {"connectionState": "ONLINE"}


def _visualization(release):
    if release == "3.0":
        return _header(release) | {
            "referenceStateHeaderId": 2,
            "velocity": {"vx": 0.1},
            "mobileRobotPosition": {"x": 1.0, "y": 2.0, "theta": 0.0, "mapId": "m", "localized": True},
        }
    return _header(release) | {
        "agvPosition": {"x": 1.0, "y": 2.0, "theta": 0.0, "mapId": "m", "positionInitialized": True},
        "velocity": {"vx": 0.1},
    }


def _responses(release):
    return _header(release) | {
        "responses": [{"requestId": "r1", "grantType": "GRANTED", "leaseExpiry": "2026-12-24T10:05:00.000Z"}]
    }


MAKERS = {
    "order": _order,
    "instantActions": _instant,
    "state": _state,
    "connection": _connection,
    "visualization": _visualization,
    "responses": _responses,
}
#: every (topic, release) declared: responses is 3.0's only
PAIRS = [(t, r) for t in MAKERS for r in RELEASES if t != "responses" or r == "3.0"]


def _agree(topic, release, msg):
    ours = check(message_spec(topic, release), msg)
    theirs = list(_schema(topic, release).iter_errors(msg))
    assert bool(ours) == bool(theirs), (topic, release, ours, [e.message for e in theirs][:5])
    return ours


@pytest.mark.parametrize(("topic", "release"), PAIRS)
def test_hand_made_messages_pass_both(topic, release):
    assert _agree(topic, release, MAKERS[topic](release)) == []


@pytest.mark.parametrize("release", list(RELEASES))
def test_orders_made_from_every_route_pass_the_schema_and_the_rules(release):
    for name in ("factory", "office", "piping"):
        m = load_map(name)
        nodes = [n.name for n in m.nodes]
        for a, b in zip(nodes, reversed(nodes)):
            if a == b:
                continue
            o = route_order(m, plan_route(m, a, b), version=release, timestamp=TS, released=1)
            assert _agree("order", release, o) == []
            assert lint(o, m=m)[2] == []


#: values a mutation puts in a field: every JSON type, bounds' edges, enums' neighbours
VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 3),
    st.sampled_from([0.5, -0.5, 1.0, 3.2, -3.2, 101.0]),
    st.sampled_from(
        [
            "",
            "HARD",
            "hard",
            "ONLINE",
            "AUTOMATIC",
            "FATAL",
            "KINEMATICCENTER",
            "NONE",
            "SINGLE",
            "CONNECTION_BROKEN",
            "GRANTED",
            "URGENT",
            "KINEMATIC_CENTER",
        ]
    ),
    st.just([]),
    st.just({}),
    st.lists(st.integers(0, 2), max_size=2),
)


@settings(max_examples=450, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    pair=st.sampled_from(PAIRS),
    ops=st.lists(st.tuples(st.integers(0, 10**6), st.booleans(), VALUES), min_size=1, max_size=3),
)
def test_mutated_messages_are_refused_exactly_when_the_schema_refuses_them(pair, ops):
    topic, release = pair
    msg = copy.deepcopy(MAKERS[topic](release))
    for where, delete, value in ops:
        spots = doc_spots(msg)
        container, key = spots[where % len(spots)]
        if delete and isinstance(container, dict):
            del container[key]
        else:
            container[key] = value
    _agree(topic, release, msg)


def test_the_20_and_21_slips_are_kept_per_release():
    act = {"actionId": "a", "actionType": "startPause", "blockingType": "NONE"}
    msg = _header("2.0") | {"actions": [act]}
    # 2.0's schema requires actionName: refused by the shape, and the rules say why
    assert check(message_spec("instantActions", "2.0"), msg) == ["actions[0].actionName: required but missing"]
    assert any("actionName" in text for _, _, text in protocol_problems(msg, "instantActions", "2.0"))
    assert check(message_spec("instantActions", "2.1"), _header("2.1") | {"actions": [act]}) == []
    o = _order("2.0")
    o["nodes"][0]["nodePosition"]["allowedDeviationXy"] = -1
    assert check(message_spec("order", "2.0"), o)
    assert check(message_spec("order", "2.1"), o) == []  # 2.1 spells it allowedDeviationXY


def test_30_edges_join_their_neighbours_and_nodes_deviate_in_an_ellipse():
    m = load_map("factory")
    o = _order("3.0")
    assert "startNodeId" not in o["edges"][0] and lint(o, m=m)[2] == []
    assert _agree("order", "3.0", o) == []
    # a 2.1 edge without its end nodes breaks the path rule; 3.0's joins its neighbours
    bare = _order("2.1")
    del bare["edges"][0]["startNodeId"], bare["edges"][0]["endNodeId"]
    assert ("error", "edges[0]") in [(lvl, p) for lvl, p, _ in protocol_problems(bare, "order", "2.1")]
    o3 = copy.deepcopy(o)
    o3["edges"][0]["edgeId"] = "T9"  # not between B and C: found from the sequence
    assert ("map", "edges[0]") in {(f.rule, f.path) for f in lint(o3, m=m)[2]}
    o3 = copy.deepcopy(o)
    pos = o3["nodes"][1]["nodePosition"]
    pos["allowedDeviationXY"] = {"a": 0.3, "b": 0.05, "theta": 0.0}  # long along x, narrow along y
    pos["x"] += 0.2
    assert lint(o3, m=m)[2] == []
    pos["x"] -= 0.2
    pos["y"] += 0.1
    assert ("map", "nodes[1].nodePosition") in {(f.rule, f.path) for f in lint(o3, m=m)[2]}
    pos["allowedDeviationXY"]["theta"] = 1.5707963  # turned a quarter: now long along y
    assert lint(o3, m=m)[2] == []


def _problems(o):
    return [(lvl, path) for lvl, path, _ in protocol_problems(o, "order", "2.1")]


def test_protocol_rules_on_constructed_orders():
    good = _order("2.1", released=3)
    assert _problems(good) == []
    o = copy.deepcopy(good)
    o["edges"][1]["sequenceId"] = 9
    assert ("error", "edges[1].sequenceId") in _problems(o)
    o = copy.deepcopy(good)
    o["nodes"][0]["sequenceId"] = 1
    assert ("error", "nodes[0].sequenceId") in _problems(o)
    o = copy.deepcopy(good)
    o["edges"][0]["endNodeId"] = "Q"
    assert ("error", "edges[0]") in _problems(o)
    o = copy.deepcopy(good)
    o["edges"].pop()
    assert ("error", "edges") in _problems(o)
    o = copy.deepcopy(good)
    o["nodes"][4]["released"] = True  # a base node after the horizon began
    assert ("error", "nodes[4].released") in _problems(o)
    o = copy.deepcopy(good)
    o["edges"][2]["released"] = True  # the base ending on an edge
    assert ("error", "edges[2].released") in _problems(o)
    o = copy.deepcopy(good)
    o["nodes"][2]["actions"] = [dict(o["nodes"][1]["actions"][0])]
    assert ("error", "actions") in _problems(o)
    o = copy.deepcopy(good)
    o["timestamp"] = "24/12/2026"
    assert ("error", "timestamp") in _problems(o)


def test_an_order_is_checked_against_the_map():
    m = load_map("factory")
    o = _order("2.1")
    assert lint(o, m=m)[2] == []
    bad = copy.deepcopy(o)
    bad["nodes"][1]["nodePosition"]["x"] += 0.5
    bad["edges"][0]["edgeId"] = "T9"
    found = {(f.rule, f.path) for f in lint(bad, m=m)[2]}
    assert ("map", "nodes[1].nodePosition") in found and ("map", "edges[0]") in found
    from topotrack.maps import build_map
    from topotrack.vda5050.rules import map_problems

    one_way = build_map("w", [("A", 0, 0), ("B", 1, 0)], [("AB", "A", "B", 1.0, None, [(0, 0), (1, 0)])])
    rev = {"edgeId": "AB", "startNodeId": "B", "endNodeId": "A"}
    assert any("one-way" in text for _, _, text in map_problems({"nodes": [], "edges": [rev]}, one_way))


def test_cli_order_and_lint(tmp_path):
    p = run_cli(
        "vda5050",
        "order",
        "factory",
        "B",
        "K",
        "--via",
        "H",
        "--released",
        "4",
        "--vda-version",
        "2.0",
        "--json",
        cwd=tmp_path,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    order = json.loads(p.stdout)
    assert order["version"] == "2.0.0" and "H" in [n["nodeId"] for n in order["nodes"]]
    assert [n["released"] for n in order["nodes"]][:5] == [True] * 4 + [False]
    f = tmp_path / "order.json"
    f.write_text(p.stdout)
    p = run_cli("vda5050", "lint", str(f), "--map", "factory", "--json", cwd=tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["errors"] == 0 and doc["messages"][0]["topic"] == "order" and doc["messages"][0]["release"] == "2.0"
    order["edges"][0]["sequenceId"] = 4
    lines = tmp_path / "msgs.jsonl"
    lines.write_text(json.dumps(order) + "\n" + json.dumps(_connection("2.1")) + "\n")
    p = run_cli("vda5050", "lint", str(lines), cwd=tmp_path, timeout=120)
    assert p.returncode == 1 and "edges[0].sequenceId" in p.stdout and "2 message(s), 1 error(s)" in p.stderr
    p = run_cli("vda5050", "order", "factory", "B", "ZZ", cwd=tmp_path, timeout=120)
    assert p.returncode != 0 and p.stdout == "" and "Traceback" not in p.stderr
