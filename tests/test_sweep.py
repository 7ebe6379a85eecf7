"""`topotrack sweep`: the table, resuming after kill -9, refusing another campaign, bad campaign files,
and a real two-node Ray cluster on loopback giving the local backend's table."""

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pa = pytest.importorskip("pyarrow", reason="the sweep extra (pyarrow) is part of the test extra")
import pyarrow.parquet as pq  # noqa: E402

from topotrack.campaigns import CampaignError, load_campaign, parse_campaign  # noqa: E402

from _cli import EXE, run_cli  # noqa: E402

CAMPAIGN = """
name = "small"
seeds = 3
[[missions]]
map = "piping"
start = "L"
goal = "C"
[[missions]]
map = "factory"
tour = ["B", "C", "M", "J", "K"]
[grid]
k_r = [5, 10]
weights = [[0.8, 0.2], [0.5, 0.5]]
faults = ["light"]
mode = ["kinematic"]
"""
# twelve batches of a few tenths of a second: long enough to be killed in the middle
SLOW = """
name = "slow"
seeds = [1, 2]
[[missions]]
map = "office"
start = "M'"
goal = "B"
[grid]
k_r = [4, 6, 8, 10, 12, 14]
faults = ["light", "severe"]
mode = ["dynamic"]
"""


def sweep(*args, check_rc=0, env=None, timeout=600):
    return run_cli("sweep", *args, rc=check_rc, timeout=timeout, env=None if env is None else os.environ | env)


def table(out: Path):
    return pq.read_table(out / "runs.parquet")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "small.toml").write_text(CAMPAIGN)
    p = sweep(d / "small.toml", "--out", d / "out", "--workers", "1", "--json")
    return d, json.loads(p.stdout)


def test_the_table_summary_and_json_of_a_sweep(small):
    d, result = small
    assert list(result) == ["runs", "ran", "skipped", "failed", "backend", "wall_s", "out"]
    assert result["runs"] == result["ran"] == 2 * 4 * 3 and result["skipped"] == result["failed"] == 0
    t = table(d / "out").to_pydict()
    for col in (
        "mission",
        "map",
        "k_r",
        "w_goal",
        "w_line",
        "faults",
        "mode",
        "seed",
        "reached",
        "outcome",
        "max_error_m",
        "rms_error_m",
        "time_s",
        "distance_m",
        "replans",
    ):
        assert len(t[col]) == 24, col
    assert set(t["mission"]) == {"piping:L->C", "factory:tour"} and set(t["seed"]) == {1, 2, 3}
    assert {(k, g) for k, g in zip(t["k_r"], t["w_goal"])} == {(5.0, 0.8), (5.0, 0.5), (10.0, 0.8), (10.0, 0.5)}
    assert all(t["reached"]) and all(0 < e < 0.01 for e in t["max_error_m"])
    assert set(t["event"]) == {"arrived"}  # why each run ended
    assert (d / "out" / "campaign.toml").read_text() == CAMPAIGN
    summary = (d / "out" / "summary.md").read_text()
    assert summary.count("| piping:L->C |") == 4 and "reached on the line" in summary
    assert summary.count("| arrived 3 |") == 8  # why each cell's runs ended, counted over its seeds
    assert (d / "out" / "summary.png").read_bytes()[:4] == b"\x89PNG"


def test_a_rerun_skips_what_is_done_and_workers_do_not_change_the_table(small, tmp_path):
    d, _ = small
    again = json.loads(sweep(d / "small.toml", "--out", d / "out", "--json").stdout)
    assert again["ran"] == 0 and again["skipped"] == 24
    two = json.loads(sweep(d / "small.toml", "--out", tmp_path / "two", "--workers", "2", "--json").stdout)
    assert two["ran"] == 24 and table(tmp_path / "two").equals(table(d / "out"))


