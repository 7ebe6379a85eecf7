"""The scanner of large map files (topotrack.maps.scan, .fastload, .validate_scanned) against the full parsers.

A file read in columns must give the same map and the same problems as the full path, for every
file: the ones topotrack writes (the scanner's layout), and any text near them (mutated, where the
scanner must stop and hand over). The number reader is checked against Python's own float().
"""

from __future__ import annotations

import contextlib
import math
import random
import warnings

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import topotrack.maps.io as io
from topotrack.errors import MapError
from topotrack.maps import load_map, map_from_dict, save_map
from topotrack.maps.fastload import read_columns
from topotrack.maps.geojson import dumps_geojson
from topotrack.maps.io import check_map_file, dumps_toml, map_to_dict
from topotrack.maps.scan import lex

SLOW = settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
)


@contextlib.contextmanager
def path_taken(fast: bool):
    """Every map file through the scanner first (fast) or through the full parsers only."""
    old = io.FAST_FILE_BYTES
    io.FAST_FILE_BYTES = 0 if fast else 1 << 62
    try:
        yield
    finally:
        io.FAST_FILE_BYTES = old


def outcome(path, fast: bool):
    """What loading and checking ``path`` gives: the map's data and its warnings, or the error; and the
    problems ``map validate`` lists."""
    with path_taken(fast), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            m = load_map(path)
            loaded = ("map", m.name, map_to_dict(m), m.edge_rows[0].tolist(), m.edge_rows[1].tolist())
        except MapError as err:
            loaded = ("error", type(err).__name__, str(err))
        try:
            problems = [str(p) for p in check_map_file(path)]
        except MapError as err:
            problems = ["raised", type(err).__name__, str(err)]
    return loaded, [str(w.message) for w in caught], problems


def same_both_ways(path) -> tuple:
    full = outcome(path, fast=False)
    assert outcome(path, fast=True) == full
    return full


# -- numbers ---------------------------------------------------------------------------------------------------


def values_of(texts: list[str]) -> np.ndarray:
    text = " ".join(texts).encode()
    starts = np.cumsum([0] + [len(t) + 1 for t in texts[:-1]]).astype(np.int64)
    return lex.numbers_at(np.frombuffer(text, np.uint8), starts, lex.POW10)


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=50))
def test_the_number_reader_gives_floats_as_python_reads_their_repr(xs):
    texts = [repr(x) for x in xs]
    got = values_of(texts)
    exact = ~np.isnan(got)  # NaN: left to numpy's parser (more than 18 digits, or a power of ten past 22)
    ref = np.array([float(t) for t in texts])
    assert np.array_equal(got[exact].view(np.int64), ref[exact].view(np.int64))


@given(
    st.lists(
        st.tuples(
            st.text("0123456789", min_size=1, max_size=20),
            st.text("0123456789", min_size=1, max_size=20),
            st.sampled_from(["", "e-3", "E+2", "e0", "e-22", "e21", "e-30"]),
            st.booleans(),
        ),
        min_size=1,
        max_size=40,
    )
)
def test_the_number_reader_rounds_any_decimal_as_python_does(parts):
    texts = [("-" if neg else "") + (i.lstrip("0") or "0") + "." + f + e for i, f, e, neg in parts]
    got = values_of(texts)
    exact = ~np.isnan(got)
    ref = np.array([float(t) for t in texts])
    assert np.array_equal(got[exact].view(np.int64), ref[exact].view(np.int64))
    # most repr-length decimals (up to 18 digits, powers of ten to 22) are read without numpy's parser
    short = [
        k
        for k, t in enumerate(texts)
        if len(t.replace("-", "").replace(".", "").lstrip("0")) <= 18 and "e-30" not in t and "e21" not in t
    ]
    if len(short) >= 30:
        assert exact[short].mean() > 0.9


def test_random_doubles_of_every_binade_read_back_bit_for_bit():
    bits = np.random.default_rng(7).integers(0, 2**63, size=200_000, dtype=np.int64)
    xs = bits.view(np.float64)
    xs = xs[np.isfinite(xs)]
    texts = [repr(x) for x in xs.tolist()] + [repr(-x) for x in xs[:1000].tolist()]
    got, ref = values_of(texts), np.array([float(t) for t in texts])
    exact = ~np.isnan(got)
    assert np.array_equal(got[exact].view(np.int64), ref[exact].view(np.int64))


def test_decimals_next_to_a_power_of_two_round_to_the_nearer_side():
    """Below a power of two the floats are twice as dense: 1 - 1e-16 is nearer 1 - 2**-53 than 1."""
    texts = [repr(math.nextafter(2.0**e, 0.0)) for e in range(-60, 60)] + [
        "0.9999999999999999",
        "1.9999999999999998",
        "0.49999999999999997",
        "0.99999999999999994",
        "0.99999999999999995",
        "1.0000000000000001",
        "7.999999999999999",
        "0.12499999999999999",
    ]
    got, ref = values_of(texts), np.array([float(t) for t in texts])
    exact = ~np.isnan(got)
    assert exact.mean() > 0.5
    assert np.array_equal(got[exact], ref[exact])


