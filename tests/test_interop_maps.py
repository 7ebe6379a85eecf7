"""Other tools' graph formats: Open-RMF buildings and nav graphs, L-CAS tmap2, VDMA LIF — the real files in
``../shared/data/interop`` (skipped where absent) counted independently of the readers, round trips of our
maps through each writer, and the errors and warnings a user sees."""

import json
import math
import warnings
from pathlib import Path

import pytest
import yaml

from topotrack.errors import MapFileError, MapValidationError, MapWarning
from topotrack.maps import build_map, check_map_file, dumps_lif, dumps_rmf, dumps_tmap2, load_map

from _cli import run_cli

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "interop"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"the interop files are not here ({DATA})")


def _quiet_load(path, **kw):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always", MapWarning)
        m = load_map(path, **kw)
    return m, [str(w.message) for w in got]


def _file_lanes(path: Path, level: str, graph: int):
    """The lanes of one level and graph and the vertices they use, read straight from the YAML."""
    lv = yaml.safe_load(path.read_text())["levels"][level]
    lanes = [lane for lane in lv["lanes"] if lane[2].get("graph_idx", [2, 0])[1] == graph]
    used = {i for lane in lanes for i in lane[:2]}
    two_way = sum(bool(lane[2].get("bidirectional", [4, False])[1]) for lane in lanes)
    return lanes, used, two_way


@needs_data
@pytest.mark.parametrize(
    "name", ["office", "battle_royale", "triple_H", "campus", "airport_terminal", "clinic", "hotel"]
)
def test_every_rmf_building_level_and_graph_loads_with_the_files_counts(name):
    path = DATA / "rmf" / f"{name}.building.yaml"
    doc = yaml.safe_load(path.read_text())
    checked = 0
    for level, lv in doc["levels"].items():
        graphs = sorted({lane[2].get("graph_idx", [2, 0])[1] for lane in lv.get("lanes") or []})
        for g in graphs:
            lanes, used, two_way = _file_lanes(path, level, g)
            m, notes = _quiet_load(path, level=level, graph=g)
            assert len(m.nodes) == len(used) - _coincident(lv, lanes), (level, g)
            assert len(m.edges) == len(lanes) - _coincident(lv, lanes), (level, g)
            assert sum(e.backward_weight is not None for e in m.edges) <= two_way
            # a two-way lane weighs its length both ways; a one-way lane cannot be driven back
            for e in m.edges:
                assert e.forward_weight > 0 and (e.backward_weight is None or e.backward_weight == e.forward_weight)
            assert all(n.startswith("warning: ") for n in notes)
            checked += 1
    assert checked


def _coincident(lv, lanes) -> int:
    """Lanes whose two vertices lie on one point (merged by the reader)."""
    v = lv["vertices"]
    return sum(math.dist(v[a][:2], v[b][:2]) == 0 for a, b, *_ in lanes)


@needs_data
def test_rmf_pixels_are_scaled_by_the_measurements_and_y_flipped():
    path = DATA / "rmf" / "office.building.yaml"
    lv = yaml.safe_load(path.read_text())["levels"]["L1"]
    scale = sum(
        p[2]["distance"][1] / math.dist(lv["vertices"][p[0]][:2], lv["vertices"][p[1]][:2]) for p in lv["measurements"]
    ) / len(lv["measurements"])
    m, notes = _quiet_load(path)
    named = {v[3]: v for v in lv["vertices"] if v[3]}
    node = next(n for n in m.nodes if n.name in named)
    px = named[node.name]
    assert node.x == pytest.approx(px[0] * scale) and node.y == pytest.approx(-px[1] * scale)
    assert any("m per pixel" in n and "y flipped" in n for n in notes)
    # the flags a fleet manager needs are kept
    flagged = [
        n for n in m.nodes if "is_holding_point" in n.extra or "is_charger" in n.extra or "is_parking_spot" in n.extra
    ]
    assert flagged


