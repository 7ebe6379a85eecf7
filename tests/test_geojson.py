"""Nav2 Route Server GeoJSON graphs: our own round trip, and graphs written by Nav2's tools."""

import json
import math

import pytest

from topotrack.maps import dumps_geojson, load_map, map_to_geojson, save_map


@pytest.mark.parametrize("name", ["factory", "office", "piping"])
def test_export_then_import_gives_an_equal_map(name, tmp_path):
    m = load_map(name)
    path = save_map(m, tmp_path / f"{name}.geojson")
    back = load_map(path)
    assert back == m
    assert back.corrections == m.corrections
    assert back.fingerprint == m.fingerprint


def test_export_shape():
    m = load_map("piping")
    g = map_to_geojson(m)
    assert g["type"] == "FeatureCollection"
    pts = [f for f in g["features"] if f["geometry"]["type"] == "Point"]
    lines = [f for f in g["features"] if f["geometry"]["type"] == "LineString"]
    assert len(pts) == 21 and len(lines) == 50  # every two-way edge as two directed features
    ids = [f["properties"]["id"] for f in g["features"]]
    assert len(set(ids)) == len(ids) and all(isinstance(i, int) for i in ids)
    t6 = [f for f in lines if f["properties"]["metadata"]["name"] == "T6"]
    fwd = next(f for f in t6 if f["properties"]["metadata"]["direction"] == "forward")
    bwd = next(f for f in t6 if f["properties"]["metadata"]["direction"] == "backward")
    assert fwd["geometry"]["coordinates"] == [list(p) for p in m.edge("T6").points]
    assert bwd["geometry"]["coordinates"] == [list(p) for p in reversed(m.edge("T6").points)]
    assert fwd["properties"]["cost"] == m.edge("T6").forward_weight
    assert bwd["properties"]["cost"] == m.edge("T6").backward_weight
    node_by_id = {f["properties"]["id"]: f["properties"]["metadata"]["name"] for f in pts}
    assert (node_by_id[fwd["properties"]["startid"]], node_by_id[fwd["properties"]["endid"]]) == ("G", "D")
    text = dumps_geojson(m)
    assert json.loads(text) == map_to_geojson(m)
    feature_lines = [line for line in text.splitlines() if line.startswith('  {"type": "Feature"')]
    assert len(feature_lines) == len(map_to_geojson(m)["features"])  # one feature per line


def nav2_graph():
    """Shaped like nav2_route/graphs/sample_graph.geojson: ids only, no coordinates, operations."""

    def node(i, x, y, **p):
        return {
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [x, y]},
            "properties": {"id": i, "frame": "map", **p},
        }

    def edge(i, a, b, cost=None, coords=None, **p):
        return {
            "type": "Feature",
            "geometry": {"type": "MultiLineString"} | ({"coordinates": coords} if coords else {}),
            "properties": {"id": i, "startid": a, "endid": b, **({"cost": cost} if cost is not None else {}), **p},
        }

    return {
        "crs": {"properties": {"name": "urn:ogc:def:crs:EPSG::3857"}, "type": "name"},
        "name": "graph",
        "type": "FeatureCollection",
        "features": [
            node(
                0,
                0.0,
                0.0,
                metadata={"region": {"class_type": "living_room"}},
                operations={"stop": {"metadata": {"wait_for": 5.0}, "trigger": "NODE", "type": "stop"}},
            ),
            node(1, 1.0, 0.0),
            node(2, 2.0, 0.0),
            node(3, 0.0, 1.0, frame="odom"),
            edge(
                9,
                0,
                1,
                10.0,
                metadata={"aisle_number": 14, "speed_limit": 0.85},
                operations={"open_door": {"trigger": "ON_ENTER", "type": "open_door"}},
                overridable=False,
            ),
            edge(10, 1, 0, 0.0, overridable=True),
            edge(11, 1, 2, 0.0, coords=[[[1.0, 0.0], [1.5, 0.1]], [[1.5, 0.1], [2.0, 0.0]]]),
            edge(13, 0, 3),  # no partner: one way; no cost: the track length
        ],
    }


def test_import_of_a_graph_written_by_nav2(tmp_path):
    f = tmp_path / "graph.geojson"
    f.write_text(json.dumps(nav2_graph()))
    m = load_map(f)
    assert [n.name for n in m.nodes] == ["0", "1", "2", "3"]
    assert [e.id for e in m.edges] == ["9", "11", "13"]
    e9 = m.edge("9")
    assert (e9.start, e9.end, e9.forward_weight, e9.backward_weight) == ("0", "1", 10.0, 1.0)  # cost 0: length
    assert e9.points == ((0.0, 0.0), (1.0, 0.0))  # no coordinates: straight between the nodes
    e11 = m.edge("11")
    assert e11.backward_weight is None  # one way
    assert e11.points == ((1.0, 0.0), (1.5, 0.1), (2.0, 0.0))
    assert e11.forward_weight == pytest.approx(2 * math.hypot(0.5, 0.1))
    assert m.edge("13").forward_weight == 1.0 and m.edge("13").backward_weight is None


def test_nav2_properties_survive_a_round_trip(tmp_path):
    f = tmp_path / "graph.geojson"
    f.write_text(json.dumps(nav2_graph()))
    m = load_map(f)
    out = json.loads(dumps_geojson(m))
    assert out["crs"] == nav2_graph()["crs"]
    feats = {(ft["geometry"]["type"] == "Point", ft["properties"]["id"]): ft["properties"] for ft in out["features"]}
    orig = {
        (ft["geometry"]["type"] == "Point", ft["properties"]["id"]): ft["properties"] for ft in nav2_graph()["features"]
    }
    assert set(feats) == set(orig)  # the same node and edge ids
    for key, props in orig.items():
        for k in ("frame", "metadata", "operations", "overridable", "startid", "endid"):
            if k in props:
                got = feats[key][k]
                if k == "metadata" and not key[0]:
                    got = {
                        a: b
                        for a, b in got.items()
                        if a not in ("name", "direction", "forward_weight", "backward_weight")
                    }
                assert got == props[k], (key, k)
    again = tmp_path / "again.geojson"
    again.write_text(json.dumps(out))
    assert load_map(again) == m


def test_one_way_edges_cannot_be_driven_backwards(tmp_path):
    from topotrack.errors import NoRouteError
    from topotrack.planning.routes import plan_route

    f = tmp_path / "graph.geojson"
    f.write_text(json.dumps(nav2_graph()))
    m = load_map(f)
    assert plan_route(m, "0", "2").nodes == ("0", "1", "2")
    with pytest.raises(NoRouteError):
        plan_route(m, "2", "1")


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda g: g.update(type="Feature"), "FeatureCollection"),
        (lambda g: g["features"][4]["properties"].update(startid=99), "startid 99 is not the id of a node feature"),
        (lambda g: g["features"][1]["properties"].update(id=0), "duplicate node id 0"),
        (lambda g: g["features"][1]["properties"].update(id="one"), "'id' must be an integer"),
        (lambda g: g["features"][1]["geometry"].update(type="Polygon"), "geometry must be Point"),
    ],
)
def test_bad_geojson_is_refused_with_a_named_problem(tmp_path, change, message):
    from topotrack.errors import MapValidationError
    from topotrack.maps import check_map_file

    g = nav2_graph()
    change(g)
    f = tmp_path / "g.geojson"
    f.write_text(json.dumps(g))
    with pytest.raises(MapValidationError, match=message):
        load_map(f)
    assert any(message in p.message or message in str(p) for p in check_map_file(f))
