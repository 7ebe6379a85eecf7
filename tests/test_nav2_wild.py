"""Nav2 route graphs as they exist: what Nav2 loads, topotrack loads, with one warning per item it had to
interpret — and routes planned on them agree with the file's own costs."""

import json
import math
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topotrack.errors import MapWarning
from topotrack.maps import load_map
from topotrack.maps.geojson import map_to_geojson
from topotrack.maps.io import check_map_file
from topotrack.planning.routes import plan_route


def node(i, x, y):
    return {
        "type": "Feature",
        "properties": {"id": i, "frame": "map"},
        "geometry": {"type": "Point", "coordinates": [x, y]},
    }


def edge(i, a, b, coords=None, gtype="MultiLineString", cost=None):
    p = {"id": i, "startid": a, "endid": b} | ({"cost": cost} if cost is not None else {})
    return {
        "type": "Feature",
        "properties": p,
        "geometry": {"type": gtype, "coordinates": [] if coords is None else coords},
    }


NODES = [node(0, 0, 0), node(1, 2, 0), node(2, 2, 2)]
CASES = {
    "duplicate ids": (
        NODES + [edge(3, 0, 1), edge(3, 1, 2), edge(5, 2, 1), edge(5, 1, 0)],
        ["edge feature id 3: the id is used again by another edge; this one is named '3_2'"],
    ),
    "nested LineString": (
        NODES + [edge(3, 0, 1, [[[0, 0], [1, 0.1], [2, 0]]], "LineString"), edge(4, 1, 2)],
        ["edge feature id 3: LineString coordinates nested like a MultiLineString; read as one line"],
    ),
    "self-loop": (
        NODES + [edge(3, 0, 1), edge(4, 1, 1, [[2, 0], [3, 1], [2, 0]], "LineString"), edge(5, 1, 2)],
        ["edge feature id 4: an out-and-back self-loop at node '1'; dropped"],
    ),
    "stale geometry": (
        NODES + [edge(3, 0, 1, [[0, 0], [1, 0], [2, 2.0]], "LineString"), edge(4, 1, 2)],
        ["edge feature id 3: geometry ends 2 m from node '1'; the track is the straight line between its nodes"],
    ),
    "drawn end to start": (
        NODES + [edge(3, 0, 1, [[2, 0], [1, 0.2], [0, 0]], "LineString"), edge(4, 1, 2)],
        ["edge feature id 3: geometry drawn from node '1' to node '0'; reversed"],
    ),
    "parallel edges": (
        NODES + [edge(3, 0, 1), edge(4, 0, 1, [[0, 0], [1, 0.5], [2, 0]], "LineString"), edge(5, 1, 2)],
        [],
    ),
    "isolated node": (NODES + [node(7, 5, 5), edge(3, 0, 1), edge(4, 1, 2)], ["node '7': no edge reaches this node"]),
}


def _write(tmp_path, name, feats):
    p = tmp_path / (name.replace(" ", "_") + ".geojson")
    p.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return p


@pytest.mark.parametrize("case", list(CASES))
def test_a_wild_nav2_graph_loads_with_one_warning_per_interpreted_item(tmp_path, case):
    feats, expected = CASES[case]
    path = _write(tmp_path, case, feats)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = load_map(path)
    said = [str(w.message) for w in caught if issubclass(w.category, MapWarning)]
    assert len(said) == len(expected), said
    for line, want in zip(said, expected):
        assert line.startswith(f"warning: {path}: ") and want in line, (line, want)
    problems = check_map_file(path)  # `map validate` says the same, and finds no error
    assert [p.severity for p in problems] == ["warning"] * len(expected)
    assert {p.item for p in problems} <= {w.split(": ")[2] for w in said}
    assert m.nodes and m.edges


def test_geometry_is_interpreted_as_nav2_does():
    feats = NODES + [
        edge(3, 0, 1, [[2, 0], [1, 0.2], [0, 0]], "LineString"),
        edge(4, 1, 2, [[2, 0], [9, 9], [7, 7]], "LineString"),
    ]
    data = {"type": "FeatureCollection", "features": feats}
    from topotrack.maps.geojson import geojson_to_dict

    notes = []
    d = geojson_to_dict(data, "f", notes)
    by_id = {e["id"]: e for e in d["edges"]}
    assert by_id["3"]["points"] == [[0, 0], [1, 0.2], [2, 0]]  # reversed
    assert by_id["4"]["points"] == [[2, 0], [2, 2]]  # stale: the straight line
    assert len(notes) == 2


@pytest.mark.parametrize("case", list(CASES))
def test_routes_on_a_wild_graph_agree_with_its_exported_costs(tmp_path, case):
    feats, _ = CASES[case]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        m = load_map(_write(tmp_path, case, feats))
    # Nav2's meaning of the exported graph: cost, or the length where 0 or absent, per directed feature
    out = map_to_geojson(m)
    names = {
        f["properties"]["id"]: f["properties"].get("metadata", {}).get("name", str(f["properties"]["id"]))
        for f in out["features"]
        if f["geometry"]["type"] == "Point"
    }
    arcs = {}
    for f in out["features"]:
        p = f["properties"]
        if f["geometry"]["type"] == "Point":
            continue
        a, b = names[p["startid"]], names[p["endid"]]
        arcs[(a, b)] = min(arcs.get((a, b), math.inf), p["cost"])
    nodes = [n.name for n in m.nodes]
    dist = {(a, b): (0.0 if a == b else arcs.get((a, b), math.inf)) for a in nodes for b in nodes}
    for k in nodes:  # Floyd–Warshall on the exported costs: an independent shortest path
        for a in nodes:
            for b in nodes:
                dist[a, b] = min(dist[a, b], dist[a, k] + dist[k, b])
    for a in nodes:
        for b in nodes:
            if a != b and math.isfinite(dist[a, b]):
                assert plan_route(m, a, b).cost == pytest.approx(dist[a, b], rel=1e-9)


