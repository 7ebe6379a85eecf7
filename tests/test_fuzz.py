"""Fuzzing the input boundary: mutated map documents in every format (ours, Nav2, Open-RMF, tmap2, LIF) and random
CLI arguments.

The contract: a map loads or is refused with a MapError (one line per problem), never another
exception, a hang or a silently different meaning; the CLI exits 0, 1 or 2 with a clear message,
stdout empty under --json on error, never a traceback. Bounded to well under a minute in `make test`;
`HYPOTHESIS_PROFILE=long make test` runs 20× longer.
"""

import contextlib
import json
import math
import os
import time

import pytest
import yaml
from _docs import spots as doc_spots
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from topotrack.cli.main import app
from topotrack.errors import MapError, MapWarning
from topotrack.maps import load_map
from topotrack.maps.geojson import map_to_geojson
from topotrack.maps.io import check_map_file, dumps_toml, map_to_dict
from topotrack.maps.lif import map_to_lif
from topotrack.maps.rmf import map_to_rmf
from topotrack.maps.tmap2 import map_to_tmap2

pytestmark = pytest.mark.slow  # fuzzing the input boundary

FUZZ = settings(
    max_examples=60 if os.environ.get("HYPOTHESIS_PROFILE") != "long" else 1200,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
BASE = load_map("office")
#: nasty values a mutation puts anywhere: wrong types, huge and tiny numbers, markup, deep nesting
NASTY = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**400), 10**400),
    st.floats(allow_nan=True),
    st.sampled_from([1e308, -1e308, 5e-324, 0.0, -0.0, "", "[/x]", "[bold]B", "T99", "A" * 300]),
    st.text(max_size=20),
    st.lists(st.integers(), max_size=3),
    st.recursive(st.just([]), lambda s: st.lists(s, max_size=1), max_leaves=40),
)


#: mutations as small values (where, delete or replace, with what): the documents themselves are tens of
#: kB, too large for hypothesis to print as an example
MUTATIONS = st.lists(st.tuples(st.integers(0, 10**6), st.booleans(), NASTY), min_size=1, max_size=4)


def mutated(doc, ops):
    doc = json.loads(json.dumps(doc))
    for where, delete, value in ops:
        spots = doc_spots(doc)
        if not spots:
            break
        container, key = spots[where % len(spots)]
        if delete and isinstance(container, dict):
            del container[key]
        else:
            container[key] = value
    return doc


def _must_load_or_refuse(path):
    t0 = time.perf_counter()
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)
        try:
            m = load_map(path)
        except MapError as err:
            assert str(err) and "Traceback" not in str(err)
            m = None
        try:
            problems = check_map_file(path)
        except MapError:
            problems = None
    assert time.perf_counter() - t0 < 20, "a map document took over 20 s"
    if m is not None:  # what loaded is usable: finite coordinates, and the checks agree it has no error
        assert all(math.isfinite(n.x) and math.isfinite(n.y) for n in m.nodes)
        assert problems is not None and not [p for p in problems if p.severity == "error"]


def _yaml(d):
    return yaml.safe_dump(d, allow_unicode=True)


#: a small Open-RMF building as rmf_traffic_editor saves it: pixels, [type, value] parameters, a measurement
BUILDING = {
    "coordinate_system": "reference_image",
    "name": "b",
    "levels": {
        "L1": {
            "vertices": [[0, 0, 0, "a", {"is_charger": [4, True]}], [100, 0, 0, "", {}], [100, 80, 0, "c", {}]],
            "lanes": [[0, 1, {"bidirectional": [4, True], "graph_idx": [2, 0]}], [1, 2, {"graph_idx": [2, 0]}]],
            "measurements": [[0, 1, {"distance": [3, 5.0]}]],
        }
    },
}

