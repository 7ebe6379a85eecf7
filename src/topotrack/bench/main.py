"""``topotrack bench``: the performance figures of the performance issue, measured on this machine.

Every figure is a ratio against a baseline measured in the same run (plain Python, rustworkx,
networkx, scipy.sparse.csgraph), never a stored number. ``--quick`` shrinks the problem sizes
(seconds simulated, graph size) so that the whole run takes under a minute.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import missions as bench_missions
from .fleet import fleet_bench
from .map_files import map_file_commands
from .maps import map_files, median_time, planner, subprocess_json

__all__ = ["run_bench", "write_results_md"]


def _compile_times() -> dict[str, float]:
    """The kernel compiled on an empty cache, then loaded from it (``compile_kernel`` in a fresh process),
    and the first ``topotrack run factory B K --json`` a new user makes, on an empty cache (its whole wall
    time: start-up, planning, compiling, the run)."""
    code = ("import json,time; t=time.perf_counter(); from topotrack.simulation.engine import compile_kernel; "
            "c=compile_kernel(); print(json.dumps({'s': time.perf_counter()-t}))")
    run = [sys.executable, "-c", "from topotrack.cli.main import main; main()", "run", "factory", "B", "K", "--json"]
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as fresh:
        env = {"NUMBA_CACHE_DIR": cache, "TOPOTRACK_CACHE_DIR": os.path.join(cache, "topotrack")}
        cold = subprocess_json(code, env)["s"]
        warm = subprocess_json(code, env)["s"]
        t = time.perf_counter()
        subprocess.run(run, capture_output=True, check=True, timeout=900,
                       env={**os.environ, "NUMBA_CACHE_DIR": fresh, "TOPOTRACK_CACHE_DIR": os.path.join(fresh, "t")})
        first_run = time.perf_counter() - t
    return {"compile_s": cold, "cached_load_s": warm, "first_run_cold_s": first_run}


def _closed_loop(quick: bool) -> dict[str, float]:
    from .reference import closed_loop_case

    seconds_fast = 20.0
    closed_loop_case(0.01, None)  # compile or load
    fast = min(closed_loop_case(seconds_fast, None).wall_s for _ in range(3))
    fast_steps = round(seconds_fast / 0.001)
    ref_seconds = 0.3 if quick else 2.0
    ref = subprocess_json(f"import os, sys; os.environ['NUMBA_DISABLE_JIT'] = '1'; "
                           f"sys.argv = ['x', '--seconds', '{ref_seconds}', '--json']; "
                           "from topotrack.bench.reference import main; main()", {})
    return {"closed_loop_single_steps_per_s": fast_steps / fast, "python_reference_steps_per_s": ref["steps_per_s"],
            "closed_loop_single_speedup_vs_python": (fast_steps / fast) / ref["steps_per_s"]}


def _tour() -> dict[str, float]:
    from ..maps import load_map
    from ..maps.track import TrackPath
    from ..missions import tour_route
    from ..planning.routes import start_heading
    from ..planning.trajectory import plan_trajectory
    from ..planning.waypoints import route_waypoints
    from ..simulation import SimConfig, simulate

    m = load_map("factory")
    route = tour_route(m, "B C M J K L M G H I M D E F M A B".split())
    path = TrackPath.from_route(m, route)
    plan = plan_trajectory(route_waypoints(m, route, precision="dense", corners="rotate", max_turn_deg=5.0),
                           start_heading=start_heading(m, route))
    cfg = SimConfig(mode="dynamic", schedule="odometry", record_every_s=None)
    walls = []
    for _ in range(3):
        t = time.perf_counter()
        res = simulate(plan, path, seeds=[0], faults="light", config=cfg)
        walls.append(time.perf_counter() - t)
    return {"tour_wall_s": min(walls), "tour_simulated_s": float(res.time_s[0]), "tour_steps": int(res.n_samples[0])}


def _export() -> dict[str, float | None]:
    """Writing the factory tour's inspection (dynamic, light faults, recorded at 50 Hz) as MCAP and as a
    rosbag2, against dumping the same samples as JSON lines (the baseline); ``None`` without the extras."""
    from dataclasses import replace
    from importlib.util import find_spec

    from ..export import mission_frames, write_missions
    from ..maps import load_map
    from ..missions import MISSION_SIM, MissionOptions, run_inspection

    if find_spec("foxglove") is None or find_spec("rosbags") is None:
        return {"mcap_tour_write_s": None, "mcap_vs_json_lines": None, "rosbag_tour_write_s": None}
    m = load_map("factory")
    opts = MissionOptions(sim=replace(MISSION_SIM, mode="dynamic", record_every_s=0.02), faults="light")
    (res,) = run_inspection(m, "B C M J K L M G H I M D E F M A B".split(), seeds=[0], options=opts)
    (run,) = mission_frames([res])
    with tempfile.TemporaryDirectory() as d:
        mcap = median_time(lambda: write_missions(m, [res], mcap=Path(d) / "tour.mcap"), repeat=3)
        bag = median_time(lambda: write_missions(m, [res], rosbag=Path(d) / "bag"), repeat=1)

        def json_lines():
            with (Path(d) / "tour.jsonl").open("w") as f:
                for i, t in enumerate(run.t_s.tolist()):
                    f.write(json.dumps({"t": t} | {k: float(v[i]) for k, v in run.columns.items()}) + "\n")

        base = median_time(json_lines, repeat=3)
    return {"mcap_tour_write_s": mcap, "mcap_vs_json_lines": mcap / base, "rosbag_tour_write_s": bag,
            "mcap_tour_simulated_s": res.time_s, "mcap_tour_samples": len(run.t_s)}


def _firmware(quick: bool) -> dict[str, Any]:
    from .firmware import hil_speed

    return hil_speed(3.0 if quick else 10.0)


def _sweep(quick: bool) -> dict[str, Any]:
    from .sweep import sweep_bench

    return sweep_bench(quick)


def _batch(quick: bool) -> dict[str, Any]:
    from ..maps import load_map
    from ..maps.track import TrackPath
    from ..planning.routes import plan_route
    from ..planning.trajectory import plan_trajectory
    from ..planning.waypoints import route_waypoints
    from ..simulation import SimConfig, simulate

    m = load_map("straight")
    r = plan_route(m, "S", "E")
    path = TrackPath.from_route(m, r)
    plan = plan_trajectory(route_waypoints(m, r, precision="high"), start_heading=math.pi / 2)
    sizes = (1, 10, 100, 1000, 10_000) if quick else (1, 10, 100, 1000, 10_000, 100_000)
    budget = 3e6 if quick else 2e7  # robot-steps per timed call (2 s at most on 2 cores)
    configs = {n: SimConfig(mode="kinematic", schedule="odometry", record_every_s=None,
                            max_time_s=min(16.0, max(0.2, budget / n * 0.001))) for n in sizes}
    for n in sizes:
        simulate(plan, path, seeds=range(min(n, 10)), faults="light", config=configs[n])
    # round robin over the sizes, the best call of each: a slow spell of a shared machine then
    # touches every size alike instead of the one being timed
    best = dict.fromkeys(sizes, math.inf)
    for _ in range(2 if quick else 5):
        for n in sizes:
            for _ in range(3 if n <= 100 else 1):
                t = time.perf_counter()  # the whole call, Python set-up included
                res = simulate(plan, path, seeds=range(n), faults="light", config=configs[n])
                best[n] = min(best[n], (time.perf_counter() - t) / float(res.n_samples.sum()))
    rates = {n: 1.0 / best[n] for n in sizes}
    baseline = _vs_minimal(quick, plan, path, rates[10_000])
    cost = {n: 1.0 / v for n, v in rates.items()}
    # a robot's steps run one after another on one thread: below N = threads, cores stand idle
    import numba

    threads = numba.get_num_threads()
    thread_cost = {n: c * min(n, threads) for n, c in cost.items()}
    return {"batch_robot_steps_per_s": {str(k): v for k, v in rates.items()},
            "batch_robot_steps_per_s_N10000": rates[10_000],
            "batch_cost_flatness": max(cost.values()) / min(cost.values()),
            "batch_thread_cost_flatness": max(thread_cost.values()) / min(thread_cost.values()), **baseline}


def _phases(quick: bool) -> dict[str, Any]:
    """ns per robot-step of the kernel's step and of each of its phases, one thread
    (``bench.kernel_phases``)."""
    import numba

    from .kernel_phases import phase_costs

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        costs = phase_costs(n=200 if quick else 1000, steps=200 if quick else 500, repeat=3 if quick else 5)
    finally:
        numba.set_num_threads(threads)
    return {"kernel_step_ns": costs["step"], "kernel_phase_ns": costs}


def _vs_minimal(quick: bool, plan: Any, path: Any, kinematic_rate: float) -> dict[str, float]:
    """The batch at N = 10 000 against the minimal closed-loop kernel (``bench.minimal_kernel``), in
    the same minutes; dynamic mode's batch too."""
    from ..simulation import SimConfig, simulate
    from .minimal_kernel import minimal_rate

    n, budget = 10_000, 3e6 if quick else 2e7
    minimal = minimal_rate(n, budget, repeat=3 if quick else 5)
    config = SimConfig(mode="dynamic", schedule="odometry", record_every_s=None, max_time_s=budget / n * 0.001)
    simulate(plan, path, seeds=range(10), faults="light", config=config)
    best = math.inf
    for _ in range(2 if quick else 3):
        t = time.perf_counter()
        res = simulate(plan, path, seeds=range(n), faults="light", config=config)
        best = min(best, (time.perf_counter() - t) / float(res.n_samples.sum()))
    return {"minimal_kernel_robot_steps_per_s": minimal, "batch_vs_minimal_kernel": kinematic_rate / minimal,
            "batch_dynamic_robot_steps_per_s_N10000": 1.0 / best,
            "batch_dynamic_vs_minimal_kernel": 1.0 / best / minimal}


