"""The installed ``topotrack`` command, run as a user runs it."""

import json
import os
import subprocess

import pytest

from topotrack.maps import load_map

from _cli import EXE, run_cli


def run(*args, check_rc=0, env=None):
    return run_cli(*args, rc=check_rc, env={**os.environ, **(env or {})})


def test_console_script_is_installed():
    assert EXE.exists()
    assert run("--version").stdout.startswith("topotrack ")


def test_maps_json():
    out = json.loads(run("maps", "--json").stdout)
    assert [(m["name"], m["kind"], m["nodes"], m["edges"]) for m in out["maps"]] == [
        ("factory", "environment", 13, 16),
        ("office", "environment", 47, 50),
        ("piping", "environment", 21, 25),
        ("straight", "test track", 2, 1),
        ("curve", "test track", 2, 1),
        ("composite", "test track", 6, 5),
        ("desk", "table", 5, 6),
    ]


def test_plan_json_contract(tmp_path):
    p = run("plan", "factory", "B", "K", "--json", "--memory", tmp_path / "m.sqlite3")
    out = json.loads(p.stdout)
    assert list(out) == ["map", "start", "goal", "nodes", "edges", "cost", "from_memory"]
    assert out == {
        "map": "factory",
        "start": "B",
        "goal": "K",
        "nodes": ["B", "C", "M", "J", "K"],
        "edges": [
            {"id": "T2", "reversed": False, "nav2_id": 15},
            {"id": "T3", "reversed": False, "nav2_id": 17},
            {"id": "T13", "reversed": False, "nav2_id": 37},
            {"id": "T14", "reversed": False, "nav2_id": 39},
        ],
        "cost": pytest.approx(4.25485),
        "from_memory": False,
    }
    again = json.loads(run("plan", "factory", "B", "K", "--json", "--memory", tmp_path / "m.sqlite3").stdout)
    assert again["from_memory"] is True and again["nodes"] == out["nodes"]
    shown = json.loads(run("memory", "show", "factory", "--json", "--memory", tmp_path / "m.sqlite3").stdout)
    assert shown["routes"][0]["total_uses"] == 2


def test_plan_avoid_tie_break_and_no_memory(tmp_path):
    out = json.loads(run("plan", "piping", "Q", "H", "--tie-break", "thesis", "--no-memory", "--json").stdout)
    assert out["nodes"] == ["Q", "O", "P", "N", "F", "H"]
    out = json.loads(run("plan", "factory", "B", "K", "--avoid", "T13", "--no-memory", "--json").stdout)
    assert "T13" not in [e["id"] for e in out["edges"]]
    assert not (tmp_path / "route_memory.sqlite3").exists()


def test_plan_errors_are_one_clear_line():
    p = run("plan", "office", "B", "A6", "--no-memory", check_rc=1)
    assert "map 'office' has no node 'A6'; did you mean" in p.stderr and p.stdout == ""
    p = run("plan", "factory", "B", "K", "--avoid", "T13,T16", "--no-memory", check_rc=1)
    assert "no route from 'B' to 'K' with edges T13, T16 blocked" in p.stderr
    p = run("plan", "factory", "B", "K", "--tie-break", "first", check_rc=2)
    assert "--tie-break" in p.stderr
    p = run("plan", "nowhere.toml", "B", "K", check_rc=1)
    assert "nowhere.toml: no such map file" in p.stderr


def test_validate_prints_every_problem_and_exits_1(data_dir):
    p = run("map", "validate", data_dir / "printed" / "piping.toml", check_rc=1)
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 7 and all(line.startswith("error: ") for line in lines)
    assert "7 error(s)" in p.stderr
    ok = run("map", "validate", "factory")
    assert ok.stdout == "" and "0 error(s), 0 warning(s)" in ok.stderr


def test_validate_shows_warnings_but_exits_0(tmp_path):
    f = tmp_path / "m.yaml"
    f.write_text(
        "name: m\nnodes:\n- {name: A, x: 0, y: 0}\n- {name: B, x: 1, y: 0}\n- {name: C, x: 5, y: 5}\n"
        "edges:\n- {id: T1, start: A, end: B, forward_weight: 1, backward_weight: 1}\n"
    )
    p = run("map", "validate", f)
    assert p.stdout.strip() == f"warning: {f}: node 'C': no edge reaches this node"


