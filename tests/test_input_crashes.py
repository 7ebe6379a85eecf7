"""Hostile map files give one clear error line and exit 1 — never a traceback, a hang or markup.

Regression tests for the crashes listed in issue #14 (deep nesting, integers beyond float range,
an ``extra`` that is not a table, a YAML alias bomb, names with rich markup).
"""

import json
import os
import re

import pytest

from topotrack.errors import MapFileError, MapValidationError
from topotrack.maps import load_map

from _cli import run_cli

TWO_NODES = """name = "{name}"
{extra}nodes = [ {{ name = "{a}", x = 0.0, y = 0.0 }}, {{ name = "K", x = {x}, y = 0.0 }} ]
[[edges]]
id = "T1"
start = "{a}"
end = "K"
forward_weight = {w}
backward_weight = 1.0
"""


def _toml(tmp_path, name="m", a="B", x="1.0", w="1.0", extra=""):
    f = tmp_path / "m.toml"
    f.write_text(TWO_NODES.format(name=name, a=a, x=x, w=w, extra=extra))
    return f


def _cli(*args, cwd=None):
    """The command with no route memory of the user's (the runs here must not read or write one)."""
    return run_cli(*args, cwd=cwd, timeout=120, env={**os.environ, "TOPOTRACK_MEMORY": os.devnull})


@pytest.mark.parametrize("suffix", [".json", ".toml", ".yaml"])
def test_nesting_deeper_than_the_parser_can_go_is_a_clear_error(tmp_path, suffix):
    f = tmp_path / f"deep{suffix}"
    deep = "[" * 100_000 + "]" * 100_000
    f.write_text(
        deep
        if suffix == ".json"
        else f"name = 1\nnodes = {deep}\n"
        if suffix == ".toml"
        else f"name: d\nnodes: {deep}\n"
    )
    with pytest.raises(MapFileError, match="nested too deeply"):
        load_map(f)
    p = _cli("map", "validate", f)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines() == [f"error: {f}: nested too deeply to read; a map is a few levels deep"]


def test_integers_beyond_float_range_are_refused_by_name(tmp_path):
    huge = "1" + "0" * 400
    with pytest.raises(MapValidationError) as err:
        load_map(_toml(tmp_path, x=huge, w=huge))
    text = "\n".join(str(p) for p in err.value.problems)
    assert "node 'K': x must be within float range" in text
    assert "edge T1: forward_weight must be within float range" in text
    assert len(text) < 2000  # the 400-digit value is shown cut short


@pytest.mark.parametrize("where", ["map", "node", "edge"])
def test_an_extra_that_is_not_a_table_is_refused(tmp_path, where):
    f = tmp_path / "m.yaml"
    data = {
        "name": "m",
        "nodes": [{"name": "B", "x": 0.0, "y": 0.0}, {"name": "K", "x": 1.0, "y": 0.0}],
        "edges": [{"id": "T1", "start": "B", "end": "K", "forward_weight": 1.0, "backward_weight": 1.0}],
    }
    target = {"map": data, "node": data["nodes"][1], "edge": data["edges"][0]}[where]
    target["extra"] = 5
    f.write_text(json.dumps(data))  # JSON is YAML
    with pytest.raises(MapValidationError, match=r"extra must be a table \[got 5\]"):
        load_map(f)


def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path):
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x"]']
    for prev, k in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{k}: &{k} [" + ",".join([f"*{prev}"] * 9) + "]")
    lines += ["name: *i", "nodes: []", "edges: []"]
    f = tmp_path / "bomb.yaml"
    f.write_text("\n".join(lines) + "\n")
    assert f.stat().st_size < 400  # 9**9 strings in all
    p = _cli("map", "validate", f)  # the subprocess timeout catches a hang (it ran 40 s, then MemoryError)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert "holds far more items than its text spells out" in p.stderr


def test_yaml_anchors_without_blow_up_still_load(tmp_path):
    f = tmp_path / "anchors.yaml"
    f.write_text(
        "name: anchors\nnodes:\n  - &a {name: A, x: 0.0, y: 0.0}\n  - {name: B, x: 1.0, y: 0.0}\n"
        "edges:\n  - {id: T1, start: A, end: B, forward_weight: 1.0, backward_weight: 1.0}\n"
    )
    assert load_map(f).node("A").x == 0.0