def _machine() -> dict[str, Any]:
    import numba
    import scipy

    commit = "unknown"
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        pass
    from .. import __version__

    return {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "python": platform.python_version(),
            "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, {platform.system()}",
            "numpy": np.__version__, "numba": numba.__version__, "scipy": scipy.__version__,
            "numba_threads": numba.get_num_threads(), "topotrack": __version__, "commit": commit}


def run_bench(quick: bool = False, progress=None) -> dict[str, Any]:
    """Run every benchmark; returns one flat dict of figures (ratios as ours/theirs time, speedups as ×)."""
    out: dict[str, Any] = {"quick": quick, **_machine()}
    steps = [("compile", _compile_times), ("closed loop vs plain Python", lambda: _closed_loop(quick)),
             ("factory tour", _tour), ("batch sizes", lambda: _batch(quick)), ("kernel phases", lambda: _phases(quick)),
             ("planner", lambda: planner(quick)), ("multi-stop routes", bench_missions.multistop),
             ("multi-stop vs OR-Tools", lambda: bench_missions.multistop_vs_ortools(quick)),
             ("pickup and delivery vs OR-Tools", lambda: bench_missions.jobs_vs_ortools(quick)),
             ("coverage tours", bench_missions.tours), ("tours vs networkx", bench_missions.postman_vs_networkx),
             ("map files", lambda: map_files(quick)), ("large map files", lambda: map_file_commands(quick)),
             ("MCAP and rosbag2 export", _export), ("sweep", lambda: _sweep(quick)),
             ("fleet shift", lambda: fleet_bench(quick)),
             ("firmware in the loop", lambda: _firmware(quick))]
    for name, fn in steps:
        if progress:
            progress(name)
        out.update(fn())
    if progress and not quick:
        progress("reproduce")
    out.update(_reproduce(quick))
    return out