def test_show_writes_a_png(tmp_path):
    out = tmp_path / "f.png"
    p = run("map", "show", "factory", "--png", out)
    assert p.stdout.strip() == str(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_export_every_format_and_load_back(tmp_path):
    g, y, t = tmp_path / "f.geojson", tmp_path / "f.yaml", tmp_path / "f.toml"
    run("map", "export", "office", "--geojson", g, "--yaml", y, "--toml", t)
    office = load_map("office")
    for f in (g, y, t):
        assert load_map(f) == office, f
    run("plan", g, "M'", "B", "--no-memory", "--json")
    run("map", "export", "office", check_rc=2)


def test_trajectory_json_lands_on_every_waypoint(tmp_path):
    import math

    png = tmp_path / "t.png"
    out = json.loads(run("trajectory", "factory", "B", "K", "--precision", "high", "--png", png, "--json").stdout)
    assert list(out) == ["wheel_base_m", "start_pose", "waypoints", "segments", "length_m", "duration_s"]
    assert png.read_bytes()[:4] == b"\x89PNG"
    x, y, th = out["start_pose"]
    l = out["wheel_base_m"]
    reached = [out["waypoints"][0]]
    for s in out["segments"]:  # the unicycle model integrated exactly, as a user of this output would
        v, w, T = (s["v_left"] + s["v_right"]) / 2, (s["v_right"] - s["v_left"]) / l, s["duration_s"]
        if s["radius_m"] is None:
            x, y = x + v * T * math.cos(th), y + v * T * math.sin(th)
        elif abs(w) > 0 and s["radius_m"] != 0.0:
            R = v / w
            x, y = x + R * (math.sin(th + w * T) - math.sin(th)), y - R * (math.cos(th + w * T) - math.cos(th))
        th += w * T
        if s["radius_m"] != 0.0:
            reached.append([x, y])
    for (ax, ay), (wx, wy) in zip(reached, out["waypoints"]):
        assert math.hypot(ax - wx, ay - wy) < 1e-6


def test_trajectory_text_and_rotate(tmp_path):
    p = run("trajectory", "factory", "C", "J", "--rotate")
    assert "rotate" in p.stdout and "C -> J via C - M - J" in p.stdout
    run("trajectory", "factory", "C", "J", "--precision", "fine", check_rc=2)


def test_trajectory_speed_law_of_the_code_rotates_slower():
    """Annex F.2's law turns the wheels at 0.01 m/s in a rotation, the text's eq. 3.11 at 0.05 m/s."""
    plans = {
        law: json.loads(run("trajectory", "office", "M'", "B", "--rotate", "--speed-law", law, "--json").stdout)
        for law in ("text", "code")
    }
    rot = {law: [s for s in p["segments"] if s["kind"] == "rotate"] for law, p in plans.items()}
    assert rot["text"] and len(rot["text"]) == len(rot["code"])
    assert {abs(s["v_left"]) for s in rot["code"]} == {0.01} and {abs(s["v_left"]) for s in rot["text"]} == {0.05}
    assert plans["code"]["duration_s"] > plans["text"]["duration_s"]
    p = run("trajectory", "office", "M'", "B", "--speed-law", "matlab", check_rc=2)
    assert "--speed-law" in p.stderr and "text, code" in p.stderr


def test_run_json_contract_and_obstacles(tmp_path):
    out = json.loads(run("run", "factory", "B", "K", "--no-memory", "--json", "--obstacle", "T13@0.5").stdout)
    # the contract's keys first, in order; fields added since come after them
    assert list(out)[:9] == [
        "reached",
        "outcome",
        "route",
        "replans",
        "blocked",
        "time_s",
        "distance_m",
        "max_error_m",
        "rms_error_m",
    ]
    assert list(out)[9:] == ["turn_errors_deg", "max_turn_error_deg", "eq41_error_m", "lateral_rms_m", "edges"]
    # the edges between the route's nodes (the back-off from T13 is not one), with their Nav2 feature ids
    assert [e["id"] for e in out["edges"]] == ["T2", "T3", "T16", "T15"] and out["route"] == list("BCMLK")
    factory = load_map("factory")
    for e, a, b in zip(out["edges"], out["route"], out["route"][1:]):
        ends = (factory.edge(e["id"]).start, factory.edge(e["id"]).end)
        assert ends == ((b, a) if e["reversed"] else (a, b)) and isinstance(e["nav2_id"], int)
    assert out["eq41_error_m"] == out["rms_error_m"] < out["lateral_rms_m"] <= out["max_error_m"]
    assert out["reached"] is True and out["blocked"] == ["T13"] and out["replans"] == 1
    assert len(out["turn_errors_deg"]) >= 2 and out["max_turn_error_deg"] < 10  # C→M→J, back off, M→L→K
    out = json.loads(
        run(
            "run", "factory", "B", "K", "--no-memory", "--json", "--obstacle", "T13@0.5", "--obstacle", "T16@0.5"
        ).stdout
    )
    assert out["outcome"] == "no_route" and sorted(out["blocked"]) == ["T13", "T16"]
    p = run("run", "factory", "B", "K", "--obstacle", "T99@0.5", "--no-memory", check_rc=1)
    assert "no edge 'T99'" in p.stderr


@pytest.mark.slow
def test_inspect_with_png_and_gif(tmp_path):
    png, gif = tmp_path / "t.png", tmp_path / "t.gif"
    out = json.loads(run("inspect", "straight", "--tour", "S,E", "--png", png, "--gif", gif, "--json").stdout)
    assert out["reached"] and png.read_bytes()[:4] == b"\x89PNG" and gif.read_bytes()[:6] == b"GIF89a"


def test_calibrate_writes_a_profile_that_runs(tmp_path):
    from topotrack.execution.calibration import TABLE_4_1_DM, TABLE_4_1_DS_M

    csv_file = tmp_path / "mine.csv"
    csv_file.write_text(
        "delta_s_mm,delta_m\n" + "".join(f"{s * 1000:g},{m:g}\n" for s, m in zip(TABLE_4_1_DS_M, TABLE_4_1_DM))
    )
    prof = tmp_path / "asuro-mine.toml"
    out = json.loads(run("calibrate", csv_file, "--degree", "3", "--out", prof, "--json").stdout)
    assert out["degree"] == 3 and len(out["coefficients"]) == 4 and out["rms_residual_mm"] < 1.0
    assert "[line_calibration]" in prof.read_text()
    run("run", "straight", "S", "E", "--robot", prof, "--no-memory", "--json")
    bad = tmp_path / "bad.csv"
    bad.write_text("delta_s_mm,delta_m\n1,x\n")
    p = run("calibrate", bad, check_rc=1)
    assert "bad.csv: line 2: delta_m is not a number" in p.stderr


def test_error_messages_and_help_print_brackets_as_written():
    p = run("run", "factory", "B", "K", "--kr", "-1", "--no-memory", check_rc=2)  # refused at the door
    assert "expected a number in (0, 100] [got -1.0]" in p.stderr and "Traceback" not in p.stderr
    p = run("reproduce", "--only", "calibration", "--noise-hold", "0", "--out", "unused", check_rc=1)
    assert "positive number of seconds [got 0.0]" in p.stderr
    assert "Dense waypoint spacing [m]" in run("trajectory", "--help").stdout


def test_python_dash_m_topotrack_is_the_same_command():
    import sys

    p = subprocess.run(
        [sys.executable, "-m", "topotrack", "plan", "factory", "B", "K", "--no-memory", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout) == json.loads(run("plan", "factory", "B", "K", "--no-memory", "--json").stdout)


def test_run_avoid_closes_edges_for_the_route_and_its_replans():
    p = run("run", "factory", "B", "K", "--avoid", "T13", "--json")
    d = json.loads(p.stdout)
    assert d["reached"] and {"M", "J"} not in [set(pair) for pair in zip(d["route"], d["route"][1:])]
    bad = run("run", "factory", "B", "K", "--avoid", "T99", check_rc=1)
    assert "no edge 'T99'" in bad.stderr and bad.stdout == ""


def test_a_bare_name_is_the_built_in_even_with_a_file_of_that_name_here(tmp_path):
    (tmp_path / "asuro").mkdir()  # what an ASURO owner's folder holds
    (tmp_path / "factory").write_text("not a map")

    def here(*args, check_rc=0):
        p = run_cli(*args, timeout=120, cwd=tmp_path)
        assert p.returncode == check_rc, p.stderr
        return p

    assert "B - C - M - J - K" in here("trajectory", "factory", "B", "K", "--robot", "asuro").stdout
    assert "unknown map file type" in here("plan", "./factory", "B", "K", check_rc=1).stderr
    err = here("plan", "factori", "B", "K", check_rc=1).stderr
    assert "not a built-in map" in err and "did you mean 'factory'" in err
    (tmp_path / "office2").write_text("x")
    assert "give it as ./office2" in here("plan", "office2", "A", "B", check_rc=1).stderr


def test_compare_runs_each_value_on_the_same_seed_and_draws_them(tmp_path):
    p = run(
        "compare",
        "factory",
        "B",
        "K",
        "--kr",
        "2,20",
        "--faults",
        "light,severe",
        "--seed",
        "3",
        "--json",
        "--png",
        tmp_path / "c.png",
    )
    out = json.loads(p.stdout)
    assert list(out) == ["map", "start", "goal", "seed", "varied", "runs"] and out["varied"] == ["kr", "faults"]
    assert [r["label"] for r in out["runs"]] == [
        "K_R 2, faults light",
        "K_R 2, faults severe",
        "K_R 20, faults light",
        "K_R 20, faults severe",
    ]
    single = json.loads(
        run(
            "run", "factory", "B", "K", "--kr", "20", "--faults", "severe", "--seed", "3", "--no-memory", "--json"
        ).stdout
    )
    assert out["runs"][3]["max_error_m"] == single["max_error_m"] and out["runs"][3]["route"] == single["route"]
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    bad = run("compare", "factory", "B", "K", "--kr", "2,0", check_rc=2)
    assert "--kr" in bad.stderr and "(0, 100]" in bad.stderr
    many = run("compare", "factory", "B", "K", "--kr", "1,2,3,4,5", "--faults", "none,light,severe", check_rc=2)
    assert "15 combinations" in many.stderr