#: each document format: its base document, a writer, the errors of a document the format cannot hold, the suffix
FORMATS = {
    "yaml": (map_to_dict(BASE), _yaml, (yaml.YAMLError, RecursionError), "yaml"),
    "geojson": (map_to_geojson(BASE), json.dumps, (ValueError, RecursionError), "geojson"),
    "rmf": (map_to_rmf(BASE), _yaml, (yaml.YAMLError, RecursionError), "yaml"),
    "building": (BUILDING, _yaml, (yaml.YAMLError, RecursionError), "building.yaml"),
    "tmap2": (map_to_tmap2(BASE), _yaml, (yaml.YAMLError, RecursionError), "tmap2"),
    "lif": (map_to_lif(BASE, "2026-12-24T00:00:00Z"), json.dumps, (ValueError, RecursionError), "json"),
}


@pytest.mark.parametrize("kind", list(FORMATS))
@FUZZ
@given(ops=MUTATIONS)
def test_mutated_map_documents_load_or_are_refused(tmp_path_factory, kind, ops):
    base, write, unwritable, suffix = FORMATS[kind]
    path = tmp_path_factory.mktemp("fz") / f"m.{suffix}"
    try:
        path.write_text(write(mutated(base, ops)))
    except unwritable:
        return
    _must_load_or_refuse(path)


@FUZZ
@given(
    cuts=st.lists(
        st.tuples(
            st.integers(0, 10**6),
            st.sampled_from(["", "]", "[", "=", '"', "\n[[edges]]\n", "x = 1e999", "= [[[[[", "\x00", "🤖"]),
        ),
        min_size=1,
        max_size=5,
    )
)
def test_mutated_toml_texts_load_or_are_refused(tmp_path_factory, cuts):
    text = dumps_toml(BASE)
    for pos, insert in cuts:
        p = pos % (len(text) + 1)
        text = text[:p] + insert + text[p + len(insert) % 3 :]
    path = tmp_path_factory.mktemp("fz") / "m.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    _must_load_or_refuse(path)


ARG = st.one_of(
    st.sampled_from(
        [
            "B",
            "K",
            "M",
            "Q",
            "",
            "-1",
            "nan",
            "inf",
            "1e308",
            "1e-308",
            "0",
            "[/x]",
            "T99",
            "0.8,0.2",
            "1,1",
            "x,y",
            "dense",
            "low",
            "rotate",
        ]
    ),
    st.floats(allow_nan=True).map(repr),
    st.text(max_size=8),
)


@FUZZ
@given(
    cmd=st.sampled_from([["plan", "factory"], ["trajectory", "factory"], ["map", "show", "factory"]]),
    nodes=st.lists(ARG, min_size=0, max_size=2),
    opts=st.lists(
        st.tuples(st.sampled_from(["--precision", "--tau", "--spacing", "--avoid", "--speed-law", "--robot"]), ARG),
        max_size=3,
    ),
    json_out=st.booleans(),
)
def test_random_cli_arguments_get_a_clear_answer(tmp_path_factory, cmd, nodes, opts, json_out):
    args = list(cmd) + (nodes if cmd[0] != "map" else [])
    for k, v in opts:
        if cmd[0] == "plan" and k not in ("--avoid",):
            continue
        if cmd[0] == "map" and k not in ("--robot",):
            continue
        args += [k, v]
    if cmd[0] == "plan":
        args.append("--no-memory")
    if json_out and cmd[0] != "map":
        args.append("--json")
    with contextlib.chdir(tmp_path_factory.mktemp("cwd")):  # map show writes MAP.png here
        r = CliRunner().invoke(app, args, catch_exceptions=True)
    assert r.exit_code in (0, 1, 2), (args, r.exit_code, r.output)
    assert r.exception is None or isinstance(r.exception, SystemExit), (args, repr(r.exception))
    assert "Traceback" not in r.output
    if json_out and cmd[0] != "map":
        if r.exit_code == 0:
            json.loads(r.stdout)  # exactly one JSON object
        else:
            assert r.stdout == "", (args, r.stdout)


@pytest.mark.parametrize("text", ["[[[[" * 25_000, "a = " + "[" * 100_000])
def test_deep_nesting_is_refused_in_a_line(tmp_path, text):
    for suffix in (".toml", ".yaml", ".geojson"):
        path = tmp_path / f"deep{suffix}"
        path.write_text(text)
        with pytest.raises(MapError):
            load_map(path)
