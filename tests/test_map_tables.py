"""A map's nodes and edges as columns (NodeTable, EdgeTable): the same sequences as tuples of items,
and a large map read in runs at once gives the same map and the same messages as item by item."""

import pickle
import warnings

import numpy as np
import pytest

from topotrack.errors import MapValidationError
from topotrack.maps import builtin_maps, load_map, map_from_dict, model, validate
from topotrack.maps.model import EdgeTable, NodeTable, TopoMap
from topotrack.planning.routes import plan_route


def _as_tuples(m: TopoMap) -> TopoMap:
    """The same map built from item objects (the tables made by TopoMap from tuples)."""
    return TopoMap(m.name, tuple(m.nodes), tuple(m.edges), m.description, m.source, m.corrections, m.extra)


@pytest.mark.parametrize("name", builtin_maps())
def test_a_loaded_map_equals_the_map_of_its_items(name):
    m = load_map(name)
    t = _as_tuples(m)
    assert isinstance(m.nodes, NodeTable) and isinstance(m.edges, EdgeTable)
    assert m == t and hash(m) == hash(t) and m.fingerprint == t.fingerprint
    assert m.nodes == tuple(m.nodes) and tuple(m.edges) == m.edges  # equal to tuples, both ways round
    assert all(type(p[0]) is float for e in m.edges for p in e.points)
    for rows, expected in zip(
        m.edge_rows, ([m.node_index(e.start) for e in m.edges], [m.node_index(e.end) for e in m.edges])
    ):
        assert rows.tolist() == expected  # the rows the checks recorded are the map's
    assert m._node_index == {n.name: i for i, n in enumerate(m.nodes)}


def test_tables_index_slice_and_pickle_like_tuples(monkeypatch):
    m = load_map("office")
    items = tuple(m.edges)
    monkeypatch.setattr(model, "EAGER_ITEMS", 2)  # tables larger than this make items one at a time
    lazy = pickle.loads(pickle.dumps(m))
    assert lazy.edges._all is None and lazy == m
    assert lazy.edges[0] == items[0] and lazy.edges[-1] == items[-1] and lazy.edges[3:7] == items[3:7]
    assert lazy.edges._all is None  # single items did not make all of them
    assert lazy.nodes[-2] == m.nodes[-2] and lazy.nodes[1:4] == tuple(m.nodes)[1:4]
    with pytest.raises(IndexError):
        lazy.edges[len(items)]
    with pytest.raises(IndexError):
        lazy.nodes[-len(m.nodes) - 1]
    assert items[5] in lazy.edges and list(reversed(lazy.edges)) == list(reversed(items))
    assert lazy.edges_at("B") == m.edges_at("B") and lazy.edge("T3") == m.edge("T3")
    assert repr(lazy.nodes) == repr(tuple(m.nodes))


def _grid(n: int, **spoil) -> dict:
    rng = np.random.default_rng(3)
    nodes = [{"name": f"n{i}_{j}", "x": float(i), "y": float(j)} for i in range(n) for j in range(n)]
    edges = []
    for i in range(n):
        for j in range(n):
            for a, b in (((i, j), (i + 1, j)), ((i, j), (i, j + 1))):
                if b[0] < n and b[1] < n:
                    e = {
                        "id": f"E{len(edges)}",
                        "start": f"n{a[0]}_{a[1]}",
                        "end": f"n{b[0]}_{b[1]}",
                        "forward_weight": float(rng.uniform(0.5, 2)),
                        "backward_weight": int(rng.integers(1, 3)),
                    }
                    if spoil.get("points"):
                        e["points"] = [[float(a[0]), float(a[1]) + 1e-4], [float(b[0]), float(b[1])]]
                    edges.append(e)
    return {"name": "grid", "nodes": nodes, "edges": edges}


def _problems(data, bulk: bool):
    with pytest.MonkeyPatch.context() as mp:
        if not bulk:  # every item through the per-item checks alone
            mp.setattr(validate, "node_run", lambda run, *a: ([False] * len(run), None))
            mp.setattr(validate, "edge_run", lambda run, *a: ([False] * len(run), None))
        problems, checked = validate.check_map_columns(data, "g.toml")
        norm = validate.check_map_data(data, "g.toml")[1]
    return [str(p) for p in problems], checked is not None, norm


SPOILS = {
    "none": lambda d: None,
    "points": lambda d: None,
    "an extra table": lambda d: d["nodes"][3000].update(extra={"k": 1}),
    "a name twice": lambda d: d["nodes"][4500].update(name="n0_5"),
    "an id twice across runs": lambda d: d["edges"][9000].update(id="E17"),
    "an unknown node": lambda d: d["edges"][6000].update(end="n9_x"),
    "an isolated node": lambda d: d["nodes"].append({"name": "alone", "x": -5.0, "y": -5.0}),
    "a node without coordinates": lambda d: d["nodes"][100].update(x="1"),
    "points off their node": lambda d: d["edges"][5000].update(points=[[0.0, 0.5], [1.0, 0.0]]),
    "a negative weight": lambda d: d["edges"][8000].update(backward_weight=-1),
}


@pytest.mark.parametrize("spoil", SPOILS)
def test_runs_at_once_give_the_item_by_item_map_and_messages(spoil):
    data = _grid(70, points=spoil == "points")  # 4 900 nodes in one run, 9 660 edges in two
    SPOILS[spoil](data)
    fast, ok_fast, norm_fast = _problems(data, bulk=True)
    slow, ok_slow, norm_slow = _problems(data, bulk=False)
    assert fast == slow and ok_fast == ok_slow and repr(norm_fast) == repr(norm_slow)
    assert (spoil in ("none", "points", "an extra table")) == (fast == [])
    if ok_fast:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = map_from_dict(data)
        assert m == _as_tuples(m)


def test_a_large_map_plans_on_its_columns_as_on_its_items():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = map_from_dict(_grid(150))  # 22 500 nodes: the large-map planner
        t = _as_tuples(map_from_dict(_grid(150)))
    for a, b, blocked in (("n0_0", "n149_149", ()), ("n3_140", "n120_2", ("E5", "E300"))):
        r, s = plan_route(m, a, b, blocked=blocked), plan_route(t, a, b, blocked=blocked)
        assert (r.nodes, r.edges, r.cost) == (s.nodes, s.edges, s.cost)
    assert m.edges._all is None  # planning made no edge objects but the route's


def test_refused_large_map_names_the_item():
    data = _grid(70)
    data["edges"][7000]["forward_weight"] = float("nan")
    with pytest.raises(MapValidationError, match="edge E7000: forward_weight must be finite"):
        map_from_dict(data, "g.toml")
