"""Every check of the map loader: the message names the file, the item and the value."""

import math

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from topotrack.errors import MapFileError, MapValidationError, MapWarning
from topotrack.maps import check_map_data, load_map, map_from_dict


def base():
    return {
        "name": "t",
        "nodes": [
            {"name": "A", "x": 0.0, "y": 0.0},
            {"name": "B", "x": 1.0, "y": 0.0},
            {"name": "C", "x": 1.0, "y": 1.0},
        ],
        "edges": [
            {
                "id": "T1",
                "start": "A",
                "end": "B",
                "forward_weight": 1.0,
                "backward_weight": 2.0,
                "points": [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]],
            },
            {"id": "T2", "start": "B", "end": "C", "forward_weight": 1.0, "backward_weight": 1.0},
        ],
    }


def errors_of(data):
    problems, norm = check_map_data(data, "f.toml")
    return [p for p in problems if p.severity == "error"], norm


def test_base_is_valid():
    errs, norm = errors_of(base())
    assert errs == [] and norm is not None
    assert norm["edges"][1]["points"] == [(1.0, 0.0), (1.0, 1.0)]  # no points: straight between the nodes


def mutate(fn):
    d = base()
    fn(d)
    return d


CASES = [
    (
        "unknown node",
        lambda d: d["edges"][0].update(end="Bx"),
        "edge T1",
        "end node 'Bx' is not in the node list; did you mean 'B'?",
    ),
    (
        "duplicate node",
        lambda d: d["nodes"].append({"name": "A", "x": 5, "y": 5}),
        "node 'A'",
        "duplicate node name 'A' (node #4)",
    ),
    ("duplicate edge", lambda d: d["edges"].append(dict(d["edges"][1])), "edge T2", "duplicate edge id 'T2' (edge #3)"),
    (
        "negative weight",
        lambda d: d["edges"][0].update(forward_weight=-0.5),
        "edge T1",
        "forward_weight must not be negative [got -0.5]",
    ),
    (
        "nan weight",
        lambda d: d["edges"][0].update(backward_weight=math.nan),
        "edge T1",
        "backward_weight must be finite [got nan]",
    ),
    ("inf coordinate", lambda d: d["nodes"][1].update(x=math.inf), "node 'B'", "x must be finite [got inf]"),
    ("text coordinate", lambda d: d["nodes"][1].update(y="1"), "node 'B'", "y must be a number [got '1']"),
    (
        "point not finite",
        lambda d: d["edges"][0]["points"].__setitem__(1, [math.nan, 0.0]),
        "edge T1 point 2",
        "coordinates must be finite",
    ),
    (
        "start off node",
        lambda d: d["edges"][0]["points"].__setitem__(0, [0.0, 0.004]),
        "edge T1",
        "track starts 4.0 mm from its start node 'A': point (0, 0.004), node (0, 0)",
    ),
    (
        "end off node",
        lambda d: d["edges"][0]["points"].__setitem__(2, [1.2, 0.0]),
        "edge T1",
        "track ends 200.0 mm from its end node 'B'",
    ),
    (
        "one point",
        lambda d: d["edges"][0].update(points=[[0.0, 0.0]]),
        "edge T1",
        "at least two control points [got 1]",
    ),
    ("repeated point", lambda d: d["edges"][0]["points"].insert(1, [0.0, 0.0]), "edge T1 point 2", "repeats point 1"),
    (
        "goes back",
        lambda d: d["edges"][0].update(points=[[0, 0], [0.7, 0], [0.4, 0.01], [1, 0]]),
        "edge T1 point 2",
        "goes back on itself",
    ),
    ("missing weight", lambda d: d["edges"][0].pop("backward_weight"), "edge T1", "missing 'backward_weight'"),
    (
        "no weights",
        lambda d: [d["edges"][0].pop(k) for k in ("forward_weight", "backward_weight")],
        "edge T1",
        "needs forward_weight and backward_weight",
    ),
    ("unknown key", lambda d: d["edges"][0].update(wieght=1), "edge T1", "unknown key 'wieght'"),
    (
        "bad point shape",
        lambda d: d["edges"][0]["points"].__setitem__(1, [0.5]),
        "edge T1 point 2",
        "must be an [x, y] pair",
    ),
    ("both weight kinds", lambda d: d["edges"][0].update(difficulty=0.2), "edge T1", "not both"),
    ("no name", lambda d: d.pop("name"), "map", "needs a non-empty 'name'"),
    ("bool one_way", lambda d: d["edges"][1].update(one_way="yes"), "edge T2", "one_way must be true or false"),
]