@pytest.mark.parametrize(
    "command",
    [("plan", "{f}", "[bold]B", "K", "--no-memory"), ("trajectory", "{f}", "[bold]B", "K"), ("map", "show", "{f}")],
)
def test_names_with_markup_print_as_written(tmp_path, command):
    f = _toml(tmp_path, name="[/x]", a="[bold]B")
    p = _cli(*[c.format(f=f) for c in command], cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr
    assert "[/x]" in p.stdout + p.stderr
    if command[0] != "map":
        assert "[bold]B" in p.stdout
    else:  # the drawing is named after the map, made a safe file name in the current folder
        assert (tmp_path / "x.png").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("map", "show", "factory", "--png", "{tmp}"), "is a folder; give a file name"),
        (("map", "show", "factory", "--png", "{tmp}/afile/sub/x.png"), "{tmp}/afile is a file, not a folder"),
        (("map", "show", "factory", "--png", "{tmp}/afile/x.png"), "{tmp}/afile is a file, not a folder"),
        (("map", "export", "factory", "--toml", "{tmp}"), "is a folder; give a file name"),
        (("trajectory", "factory", "B", "K", "--png", "{tmp}/afile/x.png"), "is a file, not a folder"),
        (("reproduce", "--quick", "--only", "calibration", "--out", "{tmp}/afile"), "is a file, not a folder"),
        (("reproduce", "--quick", "--noise-hold", "1e308", "--out", "{tmp}/r"), "noise_hold_s must be at most"),
    ],
)
def test_outputs_that_cannot_be_written_are_refused_before_any_work(tmp_path, args, message):
    (tmp_path / "afile").write_text("x")
    p = _cli(*[a.format(tmp=tmp_path) for a in args])
    assert p.returncode == 1 and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("error: ")
    assert message.format(tmp=tmp_path) in p.stderr
    assert sorted(f.name for f in tmp_path.iterdir()) == ["afile"]  # nothing written


def test_a_transport_with_an_unwritable_drawing_does_not_count_the_trip(tmp_path):
    memory = tmp_path / "memory.sqlite3"
    (tmp_path / "afile").write_text("x")
    p = _cli("run", "factory", "B", "K", "--memory", memory, "--png", tmp_path / "afile" / "x.png")
    assert p.returncode == 1 and "is a file, not a folder" in p.stderr
    assert not memory.exists()


def test_map_warnings_print_as_lines_like_map_validate(tmp_path):
    f = tmp_path / "iso.toml"
    f.write_text(
        TWO_NODES.format(name="iso", a="B", x="1.0", w="1.0", extra="").replace(
            '{ name = "K", x = 1.0, y = 0.0 } ]', '{ name = "K", x = 1.0, y = 0.0 }, { name = "C", x = 5.0, y = 5.0 } ]'
        )
    )
    p = _cli("plan", f, "B", "K", "--no-memory")
    assert p.returncode == 0, p.stderr
    assert p.stderr.strip().splitlines() == [f"warning: {f}: node 'C': no edge reaches this node"]


def test_map_show_png_names_the_file_it_wrote(tmp_path):
    p = _cli("map", "show", "factory", "--png", tmp_path / "new" / "drawing")
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == str(tmp_path / "new" / "drawing.png")
    assert (tmp_path / "new" / "drawing.png").exists()


def test_an_unknown_avoided_edge_is_refused_even_when_the_memory_has_the_trip(tmp_path):
    memory = tmp_path / "memory.sqlite3"
    for _ in range(2):
        p = _cli("plan", "factory", "B", "K", "--memory", memory)
        assert p.returncode == 0, p.stderr
    p = _cli("plan", "factory", "B", "K", "--memory", memory, "--avoid", "T99")
    assert p.returncode == 1 and "T99" in p.stderr and "Traceback" not in p.stderr


@pytest.mark.parametrize("weights", ["0,0", "1e308,1e308", "nan,0.2", "-0.1,1"])
def test_free_path_weights_outside_the_thesis_range_are_refused(weights):
    p = _cli("run", "factory", "B", "K", "--no-memory", "--weights", weights, "--json")
    assert p.returncode == 2 and "--weights" in p.stderr and "Traceback" not in p.stderr
    assert p.stdout == ""


