"""Inputs that used to give a wrong answer without a word, or a crash (issue #25): seeds cut to 32
bits, campaigns blind to their maps' content, route memories shared by name, Nav2 files misread,
mixed-type grid axes, huge grids, damaged parts, huge integers, subnormal weights."""

import json

import numpy as np
import pytest

from topotrack.campaigns import CampaignError, load_campaign, parse_campaign
from topotrack.errors import MapFileError, MapValidationError, RouteMemoryError
from topotrack.maps import load_map
from topotrack.maps.geojson import geojson_to_dict
from topotrack.missions.legs import leg_seed
from topotrack.planning.memory import TABLE_SIZE, RouteMemory
from topotrack.simulation.engine import seed_states

from _cli import run_cli

_GOLDEN, _M1, _M2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)


def _first_bits(states: np.ndarray) -> np.ndarray:
    """splitmix64's first output from each state, written again with numpy (a cross-check of the kernel)."""
    with np.errstate(over="ignore"):
        z = states + _GOLDEN
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def test_two_seeds_that_shared_a_32_bit_word_give_different_runs():
    assert leg_seed(14375, 0) != leg_seed(53572, 0)
    out = run_cli("run", "office", "M'", "B", "--no-memory", "--json", "--seed", "14375", rc=0).stdout
    assert out != run_cli("run", "office", "M'", "B", "--no-memory", "--json", "--seed", "53572", rc=0).stdout


@pytest.mark.slow
def test_a_million_seeds_start_a_million_different_streams():
    seeds = [leg_seed(s, 0) for s in range(1_000_000)]
    first = _first_bits(seed_states(np.array(seeds, dtype=np.uint64))) >> np.uint64(11)  # a uniform's 53 bits
    assert len(np.unique(first)) == 1_000_000


def test_seeds_above_2_63_keep_their_low_bits():
    big = 2**64 - 1
    assert seed_states([big, 0])[0] == seed_states(np.array([big], dtype=np.uint64))[0]
    assert seed_states([big - 1, 0])[0] != seed_states([big, 0])[0]
    with pytest.raises(ValueError, match="2\\*\\*64"):
        leg_seed(2**64, 0)


CAMPAIGN = """name = "edit"
seeds = 1
[[missions]]
map = "line.toml"
start = "A"
goal = "C"
[grid]
max_turn_deg = [5, 7.5]
mode = ["kinematic"]
"""
LINE = """name = "line"
nodes = [ {{ name = "A", x = 0.0, y = 0.0 }}, {{ name = "B", x = {bx}, y = 0.0 }}, {{ name = "C", x = 2.0, y = 0.0 }} ]
[[edges]]
id = "T1"
start = "A"
end = "B"
forward_weight = 1.0
backward_weight = 1.0
[[edges]]
id = "T2"
start = "B"
end = "C"
forward_weight = 1.0
backward_weight = 1.0
"""


@pytest.fixture
def campaign(tmp_path):
    pytest.importorskip("pyarrow", reason="the sweep extra is part of the test extra")
    (tmp_path / "line.toml").write_text(LINE.format(bx=1.0))
    (tmp_path / "c.toml").write_text(CAMPAIGN)
    return tmp_path


def test_a_mixed_integer_and_decimal_axis_runs_and_assembles(campaign):
    res = json.loads(run_cli("sweep", campaign / "c.toml", "--out", campaign / "out", "--json", rc=0).stdout)
    assert res["ran"] == 2 and res["failed"] == 0
    import pyarrow.parquet as pq

    assert pq.read_table(campaign / "out" / "runs.parquet").column("max_turn_deg").to_pylist() == [5.0, 7.5]