@pytest.mark.parametrize("label, change, item, message", CASES, ids=[c[0] for c in CASES])
def test_each_error_is_named(label, change, item, message):
    errs, norm = errors_of(mutate(change))
    assert norm is None
    assert any(e.item == item and message in e.message for e in errs), [str(e) for e in errs]
    assert all(e.source == "f.toml" for e in errs)


def test_every_problem_is_reported_not_just_the_first():
    d = base()
    d["edges"][0]["forward_weight"] = -1
    d["edges"][1]["end"] = "Z"
    d["nodes"][0]["x"] = math.nan
    errs, _ = errors_of(d)
    assert len(errs) == 3


def test_isolated_node_is_a_warning():
    d = base()
    d["nodes"].append({"name": "D", "x": 3.0, "y": 3.0})
    problems, norm = check_map_data(d, "f.toml")
    assert norm is not None
    assert [(p.severity, p.item, p.message) for p in problems] == [("warning", "node 'D'", "no edge reaches this node")]
    with pytest.warns(MapWarning, match="node 'D'"):
        map_from_dict(d, "f.toml")


def test_weights_from_difficulty_follow_eq_3_1():
    d = base()
    d["edges"][1] = {"id": "T2", "start": "B", "end": "C", "difficulty": 0.3, "preferred": "backward"}
    m = map_from_dict(d)
    e = m.edge("T2")
    assert (e.forward_weight, e.backward_weight) == pytest.approx((0.8, 0.3))


def test_one_way_edge():
    d = base()
    d["edges"][1] = {"id": "T2", "start": "B", "end": "C", "forward_weight": 1.0, "one_way": True}
    assert map_from_dict(d).edge("T2").backward_weight is None


def test_refused_map_raises_with_all_errors():
    d = base()
    d["edges"][0]["forward_weight"] = -1
    d["edges"][1]["start"] = "Q"
    with pytest.raises(MapValidationError) as err:
        map_from_dict(d, "f.toml")
    assert len([p for p in err.value.problems if p.severity == "error"]) == 2
    assert "f.toml: 2 error(s)" in str(err.value)


def test_file_errors(tmp_path):
    with pytest.raises(MapFileError, match="no such map file"):
        load_map(tmp_path / "nope.toml")
    bad = tmp_path / "m.toml"
    bad.write_text("name = 'x'\nnodes = [\n  { name = 'A', x = 1 y = 2 },\n]\n")
    with pytest.raises(MapFileError, match=r"m\.toml: not valid TOML: .*line"):
        load_map(bad)
    dup = tmp_path / "m.yaml"
    dup.write_text("name: x\nname: y\nnodes: []\nedges: []\n")
    with pytest.raises(MapFileError, match="duplicate key 'name'"):
        load_map(dup)
    with pytest.raises(MapFileError, match="unknown map file type '.txt'"):
        load_map(tmp_path / "m.txt")
    with pytest.raises(MapFileError, match="'factroy' is not a built-in map .* did you mean 'factory'"):
        load_map("factroy")


