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
from dataclasses import replace
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..maps import load_map
from ..planning.routes import plan_route, start_heading
from ..planning.trajectory import plan_trajectory
from . import missions as bench_missions
from .firmware import hil_speed
from .fleet import fleet_bench
from .map_files import map_file_commands
from .maps import map_files, median_time, planner, subprocess_json
from .reference import closed_loop_case
from .sweep import sweep_bench

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["run_bench"]


def _compile_times() -> dict[str, float]:
    """The kernel compiled on an empty cache, then loaded from it (``compile_kernel`` in a fresh process),
    and the first ``topotrack run factory B K --json`` a new user makes, on an empty cache (its whole wall
    time: start-up, planning, compiling, the run)."""
    code = (
        "import json,time; t=time.perf_counter(); from topotrack.simulation.engine import compile_kernel; "
        "c=compile_kernel(); print(json.dumps({'s': time.perf_counter()-t}))"
    )
    run = [sys.executable, "-c", "from topotrack.cli.main import main; main()", "run", "factory", "B", "K", "--json"]
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as fresh:
        env = {"NUMBA_CACHE_DIR": cache, "TOPOTRACK_CACHE_DIR": os.path.join(cache, "topotrack")}
        cold = subprocess_json(code, env)["s"]
        warm = subprocess_json(code, env)["s"]
        t = time.perf_counter()
        subprocess.run(
            run,
            capture_output=True,
            check=True,
            timeout=900,
            env={**os.environ, "NUMBA_CACHE_DIR": fresh, "TOPOTRACK_CACHE_DIR": os.path.join(fresh, "t")},
        )
        first_run = time.perf_counter() - t
    return {"compile_s": cold, "cached_load_s": warm, "first_run_cold_s": first_run}


def _closed_loop(quick: bool) -> dict[str, float]:

    seconds_fast = 20.0
    closed_loop_case(0.01, None)  # compile or load
    fast = min(closed_loop_case(seconds_fast, None).wall_s for _ in range(3))
    fast_steps = round(seconds_fast / 0.001)
    ref_seconds = 0.3 if quick else 2.0
    ref = subprocess_json(
        f"import os, sys; os.environ['NUMBA_DISABLE_JIT'] = '1'; "
        f"sys.argv = ['x', '--seconds', '{ref_seconds}', '--json']; "
        "from topotrack.bench.reference import main; main()",
        {},
    )
    return {
        "closed_loop_single_steps_per_s": fast_steps / fast,
        "python_reference_steps_per_s": ref["steps_per_s"],
        "closed_loop_single_speedup_vs_python": (fast_steps / fast) / ref["steps_per_s"],
    }


def _tour() -> dict[str, float]:
    from ..maps.track import TrackPath
    from ..missions import tour_route
    from ..planning.waypoints import route_waypoints
    from ..simulation import SimConfig, simulate

    m = load_map("factory")
    route = tour_route(m, "B C M J K L M G H I M D E F M A B".split())
    path = TrackPath.from_route(m, route)
    plan = plan_trajectory(
        route_waypoints(m, route, precision="dense", corners="rotate", max_turn_deg=5.0),
        start_heading=start_heading(m, route),
    )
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

    from ..export import mission_frames, write_missions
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
    return {
        "mcap_tour_write_s": mcap,
        "mcap_vs_json_lines": mcap / base,
        "rosbag_tour_write_s": bag,
        "mcap_tour_simulated_s": res.time_s,
        "mcap_tour_samples": len(run.t_s),
    }


def _firmware(quick: bool) -> dict[str, Any]:

    return hil_speed(3.0 if quick else 10.0)


def _sweep(quick: bool) -> dict[str, Any]:

    return sweep_bench(quick)


def _batch(quick: bool) -> dict[str, Any]:
    from ..maps.track import TrackPath
    from ..planning.waypoints import route_waypoints
    from ..simulation import SimConfig, simulate

    m = load_map("straight")
    r = plan_route(m, "S", "E")
    path = TrackPath.from_route(m, r)
    plan = plan_trajectory(route_waypoints(m, r, precision="high"), start_heading=math.pi / 2)
    sizes = (1, 10, 100, 1000, 10_000) if quick else (1, 10, 100, 1000, 10_000, 100_000)
    budget = 3e6 if quick else 2e7  # robot-steps per timed call (2 s at most on 2 cores)
    configs = {
        n: SimConfig(
            mode="kinematic",
            schedule="odometry",
            record_every_s=None,
            max_time_s=min(16.0, max(0.2, budget / n * 0.001)),
        )
        for n in sizes
    }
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
    return {
        "batch_robot_steps_per_s": {str(k): v for k, v in rates.items()},
        "batch_robot_steps_per_s_N10000": rates[10_000],
        "batch_cost_flatness": max(cost.values()) / min(cost.values()),
        "batch_thread_cost_flatness": max(thread_cost.values()) / min(thread_cost.values()),
        **baseline,
    }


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
    return {
        "minimal_kernel_robot_steps_per_s": minimal,
        "batch_vs_minimal_kernel": kinematic_rate / minimal,
        "batch_dynamic_robot_steps_per_s_N10000": 1.0 / best,
        "batch_dynamic_vs_minimal_kernel": 1.0 / best / minimal,
    }


def _machine() -> dict[str, Any]:
    import numba
    import scipy

    commit = "unknown"
    try:
        commit = (
            subprocess.run(
                ["git", "rev-parse", "--short", "HEAD"],
                capture_output=True,
                text=True,
                cwd=Path(__file__).resolve().parent,
                timeout=10,
            ).stdout.strip()
            or "unknown"
        )
    except (OSError, subprocess.SubprocessError):
        pass

    return {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, {platform.system()}",
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "numba_threads": numba.get_num_threads(),
        "topotrack": __version__,
        "commit": commit,
    }


def run_bench(quick: bool = False, progress=None) -> dict[str, Any]:
    """Run every benchmark; returns one flat dict of figures (ratios as ours/theirs time, speedups as ×)."""
    out: dict[str, Any] = {"quick": quick, **_machine()}
    steps = [
        ("compile", _compile_times),
        ("closed loop vs plain Python", lambda: _closed_loop(quick)),
        ("factory tour", _tour),
        ("batch sizes", lambda: _batch(quick)),
        ("kernel phases", lambda: _phases(quick)),
        ("planner", lambda: planner(quick)),
        ("multi-stop routes", bench_missions.multistop),
        ("multi-stop vs OR-Tools", lambda: bench_missions.multistop_vs_ortools(quick)),
        ("pickup and delivery vs OR-Tools", lambda: bench_missions.jobs_vs_ortools(quick)),
        ("coverage tours", bench_missions.tours),
        ("tours vs networkx", bench_missions.postman_vs_networkx),
        ("map files", lambda: map_files(quick)),
        ("large map files", lambda: map_file_commands(quick)),
        ("MCAP and rosbag2 export", _export),
        ("sweep", lambda: _sweep(quick)),
        ("fleet shift", lambda: fleet_bench(quick)),
        ("firmware in the loop", lambda: _firmware(quick)),
    ]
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
            p = subprocess.run(
                [sys.executable, "-m", "topotrack", "reproduce", *extra, "--out", out],
                capture_output=True,
                text=True,
                timeout=1800,
            )
            if p.returncode != 0:
                raise RuntimeError(f"topotrack reproduce failed: {p.stderr[-2000:]}")
            times[key] = time.perf_counter() - t0
    return times