@needs_data
def test_geographic_coordinates_are_converted_explicitly_never_read_as_metres():
    m, notes = _quiet_load(DATA / "rmf" / "campus.building.yaml")
    assert any("wgs84" in n and "equirectangular" in n for n in notes)
    xs, ys = [n.x for n in m.nodes], [n.y for n in m.nodes]
    # a campus spans hundreds of metres (degrees read as metres would span a hundredth of one)
    assert 100 < max(xs) - min(xs) < 5000 and 100 < max(ys) - min(ys) < 5000


@needs_data
def test_rmf_level_and_graph_choice_and_refusals():
    hotel = DATA / "rmf" / "hotel.building.yaml"
    _, notes = _quiet_load(hotel)
    assert any("levels L1, L2, L3" in n and "--level" in n for n in notes)
    with pytest.raises(MapValidationError, match="no level 'L9'; the file has L1, L2, L3"):
        load_map(hotel, level="L9")
    with pytest.raises(MapValidationError, match="no lane graph 7"):
        load_map(DATA / "rmf" / "airport_terminal.building.yaml", graph=7)
    with pytest.raises(MapFileError, match="--graph picks an RMF lane graph; this is a tmap2 map"):
        load_map(DATA / "tmap2" / "test.tmap2", graph=1)
    with pytest.raises(MapFileError, match="not a rmf file"):
        load_map(DATA / "tmap2" / "test.tmap2", format="rmf")


def _building(tmp_path: Path, lanes, measurements=True, system="reference_image") -> Path:
    doc = {
        "coordinate_system": system,
        "name": "tiny",
        "levels": {
            "L1": {
                "vertices": [[0, 0, 0, "a", {"is_charger": [4, True]}], [100, 0, 0, "", {}], [100, 100, 0, "c", {}]],
                "lanes": lanes,
                "measurements": [[0, 1, {"distance": [3, 5.0]}]] if measurements else [],
            }
        },
    }
    p = tmp_path / "tiny.building.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def _lane(a, b, two_way=True, graph=0):
    return [a, b, {"bidirectional": [4, two_way], "graph_idx": [2, graph]}]


def test_a_small_building_reads_as_the_drawing_says(tmp_path):
    p = _building(tmp_path, [_lane(0, 1), _lane(1, 2, two_way=False)])
    m, notes = _quiet_load(p)
    assert [n.name for n in m.nodes] == ["a", "1", "c"]  # the unnamed vertex named by its index
    assert (m.node("1").x, m.node("1").y) == (pytest.approx(5.0), 0.0)
    assert m.node("c").y == pytest.approx(-5.0)  # y down in the image
    assert m.node("a").extra["is_charger"] is True
    one_way = m.edge("lane1")
    assert one_way.backward_weight is None and one_way.forward_weight == pytest.approx(5.0)
    assert m.edge("lane0").backward_weight == pytest.approx(5.0)
    assert any("1 vertices have no name" in n for n in notes)


def test_building_refusals_name_the_file_and_item(tmp_path):
    with pytest.raises(MapValidationError, match="has no measurements: the drawing's scale"):
        load_map(_building(tmp_path, [_lane(0, 1)], measurements=False))
    with pytest.raises(MapValidationError, match=r"lane 1: vertex 7 is not one of the level's 3 vertices"):
        load_map(_building(tmp_path, [_lane(0, 1), _lane(1, 7)]))
    with pytest.raises(MapValidationError, match="coordinate_system: 'svy21' is not one of"):
        load_map(_building(tmp_path, [_lane(0, 1)], system="svy21"))
    problems = check_map_file(_building(tmp_path, [_lane(0, 1), _lane(1, 7)]))
    assert any(p.severity == "error" and p.item == "lane 1" and "tiny.building.yaml" in p.source for p in problems)


def test_a_nav_graph_pairs_the_generators_two_lanes_into_one_two_way_edge(tmp_path):
    nav = {
        "building_name": "demo",
        "levels": {
            "L1": {
                "vertices": [
                    [0.0, 0.0, {"name": "dock", "is_charger": True}],
                    [4.0, 0.0, {"name": ""}],
                    [4.0, 3.0, {"name": "end"}],
                ],
                "lanes": [
                    [0, 1, {"speed_limit": 0.5}],
                    [1, 0, {"speed_limit": 0.5}],
                    [1, 2, {"is_bidirectional": False}],
                ],
            }
        },
    }
    p = tmp_path / "demo.yaml"
    p.write_text(yaml.safe_dump(nav))
    m, _ = _quiet_load(p)
    assert m.name == "demo" and len(m.edges) == 2
    two = m.edge("lane0")
    assert two.backward_weight == pytest.approx(4.0) and two.extra["forward"] == {"speed_limit": 0.5}
    assert m.edge("lane2").backward_weight is None
    with pytest.raises(MapValidationError, match="a nav graph file holds one lane graph"):
        load_map(p, graph=1)