def _reproduce(quick: bool) -> dict[str, float | None]:
    """Wall time of ``topotrack reproduce --quick`` and of the full run, each in a fresh process — in a full
    bench only (the quick bench is a smoke run, and the test suite runs ``reproduce --quick`` itself)."""
    times: dict[str, float | None] = {"reproduce_quick_wall_s": None, "reproduce_wall_s": None}
    if quick:
        return times
    for key, extra in (("reproduce_quick_wall_s", ["--quick"]), ("reproduce_wall_s", [])):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-m", "topotrack", "reproduce", *extra, "--out", out],
                               capture_output=True, text=True, timeout=1800)
            if p.returncode != 0:
                raise RuntimeError(f"topotrack reproduce failed: {p.stderr[-2000:]}")
            times[key] = time.perf_counter() - t0
    return times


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
    ("postman_vs_networkx_max_rel_diff", "symmetric weights, 4 maps: tour cost vs networkx's Chinese postman, "
     "largest relative difference", "0"),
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
    lines = ["# Benchmark results", "",
             "Written by `topotrack bench` (full run); rerun it to refresh. Ratios are measured side by side "
             "in the same run.", "",
             f"- date: {r['date']}", f"- machine: {r['machine']}, numba threads {r['numba_threads']}",
             f"- software: topotrack {r['topotrack']} (commit {r['commit']}), Python {r['python']}, "
             f"numpy {r['numpy']}, numba {r['numba']}, scipy {r['scipy']}",
             f"- grid graph: {r['graph_nodes']} nodes, {r['graph_directed_edges']} directed edges", "",
             "| figure | measured | target |", "| --- | --- | --- |"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in table_rows(r)]
    phases = r.get("kernel_phase_ns", {})
    if phases:
        lines += ["", "A kernel step by phase (ns per robot-step, one thread; the batch's straight track, "
                  "kinematic, odometry schedule, light faults; each phase timed in a chain of calls on real "
                  "states, `bench/kernel_phases.py`):", "", "| " + " | ".join(phases) + " |",
                  "| " + " | ".join("---" for _ in phases) + " |",
                  "| " + " | ".join(f"{v:.1f}" for v in phases.values()) + " |"]
    sizes = r.get("batch_robot_steps_per_s", {})
    if sizes:
        lines += ["", "Batch throughput by N (robot-steps/s): " + ", ".join(f"N={k}: {v:.3g}" for k, v in sizes.items())]
    # targets measured by their own tools (an hour of fleet shifts, a broker's minutes, the missions'
    # robustness runs): included as they stand
    for name, title in (("FLEET.md", "Fleet targets"), ("AGV.md", "VDA 5050 vehicle targets"),
                        ("MISSIONS.md", "Missions on the track")):
        part = path.parent / name
        if part.exists():
            body = part.read_text(encoding="utf-8").split("\n", 1)[1]
            lines += ["", f"## {title} (from `bench/{name}`)", body.rstrip()]
    from ..outputs import atomic_text

    return atomic_text(path, "\n".join(lines) + "\n")