@pytest.mark.parametrize(
    ("x", "w", "message"),
    [
        ("1.0", "1e308", "forward_weight must be within ±1e+09"),
        ("1e300", "1.0", "x must be within ±1e+06 m"),
        ("1e-300", "1.0", "a step shorter than 1 µm"),
    ],
)
def test_maps_out_of_the_declared_range_are_refused_by_name(tmp_path, x, w, message):
    with pytest.raises(MapValidationError, match=re.escape(message)):
        load_map(_toml(tmp_path, x=x, w=w))


def test_a_map_at_the_edge_of_the_range_loads(tmp_path):
    assert load_map(_toml(tmp_path, x="1e6", w="1e9")).edge("T1").forward_weight == 1e9


def test_the_work_of_a_command_is_bounded(tmp_path):
    f = _toml(tmp_path, x="1e6")  # a 1000 km edge
    p = _cli("trajectory", f, "B", "K", "--precision", "dense")
    assert p.returncode == 1 and "would be 2e+07 points (at most 1,000,000)" in p.stderr, p.stderr
    p = _cli("trajectory", "factory", "B", "K", "--precision", "dense", "--spacing", "1e-7")
    assert p.returncode == 1 and "use a larger spacing" in p.stderr, p.stderr
    p = _cli("run", f, "B", "K", "--no-memory")
    assert p.returncode == 1 and "at most 20,000,000" in p.stderr and "Traceback" not in p.stderr, p.stderr


def _calibration_csv(tmp_path, rows):
    f = tmp_path / "cal.csv"
    f.write_text("delta_s_mm,delta_m\n" + "".join(f"{a},{b}\n" for a, b in rows))
    return f


TABLE = [
    (10 - k, v)
    for k, v in enumerate([49, 48, 47, 44, 37, 35, 27, 19, 7.2, 3.7, 1, -5, -8, -14, -19, -26, -34, -39, -41, -42, -43])
]


@pytest.mark.parametrize(
    ("rows", "extra", "message"),
    [
        ([(s, 0.0) for s, _ in TABLE], (), "must vary"),
        (TABLE, ("--degree", "15"), "monotone"),
        ([(k * 1e-3, k / 10) for k in range(2500)], (), "at most 2000 points"),
        ([(-10, -1e200), (0, 0.0), (10, 1e200)], ("--degree", "3"), "8-bit readings"),  # overflowed the fit's powers
        ([(-1e5, -40), (0, 0.0), (10, 40)], (), "a line sensor can see"),
    ],
)
def test_calibration_data_that_cannot_give_a_calibration_is_refused(tmp_path, rows, extra, message):
    out = tmp_path / "bot.toml"
    out.write_text("# the old profile\n")
    p = _cli("calibrate", _calibration_csv(tmp_path, rows), *extra, "--out", out, "--json")
    assert p.returncode == 1 and message in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert p.stdout == ""
    assert out.read_text() == "# the old profile\n"  # a failed run leaves --out as it was
    assert sorted(f.name for f in tmp_path.iterdir()) == ["bot.toml", "cal.csv"]


def test_zig_zag_calibration_data_is_warned_about(tmp_path):
    rows = [(s, (-1) ** k * 10.0 * k) for k, (s, _) in enumerate(TABLE)]
    p = _cli("calibrate", _calibration_csv(tmp_path, rows), "--out", tmp_path / "bot.toml", "--json")
    assert "warning:" in p.stderr and "not monotone in ΔS" in p.stderr, p.stderr


def test_the_thesis_table_still_calibrates(tmp_path):
    out = tmp_path / "bot.toml"
    p = _cli("calibrate", _calibration_csv(tmp_path, TABLE), "--out", out, "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["degree"] == 9 and "[line_calibration]" in out.read_text()
    assert "warning" not in p.stderr


def test_a_key_repeated_in_a_json_object_is_refused_not_silently_dropped(tmp_path):
    """JSON readers keep the last of two equal keys; an edited cost written twice would be half lost."""
    from topotrack.maps import load_map

    f = tmp_path / "dup.geojson"
    f.write_text(
        '{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {"type": "Point", '
        '"coordinates": [0, 0]}, "properties": {"id": 1, "cost": 2.0, "cost": 5.0}}]}'
    )
    with pytest.raises(MapFileError, match=r"key 'cost' appears twice in one JSON object \(values 2.0 and 5.0\)"):
        load_map(f)
    p = _cli("map", "validate", f)
    assert p.returncode == 1 and "appears twice" in p.stderr and "Traceback" not in p.stderr