@needs_data
def test_tmap2_maps_pair_directed_edges_as_the_file_has_them():
    for name in ("network_autogen.tmap2.yaml", "test.tmap2"):
        doc = yaml.safe_load((DATA / "tmap2" / name).read_text())
        directed = {(n["node"]["name"], e["node"]) for n in doc["nodes"] for e in n["node"]["edges"]}
        paired = sum((b, a) in directed for a, b in directed)
        m, _ = _quiet_load(DATA / "tmap2" / name)
        assert len(m.nodes) == len(doc["nodes"])
        assert len(m.edges) == paired // 2 + (len(directed) - paired)
        assert sum(e.backward_weight is None for e in m.edges) == len(directed) - paired
        first = doc["nodes"][0]["node"]
        n = m.node(first["name"])
        assert (n.x, n.y) == (first["pose"]["position"]["x"], first["pose"]["position"]["y"])
        e = next(e for e in m.edges if e.backward_weight is not None)
        assert "action" in e.extra["forward"] and "action" in e.extra["backward"]


@needs_data
def test_lif_examples_load_or_are_refused_clearly():
    loaded = 0
    for k in range(1, 20):
        p = DATA / "lif" / f"example_{k:02d}.json"
        doc = json.loads(p.read_text())
        m, notes = _quiet_load(p)
        lay = doc["layouts"][0]
        assert len(m.nodes) <= len(lay["nodes"]) and len(m.edges) <= len(lay["edges"])
        assert {n.name for n in m.nodes} <= {n["nodeId"] for n in lay["nodes"]}
        loaded += 1
    assert loaded == 19
    with pytest.raises(MapValidationError, match=r"node #0: needs a nodeId and nodePosition"):
        load_map(DATA / "lif" / "example_00.json")  # the type skeleton ("x": "number")
    m, notes = _quiet_load(DATA / "lif" / "example_02.json")
    assert len(m.edges) == 1 and m.edges[0].backward_weight == pytest.approx(11.0)
    _, notes = _quiet_load(DATA / "lif" / "example_17.json")
    assert any("trajectory does not join its nodes" in n for n in notes)
    _, notes = _quiet_load(DATA / "lif" / "example_09.json")
    assert any("a turn on the spot" in n for n in notes)
    m, _ = _quiet_load(DATA / "lif" / "example_14.json", level="Layout_Upper_Level")
    assert m.name


def test_a_lif_trajectory_is_the_track(tmp_path):
    doc = {
        "metaInformation": {
            "projectIdentification": "t",
            "creator": "t",
            "exportTimestamp": "2026",
            "lifVersion": "1.0.0",
        },
        "layouts": [
            {
                "layoutId": "L",
                "nodes": [
                    {"nodeId": "A", "nodePosition": {"x": 0.0, "y": 0.0}},
                    {"nodeId": "B", "nodePosition": {"x": 2.0, "y": 0.0}},
                ],
                "edges": [
                    {
                        "edgeId": "AB",
                        "startNodeId": "A",
                        "endNodeId": "B",
                        "topotrack": {"weight": 7.5},
                        "vehicleTypeEdgeProperties": [
                            {
                                "vehicleTypeId": "v",
                                "trajectory": {
                                    "degree": 2,
                                    "knotVector": [0, 0, 0, 1, 1, 1],
                                    "controlPoints": [{"x": 0, "y": 0}, {"x": 1, "y": 1}, {"x": 2, "y": 0}],
                                },
                            }
                        ],
                    }
                ],
            }
        ],
    }
    p = tmp_path / "t.json"
    p.write_text(json.dumps(doc))
    m, _ = _quiet_load(p)
    e = m.edge("AB")
    assert e.forward_weight == 7.5 and e.backward_weight is None
    top = max(y for _, y in e.points)
    assert top == pytest.approx(0.5, abs=0.01)  # the quadratic's apex: half the control point's height


