"""``bench/RESULTS.md``: the measured figures of a ``topotrack bench`` run as a table against their targets,
with the figures their own tools measured (FLEET.md, AGV.md, MISSIONS.md) appended as they stand."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..outputs import atomic_text

__all__ = ["ROWS", "table_rows", "write_results_md"]


ROWS = [
    ("compile_s", "kernel compile, cold cache [s]", None),
    ("first_run_cold_s", "first topotrack run factory B K --json, cold cache [s wall]", "≤ 15"),
    ("cached_load_s", "second process: import + load cached kernel [s]", None),
    ("closed_loop_single_speedup_vs_python", "closed loop, 1 robot: compiled ÷ plain Python [×]", "≥ 20"),
    ("closed_loop_single_steps_per_s", "closed loop, 1 robot [steps/s]", None),
    ("python_reference_steps_per_s", "plain-Python reference [steps/s]", None),
    ("tour_wall_s", "factory tour, dynamic, 1 ms steps [s wall]", "< 1"),
    ("batch_robot_steps_per_s_N10000", "batch N = 10 000 [robot-steps/s]", "≥ 1e7"),
    ("batch_cost_flatness", "cost per robot-step, max ÷ min over N [×]", "≤ 2"),
    ("batch_thread_cost_flatness", "the same per thread in use (N = 1 uses one) [×]", None),
    ("minimal_kernel_robot_steps_per_s", "minimal closed-loop kernel, N = 10 000 [robot-steps/s]", None),
    ("batch_vs_minimal_kernel", "batch N = 10 000, kinematic ÷ the minimal kernel [×]", "≥ 0.5"),
    ("batch_dynamic_robot_steps_per_s_N10000", "batch N = 10 000, dynamic mode [robot-steps/s]", None),
    ("batch_dynamic_vs_minimal_kernel", "the same ÷ the minimal kernel [×]", None),
    ("planner_small_vs_rustworkx", "path query, office map: ours ÷ rustworkx [×]", "≤ 2"),
    ("planner_small_vs_networkx", "path query, office map: ours ÷ networkx [×]", "≤ 0.5"),
    ("planner_1m_vs_scipy", "path query, grid graph: ours ÷ scipy.csgraph [×]", "≤ 1.5"),
    ("planner_memory_vs_scipy", "its peak memory: ours ÷ scipy [×]", "≤ 2"),
    ("map_load_s", "loading that graph as a map [s]", "≤ 5"),
    ("planner_large_first_query_s", "first query on it (builds the CSR) [s]", None),
    ("multistop_exact_12_s", "order of 12 via nodes proved optimal, Held–Karp [s]", "≤ 1"),
    ("multistop_heuristic_vs_exact_12", "the local search alone (no kicks): its cost ÷ that optimum [×]", None),
    ("multistop_vs_ortools_share", "20–50 stops, same time limit: ours as good as OR-Tools [share]", "≥ 0.95"),
    ("multistop_cost_ratio_median", "its cost ratio ours ÷ OR-Tools, median [×]", None),
    ("multistop_cost_ratio_p05", "the same, 5th percentile (ours best) [×]", None),
    ("multistop_cost_ratio_max", "the same, largest (ours worst) [×]", None),
    ("multistop_proved_share", "our orders proved optimal within the limit [share]", None),
    ("multistop_ours_s_median", "our time, median (OR-Tools takes the whole limit) [s]", None),
    ("multistop_time_limit_s", "the time limit, both [s]", None),
    ("jobs_vs_ortools_share", "pickup and delivery, 10–25 jobs: ours as good as OR-Tools [share]", None),
    ("jobs_cost_ratio_median", "its cost ratio ours ÷ OR-Tools, median [×]", None),
    ("jobs_cost_ratio_max", "the same, largest [×]", None),
    ("jobs_ours_s_median", "our time, median [s]", None),
    ("tour_builtin_max_s", "tour covering every edge, slowest built-in map [s]", "≤ 10"),
    ("tour_builtin_optimal", "the three proved optimal (1 = yes)", "1"),
    ("tour_grid220_s", "the same on a random 11 × 11 grid, 220 edges [s]", "≤ 60"),
    ("tour_grid220_gap", "its gap to the proved bound", "≤ 0.01"),
    (
        "postman_vs_networkx_max_rel_diff",
        "symmetric weights, 4 maps: tour cost vs networkx's Chinese postman, largest relative difference",
        "0",
    ),
    ("map_toml_load_s", "a 200 × 200 grid map file loaded: TOML [s]", None),
    ("map_yaml_load_s", "the same, YAML [s]", None),
    ("map_geojson_load_s", "the same, Nav2 GeoJSON [s]", None),
    ("map_yaml_vs_toml", "YAML ÷ TOML [×]", None),
    ("map_toml_scanner_vs_parsers", "that TOML file: the scanner ÷ the full parsers [×]", None),
    ("map_geojson_scanner_vs_parsers", "that GeoJSON file: the scanner ÷ the full parsers [×]", None),
    ("map_file_big_nodes", "a large grid map, from its files [nodes]", None),
    ("map_file_big_toml_mb", "its TOML file [MB]", None),
    ("map_validate_toml_s", "topotrack map validate on it [s wall]", "≤ 10"),
    ("map_validate_toml_peak_gb", "its peak memory [GB]", "≤ 3"),
    ("map_plan_toml_s", "topotrack plan --no-memory corner to corner [s wall]", "≤ 10"),
    ("map_plan_toml_peak_gb", "its peak memory [GB]", "≤ 3"),
    ("map_file_big_geojson_mb", "its Nav2 GeoJSON file [MB]", None),
    ("map_validate_geojson_s", "topotrack map validate on it [s wall]", "≤ 10"),
    ("map_validate_geojson_peak_gb", "its peak memory [GB]", "≤ 3"),
    ("map_plan_geojson_s", "topotrack plan --no-memory corner to corner [s wall]", "≤ 10"),
    ("map_plan_geojson_peak_gb", "its peak memory [GB]", "≤ 3"),
    ("mcap_tour_write_s", "factory tour at 50 Hz written as MCAP [s]", "< 1"),
    ("mcap_vs_json_lines", "the same: MCAP ÷ JSON lines of the samples [×]", None),
    ("rosbag_tour_write_s", "factory tour at 50 Hz written as a rosbag2 [s]", None),
    ("sweep_runs_per_s_one_process", "sweep, kinematic campaign, one process [runs/s]", None),
    ("sweep_runs_per_s_local", "the same, --workers = cores (spawned processes) [runs/s]", None),
    ("sweep_runs_per_s_ray", "the same, Ray backend (local cluster) [runs/s]", None),
    ("sweep_overhead_per_run", "sweep per run, one process ÷ simulate on the same batches − 1", "< 0.1"),
    ("sweep_fixed_s", "sweep's fixed cost: folder, table, summary [s]", None),
    ("sweep_overhead_total", "sweep with its fixed cost ÷ simulate − 1", None),
    ("fleet_8h_wall_s", "fleet: 8 robots, 8 h shift on the factory, reservations, kinematic [s wall]", "≤ 60"),
    ("fleet_robot_steps_per_s", "the same [robot-steps/s, 1 ms steps]", None),
    ("fleet_vs_one_robot_kernel", "the same ÷ one robot alone in the kernel (the factory tour) [×]", None),
    ("fleet_kernel_share", "its wall time in the kernel [share]", None),
    ("fleet_traffic_share", "in the traffic control (requests, releases, cycles, bodies) [share]", None),
    ("fleet_setup_share", "in planning stretches and making their Worlds [share]", None),
    ("firmware_hil_s_per_s", "firmware on the simulated ATmega8 in the loop [s wall per s driven]", None),
    ("firmware_hil_vs_simulate", "the same ÷ the simulator alone on its plan [×]", None),
    ("firmware_flash_bytes", "its flash, piping L → C [bytes]", "≤ 7168"),
    ("firmware_mean_step_cycles", "its mean controller step [cycles of 8000]", None),
    ("reproduce_quick_wall_s", "topotrack reproduce --quick [s wall]", "< 60"),
    ("reproduce_wall_s", "topotrack reproduce, 20 seeds [s wall]", "< 600"),
]


def table_rows(r: dict[str, Any]) -> list[tuple[str, str, str]]:
    out = []
    for key, label, target in ROWS:
        v = r.get(key)
        text = "—" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))
        out.append((label, text, target or ""))
    return out


def write_results_md(r: dict[str, Any], path: Path) -> Path:
    lines = [
        "# Benchmark results",
        "",
        "Written by `topotrack bench` (full run); rerun it to refresh. Ratios are measured side by side "
        "in the same run.",
        "",
        f"- date: {r['date']}",
        f"- machine: {r['machine']}, numba threads {r['numba_threads']}",
        f"- software: topotrack {r['topotrack']} (commit {r['commit']}), Python {r['python']}, "
        f"numpy {r['numpy']}, numba {r['numba']}, scipy {r['scipy']}",
        f"- grid graph: {r['graph_nodes']} nodes, {r['graph_directed_edges']} directed edges",
        "",
        "| figure | measured | target |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in table_rows(r)]
    phases = r.get("kernel_phase_ns", {})
    if phases:
        lines += [
            "",
            "A kernel step by phase (ns per robot-step, one thread; the batch's straight track, "
            "kinematic, odometry schedule, light faults; each phase timed in a chain of calls on real "
            "states, `bench/kernel_phases.py`):",
            "",
            "| " + " | ".join(phases) + " |",
            "| " + " | ".join("---" for _ in phases) + " |",
            "| " + " | ".join(f"{v:.1f}" for v in phases.values()) + " |",
        ]
    sizes = r.get("batch_robot_steps_per_s", {})
    if sizes:
        lines += [
            "",
            "Batch throughput by N (robot-steps/s): " + ", ".join(f"N={k}: {v:.3g}" for k, v in sizes.items()),
        ]
    # targets measured by their own tools (an hour of fleet shifts, a broker's minutes, the missions'
    # robustness runs): included as they stand
    for name, title in (
        ("FLEET.md", "Fleet targets"),
        ("AGV.md", "VDA 5050 vehicle targets"),
        ("MISSIONS.md", "Missions on the track"),
    ):
        part = path.parent / name
        if part.exists():
            body = part.read_text(encoding="utf-8").split("\n", 1)[1]
            lines += ["", f"## {title} (from `bench/{name}`)", body.rstrip()]

    return atomic_text(path, "\n".join(lines) + "\n")
