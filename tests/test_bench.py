"""The benchmark runs (timings are not asserted), and the plain-Python reference matches the kernel."""

import json
import subprocess
import sys

import numpy as np
import pytest

from _cli import run_cli

pytestmark = pytest.mark.slow  # the bench runs, subprocesses, OR-Tools


def test_plain_python_reference_and_compiled_kernel_drive_the_same_trajectory():
    from topotrack.bench.reference import closed_loop_case

    p = subprocess.run(
        [sys.executable, "-m", "topotrack.bench.reference", "--seconds", "0.3", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr
    ref = json.loads(p.stdout)
    fast = closed_loop_case(0.3).columns(0)
    assert ref["steps"] == 300
    for key, col in (("x", "x_m"), ("y", "y_m"), ("theta", "theta_rad")):
        np.testing.assert_allclose(np.array(ref[key]), fast[col], rtol=0, atol=1e-12)


def test_bench_quick_runs_and_reports_every_figure(tmp_path):
    p = run_cli("bench", "--quick", "--json", timeout=600, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in (
        "closed_loop_single_speedup_vs_python",
        "tour_wall_s",
        "batch_robot_steps_per_s_N10000",
        "batch_cost_flatness",
        "planner_small_vs_rustworkx",
        "planner_small_vs_networkx",
        "planner_1m_vs_scipy",
        "compile_s",
        "first_run_cold_s",
        "kernel_step_ns",
        "map_load_s",
        "map_toml_load_s",
        "map_yaml_load_s",
        "map_geojson_load_s",
        "map_yaml_vs_toml",
        "map_toml_scanner_vs_parsers",
        "map_geojson_scanner_vs_parsers",
        "map_validate_toml_s",
        "map_plan_toml_peak_gb",
        "map_validate_geojson_peak_gb",
        "map_plan_geojson_s",
        "batch_vs_minimal_kernel",
        "batch_dynamic_vs_minimal_kernel",
        "minimal_kernel_robot_steps_per_s",
        "multistop_vs_ortools_share",
        "multistop_cost_ratio_median",
        "jobs_cost_ratio_median",
        "multistop_ours_s_median",
        "fleet_robot_steps_per_s",
        "fleet_vs_one_robot_kernel",
        "fleet_kernel_share",
    ):
        assert isinstance(out[key], float) and out[key] > 0, key
    assert out["postman_vs_networkx_max_rel_diff"] < 1e-9  # a figure that must be 0, not a timing
    assert len(out["multistop_cost_ratios"]) == out["multistop_instances"] == 5
    assert out["reproduce_quick_wall_s"] is None and out["reproduce_wall_s"] is None  # both timed in full only
    assert out["fleet_8h_wall_s"] is None and out["fleet_collisions"] == 0  # the 8-hour shift only in full
    assert not (tmp_path / "bench").exists()  # --quick never rewrites RESULTS.md


def test_the_bench_writes_grid_files_as_save_map_does(tmp_path):
    """The bench writes its 1 M-node grid files itself (save_map would take minutes): the same bytes."""
    from topotrack.bench.map_files import write_grid_files
    from topotrack.bench.maps import grid_map
    from topotrack.maps import save_map

    for n in (2, 3, 5):  # (a 1 × 1 grid has no edges: a map of one node, written differently)
        m, _, _ = grid_map(n)
        ours = write_grid_files(n, tmp_path)
        for kind, path in ours.items():
            theirs = save_map(m, tmp_path / f"saved.{kind}")
            assert path.read_bytes() == theirs.read_bytes(), (n, kind)


def test_the_minimal_kernel_closes_its_loop_the_same_way_every_time():
    """The bench's baseline is a closed loop, not an empty one: robots started 5 cm off the line swing about
    it (a proportional law on the offset alone) and never leave it further, each with its own noise."""
    from topotrack.bench.minimal_kernel import SPEED_M_S, minimal_batch

    seeds = np.arange(64)
    for seconds in (1.0, 2.5, 4.0):
        steps = int(seconds / 0.001)
        out = minimal_batch(seeds, steps, 0.001)  # final offset + distance driven [m]
        np.testing.assert_array_equal(out, minimal_batch(seeds, steps, 0.001))
        offset = out - SPEED_M_S * seconds
        assert np.all(np.abs(offset) < 0.06), (seconds, offset.max(), offset.min())
    assert len(np.unique(out)) > 60


def test_ortools_orders_are_whole_and_keep_each_drop_after_its_pickup():
    """The bench's baseline answers the same question as ours: every stop once, start and goal fixed."""
    from topotrack.bench.missions import order_instances, ortools_order

    c = order_instances(1, 8, 8, 3, jobs=True)[0]
    pairs = tuple((k, k + 1) for k in range(1, 17, 2))
    order = ortools_order(c, 0.3, pairs)
    assert sorted(order) == list(range(1, 17))
    assert all(order.index(p) < order.index(d) for p, d in pairs)
    assert sorted(ortools_order(c, 0.3)) == list(range(1, 17))