def test_toml_duplicate_node_table_key_is_a_parse_error(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text('name = "x"\nname = "y"\n')
    with pytest.raises(MapFileError, match="not valid TOML"):
        load_map(f)


# --- the runs checked at once (maps/bulk.py) give exactly what the per-item checks give ---

_ODD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([True, 0.5, 2e6, -1e-7, 10**400, 1e9, 1e10, -1, "a", "", None, [1, 2], {"k": 1}]),
)


@st.composite
def _plain_looking_maps(draw):
    """A valid map of plain nodes and edges (straight, some with their two end points written, some of
    those off their nodes), then a few items spoilt: an odd value, a key more or less, a name reused."""
    n = draw(st.integers(1, 5))
    names = ["A", "B", "C", "D", "E"][:n]
    coords = st.integers(-1, 1) | st.integers(-1, 1).map(float)
    nodes = [{"name": name, "x": draw(coords), "y": draw(coords)} for name in names]
    edges = []
    for k in range(draw(st.integers(0, 6))):
        a, b = draw(st.sampled_from(names)), draw(st.sampled_from(names))
        edge = {
            "id": f"E{k}",
            "start": a,
            "end": b,
            "forward_weight": draw(st.integers(0, 3) | st.floats(0, 5)),
            "backward_weight": draw(st.integers(0, 3) | st.floats(0, 5)),
        }
        if draw(st.booleans()):
            off = draw(st.sampled_from([0.0, 0.0, 0.0004, 0.2]))
            ends = [next(nd for nd in nodes if nd["name"] == v) for v in (a, b)]
            edge["points"] = [[nd["x"] + off, nd["y"]] for nd in ends]
        edges.append(edge)
    for _ in range(draw(st.integers(0, 2))):  # spoil a few items
        items = nodes + edges
        item = items[draw(st.integers(0, len(items) - 1))]
        key = draw(st.sampled_from(sorted(item) + ["extra", "one_way", "z", "difficulty"]))
        action = draw(st.sampled_from(["set", "drop", "rename"]))
        if action == "drop":
            item.pop(key, None)
        elif action == "rename" and key in ("name", "id", "start", "end"):
            item[key] = draw(st.sampled_from(["A", "B", "E0", "Q", "", 5]))
        elif key == "points" and "points" in item:
            item["points"] = draw(st.sampled_from([[[0, 0]], [[0, 0], [1, 0], [2, 0]], [[0, 0], ["a", 0]], 5]))
        else:
            item[key] = draw(_ODD)
    return {"name": "m", "nodes": nodes, "edges": edges}


@settings(max_examples=1500)
@example(
    {
        "name": "m",
        "nodes": [{"name": "A", "x": 0, "y": 0}, {"name": "B", "x": 1, "y": 0}],
        "edges": [{"id": "E0", "start": "A", "end": "B", "forward_weight": 1, "backward_weight": 2}],
    }
)
@given(_plain_looking_maps())
def test_runs_checked_at_once_are_the_full_checks(data):
    """The runs checked at once (here in runs of 1 to 3 items and of the usual length, each stretch of
    plain, valid items recorded together) give exactly the problems and the normalised map of the full
    per-item checks."""
    from topotrack.maps import bulk, validate

    full = _checked(data, run=None)
    for run in (1, 2, 3, bulk.RUN):
        fast = _checked(data, run=run)
        assert [str(p) for p in fast[0]] == [str(p) for p in full[0]]
        assert repr(fast[1]) == repr(full[1])  # the same values, of the same types
    assert validate.RUN == bulk.RUN  # restored


def _checked(data, run: int | None):
    """The checks in runs of ``run`` items (``None``: every item through the per-item checks alone)."""
    from topotrack.maps import validate

    with pytest.MonkeyPatch.context() as mp:
        if run is None:
            mp.setattr(validate, "node_run", lambda run, *a: ([False] * len(run), None))
            mp.setattr(validate, "edge_run", lambda run, *a: ([False] * len(run), None))
        else:
            mp.setattr(validate, "RUN", run)
        return validate.check_map_data(data, "f.toml")