def test_a_changed_campaign_reuses_the_runs_it_makes_again(small, tmp_path):
    d, _ = small
    shutil.copytree(d / "out", tmp_path / "out")
    before = table(tmp_path / "out").to_pylist()
    # fewer seeds: every run is already there
    fewer = tmp_path / "fewer.toml"
    fewer.write_text(CAMPAIGN.replace("seeds = 3", "seeds = 2"))
    p = sweep(fewer, "--out", tmp_path / "out", "--json")
    got = json.loads(p.stdout)
    assert got["ran"] == 0 and got["skipped"] == 16 and "are reused" in p.stderr
    assert table(tmp_path / "out").num_rows == 16
    # one more seed and one more K_R value: only the new runs are made (4 cells x 1 seed + 2 missions x 2 weights x 4)
    more = tmp_path / "more.toml"
    more.write_text(CAMPAIGN.replace("seeds = 3", "seeds = 4").replace("k_r = [5, 10]", "k_r = [5, 7, 10]"))
    got = json.loads(sweep(more, "--out", tmp_path / "out", "--json").stdout)
    assert got["runs"] == 2 * 6 * 4 and got["skipped"] == 24 and got["ran"] == 2 * 4 * 1 + 2 * 2 * 4
    rows = table(tmp_path / "out").to_pylist()
    key = ("mission", "k_r", "w_goal", "seed")
    old = {tuple(r[k] for k in key): r["max_error_m"] for r in before}
    new = {tuple(r[k] for k in key): r["max_error_m"] for r in rows}
    assert len(rows) == 48 and all(new[k] == v for k, v in old.items())  # the reused runs, as they were
    order = [(r["mission_index"], r["cell_index"], r["seed"]) for r in rows]
    assert order == sorted(order) and {r["k_r"] for r in rows} == {5.0, 7.0, 10.0}
    # --force discards what was there
    forced = json.loads(sweep(fewer, "--out", tmp_path / "out", "--force", "--json").stdout)
    assert forced["ran"] == 16 and table(tmp_path / "out").num_rows == 16