def test_halfway_decimals_round_to_even():
    rng = random.Random(5)
    texts = []
    for _ in range(2000):
        x = rng.uniform(0.5, 4.0)
        y = math.nextafter(x, 8.0)
        from decimal import Decimal, getcontext

        getcontext().prec = 60
        texts.append(format((Decimal(x) + Decimal(y)) / 2, "f"))  # exactly halfway: ties to even
    got = values_of(texts)
    ref = np.array([float(t) for t in texts])
    exact = ~np.isnan(got)
    assert np.array_equal(got[exact], ref[exact])


# -- maps written by topotrack and texts near them ---------------------------------------------------------------

NAME = st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), min_size=0, max_size=6)
WEIGHT = st.one_of(st.floats(0, 3), st.sampled_from([0.0, 1.0, 1e-3, 1e9]))
RARE = st.integers(0, 59).map(lambda k: k == 0)  # a defect or an unusual item, now and then


@st.composite
def map_data(draw):
    """Map data as the human format holds it: mostly valid (distinct names, straight and gently curved
    tracks, one-way edges), now and then not (a name twice, an unknown node, a track off its node, a weight
    out of range, a strange name, an extra table)."""
    n = draw(st.integers(1, 9))
    names = [draw(NAME) if draw(RARE) else f"N{k}{draw(st.sampled_from(['', 'ç', '_a', ' b']))}" for k in range(n)]
    if draw(RARE):
        names.append(names[0])
    scale = draw(st.sampled_from([1.0, 0.37, 123.456, 1e-2]))
    xy = {
        nm: (k * scale + draw(st.floats(0, 0.1 * scale)), draw(st.floats(-scale, scale))) for k, nm in enumerate(names)
    }
    nodes = [{"name": nm, "x": xy[nm][0], "y": xy[nm][1]} | ({"extra": {"k": 1}} if draw(RARE) else {}) for nm in names]
    edges = []
    for j in range(draw(st.integers(1, 10))):
        a, b = draw(st.sampled_from(names)), draw(st.sampled_from(names))
        if a == b and len(names) > 1 and not draw(RARE):
            b = names[(names.index(a) + 1) % len(names)]
        if draw(RARE):
            b = "ghost"
        pa, pb = xy.get(a, (0.0, 0.0)), xy.get(b, (9.0, 9.0))
        pts = [list(pa)]
        if draw(st.integers(0, 3)) == 0:  # a gentle bend through a point beside the middle
            pts.append([(pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2 + draw(st.floats(-0.05, 0.05)) * scale])
        pts.append(list(pb) if not draw(RARE) else [pb[0] + 0.5 * scale, pb[1]])
        e = {
            "id": f"E{j}" if not draw(RARE) else draw(st.sampled_from(["E0", 'é"q', ""])),
            "start": a,
            "end": b,
            "forward_weight": draw(WEIGHT) if not draw(RARE) else -1.0,
        }
        e |= {"one_way": True} if draw(st.integers(0, 5)) == 0 else {"backward_weight": draw(WEIGHT)}
        e["points"] = pts
        if draw(RARE):
            e["extra"] = {"colour": "red"}
        edges.append(e)
    data = {"name": draw(st.sampled_from(["m", "grid", "map ç"]))}
    if draw(st.booleans()):
        data["description"] = draw(st.sampled_from(["a map", "line one\nline two", 'say "hi"']))
    if draw(RARE):
        data["corrections"] = [{"item": "T1", "table": "E.2", "printed": "1", "used": "2", "why": "typo"}]
    return data | {"nodes": nodes, "edges": edges}


def _mutate(text: str, rng: random.Random) -> str:
    for _ in range(rng.randrange(1, 4)):
        p = rng.randrange(len(text) + 1)
        op = rng.randrange(4)
        piece = rng.choice(['"', "\\", "\n", ",", " ", "0", "-", "e", "]", "[", "1.5", "null", "é", "\t", "{", "x"])
        if op == 0:
            text = text[:p] + piece + text[p:]
        elif op == 1:
            text = text[:p] + text[p + rng.randrange(1, 6) :]
        elif op == 2:
            text = text[:p] + piece + text[p + 1 :]
        else:
            q = rng.randrange(len(text) + 1)
            text = text[: min(p, q)] + text[max(p, q) : max(p, q) + 3] + text[min(p, q) :]
    return text


@SLOW
@given(data=map_data(), seed=st.integers(0, 2**32 - 1))
def test_toml_files_give_the_same_map_and_problems_both_ways(tmp_path, data, seed):
    path = tmp_path / "m.toml"
    text = tomli_w.dumps(data)
    path.write_text(text, encoding="utf-8")
    same_both_ways(path)
    path.write_text(_mutate(text, random.Random(seed)), encoding="utf-8", errors="surrogatepass")
    same_both_ways(path)


@SLOW
@given(data=map_data(), seed=st.integers(0, 2**32 - 1))
def test_geojson_files_give_the_same_map_and_problems_both_ways(tmp_path, data, seed):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            m = map_from_dict(data)
    except MapError:
        return
    path = tmp_path / "m.geojson"
    text = dumps_geojson(m)
    path.write_text(text, encoding="utf-8")
    loaded = same_both_ways(path)[0]
    assert loaded[0] == "map"
    path.write_text(_mutate(text, random.Random(seed)), encoding="utf-8", errors="surrogatepass")
    same_both_ways(path)


def test_the_files_topotrack_writes_are_read_by_the_scanner(tmp_path):
    """Not a silent hand-over: maps topotrack writes, curved and one-way edges too, are the scanner's."""
    from topotrack.maps.validate_scanned import check_scanned

    for name in ("factory", "office", "piping"):
        m = load_map(name)
        for suffix in (".toml", ".geojson"):
            path = save_map(m, tmp_path / f"{name}{suffix}")
            scanned = read_columns(path, str(path))
            assert scanned is not None, path
            assert check_scanned(scanned, str(path)) is not None, path
            loaded = same_both_ways(path)[0]
            assert loaded[0] == "map" and loaded[2]["nodes"] == map_to_dict(m)["nodes"]


def test_arrays_made_larger_as_the_scanner_fills_them(tmp_path):
    """Thousands of short nodes: more than the first guess of the arrays' sizes, read in several rounds."""
    n = 3000
    nodes = [{"name": f"n{i}", "x": float(i), "y": 0.0} for i in range(n)]
    edges = [
        {
            "id": f"e{i}",
            "start": f"n{i}",
            "end": f"n{i + 1}",
            "forward_weight": 1.0,
            "backward_weight": 1.0,
            "points": [[float(i), 0.0], [i + 0.5, 0.25], [float(i + 1), 0.0]],
        }
        for i in range(n - 1)
    ]
    m = map_from_dict({"name": "line", "nodes": nodes, "edges": edges})
    for suffix in (".toml", ".geojson"):
        path = save_map(m, tmp_path / f"line{suffix}")
        scanned = read_columns(path, str(path))
        assert scanned is not None and len(scanned.names) == n and len(scanned.ids) == n - 1
        assert len(scanned.points) == 3 * (n - 1)
        assert same_both_ways(path)[0][0] == "map"


@pytest.mark.parametrize(
    ("edit", "scanned"),
    [
        (lambda t: t.replace('"n7"', '"n3"', 1), True),  # a node name twice
        (lambda t: t.replace('end = "n9"', 'end = "nowhere"', 1), True),  # an unknown node
        (lambda t: t.replace("x = 5.0", "x = 5e400", 1), True),  # beyond float range
        (lambda t: t.replace('id = "e4"', 'id = "e2"', 1), True),  # an edge id twice
        (lambda t: t.replace("backward_weight = 1.0", "backward_weight = -1.0", 1), True),
        (lambda t: t.replace('name = "line"', 'name = ""', 1), True),  # the map's own keys
        (lambda t: t.replace("x = 5.0", "x = 5", 1), False),  # valid, but an integer: the full
        (lambda t: t + "\n[extra]\nnote = 1\n", False),  # parser's; a table after the edges
    ],
)
def test_a_large_file_with_a_problem_says_it_as_the_full_checks_do(tmp_path, edit, scanned):
    """A typo in a million-node file is said in seconds: the scanner's checks word it as the full ones do."""
    nodes = [{"name": f"n{i}", "x": float(i), "y": 0.0} for i in range(20)]
    edges = [
        {
            "id": f"e{i}",
            "start": f"n{i}",
            "end": f"n{i + 1}",
            "forward_weight": 1.0,
            "backward_weight": 1.0,
            "points": [[float(i), 0.0], [float(i + 1), 0.0]],
        }
        for i in range(19)
    ]
    text = dumps_toml(map_from_dict({"name": "line", "nodes": nodes, "edges": edges}))
    path = tmp_path / "line.toml"
    path.write_text(edit(text), encoding="utf-8")
    loaded, _, problems = same_both_ways(path)
    assert (read_columns(path, str(path)) is not None) == scanned
    if scanned:
        assert loaded[0] == "error" and any(p.startswith("error:") for p in problems)


def test_a_large_file_through_the_cli(tmp_path):
    """Over the size where the scanner is tried first: `map validate` and `plan` as for any file."""
    import subprocess
    import sys
    from pathlib import Path

    from topotrack.bench.maps import grid_map

    m, _, _ = grid_map(50)
    exe = str(Path(sys.executable).parent / "topotrack")
    for suffix in (".toml", ".geojson"):
        path = save_map(m, tmp_path / f"grid{suffix}")
        assert path.stat().st_size >= io.FAST_FILE_BYTES
        p = subprocess.run(
            [exe, "plan", str(path), "0_0", "49_49", "--no-memory", "--json"],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert p.returncode == 0, p.stderr
        import json

        from topotrack.planning.routes import plan_route

        with path_taken(fast=False):
            route = plan_route(load_map(path), "0_0", "49_49")
        assert json.loads(p.stdout)["nodes"] == list(route.nodes)
        v = subprocess.run([exe, "map", "validate", str(path)], capture_output=True, text=True, timeout=300)
        assert v.returncode == 0 and "0 error(s), 0 warning(s)" in v.stdout + v.stderr