def _same_graph(a, b, geometry: bool):
    """Equal nodes and edges (tmap2 stores an edge under its origin node: the edges' order is not kept)."""
    assert [(n.name, n.x, n.y) for n in a.nodes] == [(n.name, pytest.approx(n.x), pytest.approx(n.y)) for n in b.nodes]
    ea, eb = (sorted(m.edges, key=lambda e: e.id) for m in (a, b))
    assert [(e.id, e.start, e.end, e.forward_weight, e.backward_weight) for e in ea] == [
        (e.id, e.start, e.end, e.forward_weight, e.backward_weight) for e in eb
    ]
    if geometry:
        assert [e.points for e in ea] == [e.points for e in eb]


@pytest.mark.parametrize("suffix, dumps", [(".yaml", dumps_rmf), (".tmap2", dumps_tmap2), (".json", dumps_lif)])
@pytest.mark.parametrize("name", ["factory", "office", "piping"])
def test_export_then_import_keeps_nodes_edges_ways_and_weights(name, suffix, dumps, tmp_path):
    m = load_map(name)
    p = tmp_path / f"{name}{suffix}"
    p.write_text(dumps(m))
    back, _ = _quiet_load(p)
    _same_graph(m, back, geometry=False)


@pytest.mark.parametrize("suffix, dumps", [(".yaml", dumps_rmf), (".tmap2", dumps_tmap2), (".json", dumps_lif)])
def test_a_straight_map_comes_back_equal(suffix, dumps, tmp_path):
    m = build_map(
        "grid",
        [("A", 0, 0), ("B", 2, 0), ("C", 2, 1.5)],
        [("AB", "A", "B", 2.0, 3.0, [(0, 0), (2, 0)]), ("BC", "B", "C", 1.5, None, [(2, 0), (2, 1.5)])],
    )
    p = tmp_path / f"grid{suffix}"
    p.write_text(dumps(m))
    back, _ = _quiet_load(p)
    _same_graph(m, back, geometry=True)
    assert all(not n.extra for n in back.nodes) and all(not e.extra for e in back.edges)


@needs_data
def test_the_cli_plans_on_an_rmf_building_and_exports_tmap2(tmp_path):
    path = DATA / "rmf" / "office.building.yaml"
    m, _ = _quiet_load(path)
    a, b = m.nodes[0].name, m.nodes[-1].name
    p = run_cli("plan", str(path), a, b, "--json", "--level", "L1", "--graph", "0", cwd=tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["nodes"][0] == a and doc["nodes"][-1] == b
    assert "m per pixel" in p.stderr
    out = tmp_path / "office.tmap2"
    p = run_cli("map", "export", str(path), "--tmap2", str(out), cwd=tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr
    p = run_cli("map", "validate", str(out), cwd=tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr + p.stdout
    p = run_cli("map", "validate", str(path), "--format", "tmap2", cwd=tmp_path, timeout=120)
    assert p.returncode == 1 and "not a tmap2 file" in p.stdout + p.stderr


def test_the_web_app_offers_two_files_with_one_name_both(tmp_path):
    from topotrack.maps import save_map
    from topotrack.web.api import MapRegistry

    a = build_map("graph", [("A", 0, 0), ("B", 1, 0)], [("AB", "A", "B", 1.0, 1.0, [(0, 0), (1, 0)])])
    b = build_map("graph", [("C", 0, 0), ("D", 2, 0)], [("CD", "C", "D", 2.0, 2.0, [(0, 0), (2, 0)])])
    fa, fb = save_map(a, tmp_path / "a.geojson"), save_map(b, tmp_path / "b.geojson")
    reg = MapRegistry([fa, fb, fa])
    names = reg.names()
    assert "graph" in names and "graph (b.geojson)" in names and "graph (a.geojson)" in names
    assert {n.name for n in reg.get("graph (b.geojson)").nodes} == {"C", "D"}