@pytest.mark.slow
def test_killed_at_any_moment_and_rerun_gives_the_uninterrupted_table(tmp_path):
    camp = tmp_path / "slow.toml"
    camp.write_text(SLOW)
    whole = json.loads(sweep(camp, "--out", tmp_path / "whole", "--workers", "1", "--json").stdout)
    assert whole["ran"] == 24
    for wait_parts in (1, 5):  # killed early, and later
        out = tmp_path / f"killed{wait_parts}"
        proc = subprocess.Popen(
            [str(EXE), "sweep", str(camp), "--out", str(out), "--workers", "1"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and len(list((out / "parts").glob("*.parquet"))) < wait_parts:
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        parts = len(list((out / "parts").glob("*.parquet")))
        assert wait_parts <= parts < 12, "the sweep finished before it could be killed"
        resumed = json.loads(sweep(camp, "--out", out, "--workers", "1", "--json").stdout)
        assert resumed["skipped"] == 2 * parts and resumed["ran"] == 24 - 2 * parts
        assert table(out).equals(table(tmp_path / "whole"))  # no run lost, none twice


@pytest.mark.parametrize(
    "text, needles",
    [
        (
            "seed = 3\n[[missions]]\nmap = 'piping'\nstart = 'L'\ngoal = 'C'\n",
            ["unknown key 'seed'", "did you mean seeds"],
        ),
        (
            "[[missions]]\nmap = 'piping'\nstart = 'L'\ngoal = 'Z'\n[grid]\nkr = [5]\nfaults = ['medium']\n",
            [
                "missions[1].goal: node 'Z' is not on map 'piping'",
                "unknown key 'kr'",
                "did you mean k_r",
                "grid.faults[1]: expected one of none, light, severe",
            ],
        ),
        (
            "seeds = 0\n[[missions]]\nmap = 'nowhere'\nstart = 'A'\ngoal = 'B'\n[grid]\nweights = [[1.5, "
            "0]]\nk_r = 5\n",
            [
                "seeds: expected",
                "missions[1].map:",
                "grid.weights[1]: P_goal and P_line must each be 0 or from 0.001 to 1",
                "grid.k_r: expected a list",
            ],
        ),
        (
            "[[missions]]\nmap = 'factory'\ntour = ['B', 'Q']\n[grid]\nmode = ['kinematic', 'kinematic']\n",
            ["missions[1].tour: 'Q' not on map 'factory'", "grid.mode: a value is repeated"],
        ),
        ("[grid\n", ["not valid TOML"]),
        (
            "[[missions]]\nmap = 'piping'\nstart = 'L'\ngoal = 'C'\n[grid]\nobstacles = [['T99@0.5']]\nrobot "
            "= ['nobody']\n",
            ["grid.obstacles[1] on missions[1]:", "T99", "grid.robot[1]:"],
        ),
    ],
)
def test_bad_campaign_files_list_every_problem_with_file_key_and_value(tmp_path, text, needles):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(CampaignError) as err:
        load_campaign(f)
    for n in needles:
        assert n in str(err.value), (n, str(err.value))
    assert str(f) in str(err.value)
    p = sweep(f, "--out", tmp_path / "out", check_rc=1)  # the CLI: the same message, no traceback, nothing written
    assert needles[0] in p.stderr and "Traceback" not in p.stderr and not (tmp_path / "out").exists()


def test_a_bad_backend_is_refused_before_anything_is_written(small, tmp_path):
    d, _ = small
    p = sweep(d / "small.toml", "--out", tmp_path / "x", "--backend", "dask", check_rc=1)
    assert "unknown backend 'dask'" in p.stderr and not (tmp_path / "x").exists()
    p = sweep(d / "small.toml", "--out", tmp_path / "x", "--address", "127.0.0.1:1", check_rc=1)
    assert "--backend ray" in p.stderr and not (tmp_path / "x").exists()


def test_reproduce_refuses_a_bad_backend_before_making_its_folder(tmp_path):
    p = run_cli("reproduce", "--out", str(tmp_path / "r"), "--backend", "dask", "--only", "calibration", timeout=120)
    assert p.returncode == 1 and "unknown backend 'dask'" in p.stderr and not (tmp_path / "r").exists()


def test_a_campaign_counts_its_runs_and_cells_in_file_order():
    c = parse_campaign(
        {
            "seeds": [7, 9],
            "missions": [{"map": "piping", "start": "L", "goal": "C"}],
            "grid": {"k_r": [5, 10], "faults": ["light", "severe"]},
        }
    )
    assert c.runs == 8 and c.seeds == (7, 9)
    assert c.cells == (
        {"k_r": 5, "faults": "light"},
        {"k_r": 5, "faults": "severe"},
        {"k_r": 10, "faults": "light"},
        {"k_r": 10, "faults": "severe"},
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.ray
def test_a_two_node_ray_cluster_gives_the_local_table(small, tmp_path):
    pytest.importorskip("ray", reason="the ray extra is part of the test extra")
    d, _ = small
    ray = Path(sys.executable).parent / "ray"
    token = tmp_path / "ray_token"
    token.write_text(secrets.token_hex(32))
    env = os.environ | {"RAY_USAGE_STATS_ENABLED": "0", "RAY_AUTH_TOKEN_PATH": str(token)}
    port = _free_port()
    try:
        for cmd in (
            [str(ray), "start", "--head", "--port", str(port), "--num-cpus", "1", "--include-dashboard=false"],
            [str(ray), "start", "--address", f"127.0.0.1:{port}", "--num-cpus", "1"],
        ):
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=180, env=env)
            assert p.returncode == 0, p.stderr[-2000:]
        out = tmp_path / "ray"
        p = run_cli(
            "sweep",
            str(d / "small.toml"),
            "--out",
            str(out),
            "--backend",
            "ray",
            "--address",
            f"127.0.0.1:{port}",
            "--json",
            timeout=600,
            env=env,
        )
        assert p.returncode == 0, p.stderr[-2000:]
        result = json.loads(p.stdout)
        assert result["backend"] == "ray" and result["ran"] == 24
        assert table(out).equals(table(d / "out"))
        # reproduce on the same cluster: experiments run remotely, figures drawn here, the same results
        rep = tmp_path / "rep"
        p = run_cli(
            "reproduce",
            "--quick",
            "--only",
            "calibration,routes",
            "--out",
            str(rep),
            "--backend",
            "ray",
            "--address",
            f"127.0.0.1:{port}",
            timeout=600,
            env=env,
        )
        assert p.returncode == 0, p.stderr[-2000:]
        doc = json.loads((rep / "results.json").read_text())
        assert doc["config"]["backend"] == "ray" and (rep / "calibration.png").stat().st_size > 10_000
        assert doc["experiments"]["routes"]["results"]["fig_4_9"]["B-U"]["edges"] == ["T2", "T9", "-T7", "T22", "T25"]
    finally:
        subprocess.run([str(ray), "stop", "--force"], capture_output=True, timeout=120, env=env)


FLEET = """
name = "fleet"
seeds = 2
[[fleets]]
map = "factory"
hours = 0.03
[grid]
robots = [1, 2]
traffic = ["node-locks", "reservations"]
"""


def test_a_fleet_campaign_gives_a_row_per_shift_with_the_fleets_figures(tmp_path):
    (tmp_path / "f.toml").write_text(FLEET)
    c = load_campaign(tmp_path / "f.toml")
    assert c.runs == 8 and c.fleets and not c.missions and len(c.cells) == 4
    sweep(tmp_path / "f.toml", "--out", tmp_path / "out", "--workers", "2")
    t = pq.read_table(tmp_path / "out" / "runs.parquet").to_pydict()
    assert len(t["seed"]) == 8 and set(t["robots"]) == {1, 2} and set(t["traffic"]) == {"node-locks", "reservations"}
    for key in ("jobs_per_hour", "collisions", "deadlocks_unresolved", "wait_s_mean", "jobs_done"):
        assert key in t
    assert sum(t["collisions"]) == 0 and min(t["jobs_released"]) > 0
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "knee K" in summary and summary.count("| factory:fleet:0.03h |") == 4
    assert (tmp_path / "out" / "summary.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ('[[missions]]\nmap = "piping"\nstart = "L"\ngoal = "C"\n', "not both"),
        ("[grid]\nrobots = [0]\n", "grid.robots[1]: expected a whole number of robots"),
        ('[grid]\ntraffic = ["polite"]\n', "grid.traffic[1]"),
        ("[grid]\nk_r = [5]\n", "unknown key 'k_r'"),
    ],
)
def test_bad_fleet_campaigns_name_the_key(extra, needle):
    import tomllib

    doc = tomllib.loads('name = "f"\n[[fleets]]\nmap = "factory"\nhours = 1\n' + extra)
    with pytest.raises(CampaignError, match=r".*") as err:
        parse_campaign(doc)
    assert needle in str(err.value)


def test_the_summary_figure_sweeps_the_numeric_axis_with_one_curve_per_other_value():
    from topotrack.plotting.sweep import curve_layout

    g = [
        {"mission": m, "map": "factory", "k_r": k, "faults": f, "mode": "dynamic", "obstacles": '["T3@0.5"]'}
        for m in ("a", "b")
        for k in (2.0, 5.0)
        for f in ("light", "severe")
    ]
    x, others, curves = curve_layout(g)
    assert (x, others) == ("k_r", ["mission", "faults"]) and len(curves) == 4
    assert all(len(gs) == 2 for gs in curves.values())
    # no numeric axis varies: the categorical one with the most values is swept
    g = [
        {"mission": "a", "obstacles": o, "back_off": b}
        for o in ('["T3@0.3"]', '["T3@0.7"]', "[]")
        for b in ("turn", "reverse")
    ]
    x, others, curves = curve_layout(g)
    assert (x, others, sorted(curves)) == ("obstacles", ["back_off"], [("reverse",), ("turn",)])