KINDS = ("empty", "straight", "reversed", "stale", "nested", "self-loop", "same-id")


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 4), st.integers(0, 4), st.sampled_from(KINDS), st.floats(0, 50)),
        min_size=1,
        max_size=12,
    )
)
def test_any_mix_of_wild_edges_loads_or_is_refused_cleanly(tmp_path_factory, spec):
    """Whatever mix of Nav2's quirks a file has, it loads with warnings or is refused with a MapError."""
    from topotrack.errors import MapError

    nodes = [node(i, float(i % 3), float(i // 3)) for i in range(5)]
    feats, fid = list(nodes), 10
    for a, b, kind, cost in spec:
        pa, pb = nodes[a]["geometry"]["coordinates"], nodes[b]["geometry"]["coordinates"]
        if kind == "self-loop":
            b, pb = a, pa
        coords = {
            "empty": None,
            "straight": [pa, pb],
            "reversed": [pb, pa],
            "stale": [pa, [pb[0] + 3, pb[1]]],
            "nested": [[pa, pb]],
            "self-loop": [pa, [pa[0] + 1, pa[1] + 1], pa],
            "same-id": [pa, pb],
        }[kind]
        feats.append(edge(fid - (kind == "same-id"), a, b, coords, "LineString" if coords else "MultiLineString", cost))
        fid += 1
    path = tmp_path_factory.mktemp("wild") / "g.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        try:
            m = load_map(path)
        except MapError:
            return
    for e in m.edges:  # what loaded is a map whose tracks start and end on their nodes
        pts = e.points
        assert math.dist(pts[0], m.node(e.start).xy) < 1e-3 and math.dist(pts[-1], m.node(e.end).xy) < 1e-3


def _exported(tmp_path, edit):
    from topotrack.maps.geojson import dumps_geojson

    data = json.loads(dumps_geojson(load_map("factory")))
    edit([f for f in data["features"] if f["geometry"]["type"] != "Point"], data)
    path = tmp_path / "edited.geojson"
    path.write_text(json.dumps(data))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = load_map(path)
    return m, [str(w.message) for w in caught if issubclass(w.category, MapWarning)]


def test_an_edited_cost_wins_over_our_metadata_and_says_so(tmp_path):
    def edit(edges, _):
        edges[0]["properties"]["cost"] = 99.0

    m, said = _exported(tmp_path, edit)
    assert m.edge("T1").forward_weight == 99.0
    assert len(said) == 1 and "edge T1: forward cost 99.0 differs from the metadata's forward_weight" in said[0]


def test_an_edited_backward_geometry_and_a_repeated_feature_are_reported(tmp_path):
    def edit(edges, data):
        back = next(
            f
            for f in edges
            if f["properties"]["metadata"]["direction"] == "backward" and len(f["geometry"]["coordinates"]) > 2
        )
        back["geometry"]["coordinates"][1][1] += 0.05
        data["features"].append(
            json.loads(json.dumps(edges[0])) | {"properties": edges[0]["properties"] | {"id": 9999}}
        )

    m, said = _exported(tmp_path, edit)
    assert any(
        "the backward feature's geometry is not the forward one reversed; the forward geometry is the track" in s
        for s in said
    )
    assert any("2 forward features (ids " in s and "9999); the first" in s for s in said)
    assert len(m.edges) == len(load_map("factory").edges)


def test_an_unedited_export_loads_without_a_word():
    from topotrack.maps.geojson import dumps_geojson

    for name in ("factory", "office", "piping"):
        notes = []
        from topotrack.maps.geojson import geojson_to_dict

        geojson_to_dict(json.loads(dumps_geojson(load_map(name))), name, notes)
        assert notes == []


NAV2_DATA = __import__("pathlib").Path(__file__).resolve().parents[2] / "shared" / "data" / "nav2"


@pytest.mark.skipif(not NAV2_DATA.is_dir(), reason=f"the Nav2 graphs are not here ({NAV2_DATA})")
@pytest.mark.parametrize("name", ["nav2_bringup__depot_graph.geojson", "nav2_route__aws_graph.geojson"])
@pytest.mark.parametrize(("command", "nodes"), [("plan", "nodes"), ("run", "route")])
def test_plan_and_run_json_name_the_directed_feature_driven(name, command, nodes, tmp_path):
    """`plan`/`run --json` give each edge its Nav2 feature id: the file's feature that runs the way the route
    drives."""

    from _cli import run_cli

    path = NAV2_DATA / name
    doc = json.loads(path.read_text())
    feats = {f["properties"]["id"]: f["properties"] for f in doc["features"] if f["geometry"]["type"] != "Point"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        m = load_map(path)
    names = [n.name for n in m.nodes]
    nav2_node = {n.name: int(n.extra.get("nav2_id", n.name)) for n in m.nodes}
    p = run_cli(command, str(path), names[0], names[-1], "--json", "--no-memory", cwd=tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr
    route = json.loads(p.stdout)
    assert route["edges"] and len(route["edges"]) == len(route[nodes]) - 1
    for a, b, e in zip(route[nodes], route[nodes][1:], route["edges"]):
        f = feats[e["nav2_id"]]
        assert (f["startid"], f["endid"]) == (nav2_node[a], nav2_node[b]), e