@pytest.mark.slow
def test_an_edited_map_reuses_nothing_and_a_damaged_part_runs_again(campaign):
    out = campaign / "out"
    run_cli("sweep", campaign / "c.toml", "--out", out, rc=0)
    part = sorted((out / "parts").glob("*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:100])  # a copy cut short
    p = run_cli("sweep", campaign / "c.toml", "--out", out, "--json", rc=0)
    assert json.loads(p.stdout)["ran"] == 1 and "damaged" in p.stderr and part.name in p.stderr
    (campaign / "line.toml").write_text(LINE.format(bx=1.2))
    # runs on the edited map are other runs: every one is made again, and the log says why
    p = run_cli("sweep", campaign / "c.toml", "--out", out, "--json", rc=0)
    assert json.loads(p.stdout)["ran"] == 2 and json.loads(p.stdout)["skipped"] == 0
    assert "map:" in p.stderr and "line.toml" in p.stderr and "changed" in p.stderr
    assert json.loads(run_cli("sweep", campaign / "c.toml", "--out", out, "--force", "--json", rc=0).stdout)["ran"] == 2


def test_a_sweep_refuses_a_folder_that_is_not_a_sweeps(campaign):
    (campaign / "mine").mkdir()
    (campaign / "mine" / "notes.txt").write_text("keep")
    p = run_cli("sweep", campaign / "c.toml", "--out", campaign / "mine", rc=1)
    assert "not a sweep's" in p.stderr and sorted(p.name for p in (campaign / "mine").iterdir()) == ["notes.txt"]


@pytest.mark.parametrize(
    "grid, needle",
    [
        ({"k_r": [5, 5.0]}, "repeated"),
        (
            {
                "k_r": [float(k) for k in range(1, 1001)],
                "tau_m": [0.01 * k for k in range(1, 1001)],
                "spacing_m": [0.01 * k for k in range(1, 1001)],
            },
            "1,000,000,000 cells",
        ),
        ({"weights": [[1e-320, 0]]}, "0.001"),
    ],
)
def test_bad_grids_are_refused_at_once(grid, needle):
    doc = {"missions": [{"map": "office", "start": "M'", "goal": "B"}], "grid": grid}
    with pytest.raises(CampaignError, match=needle):
        parse_campaign(doc)


def test_numbers_too_long_to_read_are_named_with_their_file(tmp_path):
    long = "1" * 5001
    for name, text in (
        ("m.toml", f'name = "m"\nv = {long}\n'),
        ("m.json", f'{{"v": {long}}}'),
        ("m.yaml", f"name: m\nv: {long}\n"),
    ):
        (tmp_path / name).write_text(text)
        with pytest.raises(MapFileError, match=f"{name}.*4 300 digits|{name}.*too long"):
            load_map(tmp_path / name)
    (tmp_path / "c.toml").write_text(f"seeds = {long}\n")
    with pytest.raises(CampaignError, match="too long"):
        load_campaign(tmp_path / "c.toml")


def _two_maps_named_alike(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(LINE.format(bx=1.0))
    b.write_text(LINE.format(bx=1.5))
    return load_map(a), load_map(b)


def test_two_maps_with_one_name_keep_two_route_tables(tmp_path):
    from topotrack.planning.memory import plan

    ma, mb = _two_maps_named_alike(tmp_path)
    assert ma.name == mb.name and ma.fingerprint != mb.fingerprint
    mem_path = tmp_path / "mem.sqlite3"
    with RouteMemory(mem_path) as mem:
        for _ in range(TABLE_SIZE + 2):
            for s, g in (("A", "B"), ("B", "C"), ("A", "C"), ("C", "A"), ("B", "A"), ("C", "B")):
                plan(ma, s, g, memory=mem)
        plan(mb, "A", "C", memory=mem)
        rows = mem.table()
    theirs = [r for r in rows if r["fingerprint"] == mb.fingerprint]
    assert len(theirs) == 1 and theirs[0]["in_table"]  # not a candidate behind the other map's ten


def test_memory_show_only_reads_and_in_memory_databases_are_refused(tmp_path):
    path = tmp_path / "no" / "such" / "memory.sqlite3"
    p = run_cli("memory", "show", "--memory", path, "--json", rc=0)
    assert json.loads(p.stdout)["routes"] == [] and not (tmp_path / "no").exists()
    with pytest.raises(RouteMemoryError, match="in-memory"):
        RouteMemory(":memory:")
    p = run_cli("plan", "factory", "B", "K", "--memory", ":memory:", rc=1)
    assert "in-memory" in p.stderr and p.stdout == ""


def _nav2(meta, crs=None):
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"id": 0, "metadata": meta},
                "geometry": {"type": "Point", "coordinates": [0, 0]},
            },
            {"type": "Feature", "properties": {"id": 1}, "geometry": {"type": "Point", "coordinates": [1, 0]}},
            {
                "type": "Feature",
                "properties": {"id": 2, "startid": 0, "endid": 1, "metadata": meta},
                "geometry": {"type": "MultiLineString", "coordinates": [[[0, 0], [1, 0]]]},
            },
        ],
    }
    if crs:
        doc["crs"] = {"type": "name", "properties": {"name": crs}}
    return doc


@pytest.mark.parametrize(
    "meta, needle", [(["a"], "metadata must be an object"), ({"name": 7}, "metadata.name must be")]
)
def test_nav2_oddities_are_said_not_read_silently(meta, needle):
    notes = []
    geojson_to_dict(_nav2(meta), "g.geojson", notes)
    assert any(needle in n.message for n in notes)


@pytest.mark.parametrize("crs", ["urn:ogc:def:crs:OGC:1.3:CRS84", "EPSG:4326", "urn:ogc:def:crs:EPSG::4326"])
def test_a_longitude_latitude_file_is_not_read_as_metres(crs):
    with pytest.raises(MapValidationError, match="degrees"):
        geojson_to_dict(_nav2({}, crs), "g.geojson", [])
    geojson_to_dict(_nav2({}, "urn:ogc:def:crs:EPSG::3857"), "g.geojson", [])  # what Nav2 writes


@pytest.mark.parametrize(
    "args, needle",
    [
        (["run", "office", "M'", "B", "--weights", "1e-320,0"], "0.001"),
        (["reproduce", "--only", "", "--out", "r"], "no experiment"),
        (["view", "--host", "", "--no-browser"], "every interface"),
    ],
)
def test_small_slips_are_refused(tmp_path, args, needle):
    p = run_cli(*args, cwd=tmp_path)
    assert p.returncode in (1, 2) and needle in p.stderr and list(tmp_path.iterdir()) == []
