"""`topotrack reproduce`: the quick run as a user runs it, determinism, and the pieces it is built from."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topotrack.experiments.report import json_ready
from topotrack.experiments.reproduce import FACTORY_TOUR, ReproduceConfig
from topotrack.maps import load_map
from topotrack.maps.shapes import corner_map
from topotrack.maps.track import TrackPath
from topotrack.missions import tour_route
from topotrack.planning.spread import allocate, rose_waypoints

from _cli import run_cli

REQUIRED = (
    "calibration",
    "aid-points",
    "aid-table",
    "routes",
    "transport",
    "inspection",
    "gain-sweep",
    "weight-sweep",
    "rose",
    "tours",
)


def _run(*args, cwd):
    return run_cli("reproduce", *args, timeout=600, cwd=cwd)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    here = tmp_path_factory.mktemp("reproduce")
    out = here / "report"
    p = _run("--quick", "--out", str(out), cwd=here)
    assert sorted(q.name for q in here.iterdir()) == ["report"]  # nothing written beside it
    assert p.returncode == 0, p.stderr
    return out, p


@pytest.mark.slow
def test_quick_run_writes_every_experiment_with_results(quick_run):
    out, p = quick_run
    assert p.stdout.strip() == str(out / "report.md")  # stdout: the report's path; progress went to stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["software"]["name"] == "topotrack" and doc["software"]["version"]
    assert doc["config"]["seeds"] == [1, 2, 3, 4] and doc["config"]["quick"] is True
    for name in REQUIRED:
        exp = doc["experiments"][name]
        assert exp["results"], name
        assert exp["findings"], name
        for f in exp["findings"]:
            assert set(f) == {"thesis", "measured", "agree", "rule", "rule_summary", "why", "rules", "panels"}
            assert f["agree"] in ("yes", "partly", "no", "n/a")
            assert f["measured"] and f["rule"] and f["rule_summary"]
            # a verdict names the parts that decided it; n/a says why there is none
            assert f["rule"].startswith(("no verdict: ", "too few seeds: ")) == (f["agree"] == "n/a"), f
            if f["agree"] != "n/a":
                assert f"→ {f['agree']}" in f["rule"] and " parts hold" in f["rule_summary"]
            # four seeds cannot reject: no claim decided by a significance rule gets a verdict
            if set(f["rules"]) & {"best", "better"}:
                assert f["agree"] == "n/a" and f["rule_summary"] == "n/a (too few seeds)", f
        assert exp["parameters"] is not None
        for fig in exp["figures"]:
            assert (out / fig).stat().st_size > 10_000, fig
    assert sum(doc["agreement"].values()) == sum(len(e["findings"]) for e in doc["experiments"].values())
    assert doc["standard"]["alpha"] == 0.05 and doc["standard"]["on_line_m"] == 0.01 and doc["standard"]["rules"]
    assert doc["standard"]["indicative"] is True and doc["standard"]["min_seeds"] == 5
    assert "**A quick run: its verdicts are indicative.**" in (out / "report.md").read_text()


@pytest.mark.slow
def test_quick_run_lists_the_behaviours_each_mode_had_on(quick_run):
    out, _ = quick_run
    doc = json.loads((out / "results.json").read_text())["experiments"]
    ours = {"close_rotations", "approach", "recovery"}
    for name, exp in doc.items():
        on = exp["behaviours"]
        assert isinstance(on, dict), name
        # every mode that stands for the thesis runs the thesis' controller: none of our behaviours
        for mode in ("idealised", "realistic", "thesis"):
            assert on.get(mode, []) == [], (name, mode)
    for name in ("transport", "inspection"):
        assert set(doc[name]["behaviours"]) == {"idealised", "realistic", "missions"}
        assert set(doc[name]["behaviours"]["missions"]) == ours
        for case in doc[name]["results"].values():  # the missions beside the thesis' controller, every variant
            for variant in (v for k, v in case.items() if isinstance(v, dict) and "realistic" in v):
                assert {"realistic", "missions"} <= set(variant)
    assert doc["calibration"]["behaviours"] == {} and doc["tours"]["behaviours"]["missions"]


@pytest.mark.slow
def test_quick_run_has_the_thesis_settings_and_the_fault_scales(quick_run):
    out, _ = quick_run
    doc = json.loads((out / "results.json").read_text())["experiments"]
    tr = doc["transport"]
    assert tr["parameters"]["aid_tau_m"] == [0.01, 0.1]
    for case in tr["results"].values():  # both aid-point distances, at both precisions
        assert {"low", "high", "low@0.01", "high@0.01"} <= set(case)
    sens = doc["sensitivity"]["results"]
    for x in ("0.005", "0.01", "0.1", "1"):
        entry = sens[f"fault_scale={x}"]
        assert set(entry) == {"idealised", "realistic"}
        assert len(entry["idealised"]["claims"]) == 5
    # the open-loop drift scales with the faults: the fault-unit question in numbers
    drift = [
        sens[f"fault_scale={x}"]["idealised"]["open_loop_straight_severe_max_error_m"]["median"]
        for x in ("0.005", "0.1", "1")
    ]
    assert drift == sorted(drift) and drift[-1] > 50 * drift[0]
    # the timing claims under both speed laws
    aid = doc["aid-points"]["results"]["90deg/rotate"]
    assert aid["idealised_code_speed_law"]["time_s"] > aid["idealised"]["time_s"]


@pytest.mark.slow
def test_quick_run_numbers_are_physical(quick_run):
    out, _ = quick_run
    doc = json.loads((out / "results.json").read_text())["experiments"]
    # Fig. 4.9, computed with the thesis' tie-break
    assert doc["routes"]["results"]["fig_4_9"]["B-U"]["edges"] == ["T2", "T9", "-T7", "T22", "T25"]
    assert doc["routes"]["results"]["all_pairs"]["office"]["max_cost_difference_vs_scipy"] < 1e-9
    # aid points: the cut of the corner grows with tau, rotating in place follows the corner
    aid = doc["aid-points"]["results"]
    errs = [aid[f"90deg/tau={k}l"]["idealised"]["max_error_m"] for k in (1, 2, 3)]
    assert errs == sorted(errs) and aid["90deg/rotate"]["idealised"]["max_error_m"] < 0.002
    # open loop under the severe fault's constant bias drifts far off the straight
    ws = doc["weight-sweep"]["results"]["idealised/straight"]["severe"]["values"]["1"]
    assert ws["max_error_m"]["median"] > 0.1 and ws["on_track"] == 0.0
    # the calibration is the cross-validated fit of Table 4.1
    assert doc["calibration"]["results"]["rms_residual_m"] < 0.0005


@pytest.mark.slow
def test_quick_run_report_and_csvs(quick_run):
    out, _ = quick_run
    report = (out / "report.md").read_text()
    doc = json.loads((out / "results.json").read_text())
    for exp in doc["experiments"].values():
        assert f"## {exp['title']}" in report
        for fig in exp["figures"]:
            assert f"]({fig})" in report
        for name in exp["csv"]:
            with (out / name).open() as f:
                rows = list(csv.DictReader(f))
            assert rows, name
    assert "| thesis found | we measured | agree? | rule |" in report
    assert "## How a verdict is decided" in report
    for sweep in ("gain_sweep.csv", "weight_sweep.csv"):
        with (out / sweep).open() as f:
            rows = list(csv.DictReader(f))
        assert {"seed", "max_error_m", "rms_error_m", "mode", "faults"} <= set(rows[0])
        assert {r["seed"] for r in rows} == {"1", "2", "3", "4"}


@pytest.mark.slow
def test_quick_run_tours_cover_every_edge_at_their_cost_and_are_driven(quick_run):
    out, _ = quick_run
    res = json.loads((out / "results.json").read_text())["experiments"]["tours"]["results"]
    assert set(res) == {"factory", "factory (thesis, by hand)", "office", "piping"}
    for label, case in res.items():
        m = load_map(label.split()[0])
        # checked here from the map alone: a connected closed walk over every edge, its cost each way's weight
        assert case["nodes"][0] == case["nodes"][-1] and len(case["nodes"]) == len(case["edges"]) + 1
        cost = 0.0
        for a, b, e in zip(case["nodes"], case["nodes"][1:], case["edges"]):
            edge = m.edge(e["id"])
            assert (edge.end, edge.start) == (a, b) if e["reversed"] else (edge.start, edge.end) == (a, b)
            cost += edge.backward_weight if e["reversed"] else edge.forward_weight
        assert {e["id"] for e in case["edges"]} == {e.id for e in m.edges} and case["uncovered"] == []
        assert case["cost"] == pytest.approx(cost, abs=1e-9)
        assert case["driven"]["light"]["outcomes"] == ["done"], label  # half turns at dead ends included
    for name in ("factory", "office", "piping"):
        assert res[name]["optimal"] and res[name]["cost"] == pytest.approx(res[name]["lower_bound"], abs=1e-6)
    assert res["office"]["turn_backs"] > 0 and res["piping"]["turn_backs"] > 0
    assert res["factory"]["cost"] < res["factory (thesis, by hand)"]["cost"]
    assert res["factory"]["nodes"][0] == FACTORY_TOUR[0]


@pytest.mark.slow
def test_same_seeds_same_results_serial_or_in_workers(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    only = "calibration,routes,gain-sweep"
    pa = _run("--quick", "--seeds", "2", "--only", only, "--out", str(a), cwd=tmp_path)
    pb = _run("--quick", "--seeds", "2", "--only", only, "--workers", "2", "--out", str(b), cwd=tmp_path)
    assert pa.returncode == 0, pa.stderr
    assert pb.returncode == 0, pb.stderr
    ja, jb = (json.loads((d / "results.json").read_text()) for d in (a, b))
    assert list(ja["experiments"]) == ["calibration", "routes", "gain-sweep"]
    for name in ja["experiments"]:  # wall times aside (under "timing", and the routes' own wall_s)
        ra, rb = ja["experiments"][name], jb["experiments"][name]
        if name == "routes":
            for r in (ra, rb):
                for v in r["results"]["all_pairs"].values():
                    v.pop("wall_s")
        if name == "gain-sweep":
            for r in (ra, rb):
                for v in r["results"].values():
                    v.pop("wall_s")
        assert ra == rb, name
    assert (a / "gain_sweep.csv").read_text() == (b / "gain_sweep.csv").read_text()


def test_unknown_experiment_is_a_clear_error(tmp_path):
    p = _run("--only", "calibration,rosee", "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert p.returncode == 1
    assert "rosee" in p.stderr and "weight-sweep" in p.stderr
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "x").exists()


def test_config_refuses_no_seeds_or_repeats():
    with pytest.raises(ValueError, match="at least one seed"):
        ReproduceConfig(seeds=())
    with pytest.raises(ValueError, match="distinct"):
        ReproduceConfig(seeds=(1, 1))


@given(st.integers(0, 500), st.lists(st.floats(0.01, 10.0), min_size=1, max_size=20))
def test_allocate_splits_the_total_by_length(total, lengths):
    k = allocate(total, np.array(lengths))
    assert k.sum() == total and (k >= 0).all()
    share = total * np.array(lengths) / sum(lengths)
    assert np.all(np.abs(k - share) < 1 + 1e-9)


_M = load_map("factory")
_ROUTE = tour_route(_M, FACTORY_TOUR)
_PATH = TrackPath.from_route(_M, _ROUTE)


@pytest.mark.slow
@settings(max_examples=40)
@given(st.integers(25, 300), st.sampled_from([None, 0.1, 0.2, 0.3]), st.booleans())
def test_rose_waypoints_have_the_count_asked_for_and_lie_on_the_track(n, aid, rotate):
    w = rose_waypoints(_M, _ROUTE, _PATH, n, aid, rotate and aid is None)
    assert len(w) == n
    s = [_PATH.locate(x, y)[0] for x, y in w.xy]
    for (x, y), sv in zip(w.xy, s):
        px, py = _PATH.point_at(sv)
        assert math.hypot(x - px, y - py) < 1e-3
    centre = [ns for ns, name in zip(_PATH.node_s, _PATH.nodes) if name == "M"]
    if aid is not None:
        assert "M" not in w.node and w.kind.count("aid") == 2 * len(centre)
        for c in centre:  # nothing but the two aid points within aid_m of the centre
            near = [k for k, sv in zip(w.kind, s) if abs(sv - c) < aid + 1e-6]
            assert near == ["aid", "aid"]
    else:
        assert w.node.count("M") == len(centre)
        assert sum(w.rotate) == (len(centre) if rotate else 0)


def test_rose_17_points_are_the_tour_nodes():
    w = rose_waypoints(_M, _ROUTE, _PATH, 17, None)
    assert list(w.node) == list(FACTORY_TOUR)


@pytest.mark.parametrize("turn", [90.0, 60.0])
def test_corner_map_turns_by_the_angle_asked(turn):
    m = corner_map(turn)
    a, b, c = (np.array(m.node(n).xy) for n in "ABC")
    h1, h2 = np.arctan2(*(b - a)[::-1]), np.arctan2(*(c - b)[::-1])
    assert math.degrees(h2 - h1) == pytest.approx(turn)


def test_json_ready_turns_numpy_and_nan_into_json():
    doc = json_ready({"a": np.float64(1.5), "b": [np.nan, np.int64(3)], "c": np.arange(2), 4: math.inf})
    assert doc == {"a": 1.5, "b": [None, 3], "c": [0, 1], "4": None}
    json.dumps(doc, allow_nan=False)


@pytest.mark.slow
def test_quick_without_out_never_replaces_the_full_report(tmp_path):
    full = tmp_path / "reproduce"
    full.mkdir()
    (full / "report.md").write_text("the full report\n")
    p = _run("--quick", "--only", "calibration", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert (full / "report.md").read_text() == "the full report\n" and sorted(q.name for q in full.iterdir()) == [
        "report.md"
    ]
    assert p.stdout.strip() == str(Path("reproduce-quick") / "report.md")
    assert (tmp_path / "reproduce-quick" / "results.json").is_file()


def test_table_4_5_is_one_cm_along_the_painted_track_with_its_misprints_named():
    from topotrack.experiments.table_4_5 import MATCH_M, TABLE_4_5, table_finding, table_rows

    rows = table_rows()
    track = {r["point"]: r for r in rows if r["rule"] == "track"}
    assert set(track) == set(TABLE_4_5)
    # every printed point is reproduced within the tolerance, by a named reading; two need none
    assert all(r["reading"] != "none" and r["reading_difference_m"] <= MATCH_M for r in track.values())
    assert {k for k, r in track.items() if r["reading"] == "as printed"} == {"DM(2)", "MF(1)"}
    assert track["IM(2)"]["reading"] == "a zero dropped in x, offset magnitudes swapped"
    # the chord rule reproduces none: the table is not on the chords
    assert not any(r["reading"] != "none" for r in rows if r["rule"] == "chord")
    f, res = table_finding(rows)
    assert res["best_rule"] == "track" and res["matched"]["track"] == 8
    assert "MG(2) should read MG(1)" in f["why"]
    # aid points at all four passes, though the chords put only two of them over 45°
    over = [k for k, a in res["pass_angles"].items() if a["chords_deg"] > 45.0]
    assert over == ["C–M–J", "L–M–G"]
