"""The sweep's benchmark figures (for ``topotrack bench``): runs per second of a 1 000-run kinematic
campaign locally and on Ray, and the sweep's overhead per run against calling ``simulate`` directly
on the same batches, measured side by side in one process."""

from __future__ import annotations

import math
import os
import tempfile
import time
from importlib.util import find_spec
from typing import Any

from ..campaigns.campaign import parse_campaign
from ..campaigns.runs import batches, mission_options
from ..campaigns.sweep import run_sweep
from ..maps import load_map
from ..planning.routes import plan_route, start_heading
from ..planning.trajectory import TrajectoryParams, plan_trajectory

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["sweep_bench"]


def _campaign(quick: bool):
    gains = [2.0, 4.0, 6.0, 8.0, 10.0] if not quick else [5.0, 10.0]
    pairs = [[round(0.1 * k, 1), round(1 - 0.1 * k, 1)] for k in range(0, 10, 1 if not quick else 5)]
    return parse_campaign(
        {
            "name": "bench",
            "seeds": 20 if not quick else 5,
            "missions": [{"map": "office", "start": "M'", "goal": "B"}],
            "grid": {"k_r": gains, "weights": pairs, "faults": ["light"], "mode": ["kinematic"]},
        }
    )


def _direct(c) -> float:
    """The same batches as one ``simulate`` call each, as the missions' single leg would make it."""
    from ..maps.track import TrackPath
    from ..planning.waypoints import route_waypoints
    from ..simulation import simulate

    maps: dict[str, Any] = {}
    t0 = time.perf_counter()
    for b in batches(c):
        if b.mission.map not in maps:  # read once, as a user's script would
            maps[b.mission.map] = load_map(b.mission.map)
        m = maps[b.mission.map]
        opts, profile, _ = mission_options(b.cell)
        route = plan_route(m, b.mission.start, b.mission.goal)
        w = route_waypoints(
            m,
            route,
            precision=opts.precision,
            corners=opts.corners,
            tau_m=opts.tau_m,
            spacing_m=opts.spacing_m,
            max_turn_deg=opts.max_turn_deg,
            profile=profile,
        )
        plan = plan_trajectory(
            w,
            start_heading=start_heading(m, route),
            profile=profile,
            params=TrajectoryParams(rotation_speed_m_s=opts.rotation_speed_m_s),
        )
        simulate(
            plan,
            TrackPath.from_route(m, route),
            seeds=list(b.seeds),
            k_r=opts.k_r,
            weights=opts.weights,
            faults=opts.faults,
            config=opts.sim_config(),
            profile=profile,
        )
    return time.perf_counter() - t0


def sweep_bench(quick: bool = False) -> dict[str, Any]:
    """Runs per second in one process, on a pool of one spawned process per core, and on a local Ray
    (None without it); the sweep's fixed cost (a rerun with every batch done: folder, table assembly,
    summary) and its overhead per run: (one-process sweep − fixed cost) ÷ the direct ``simulate``
    calls − 1 (``sweep_overhead_total``: with the fixed cost)."""
    if find_spec("pyarrow") is None:
        return {"sweep_runs": None}
    c = _campaign(quick)
    _direct(c)  # compile or load the kernel, warm the map cache
    with tempfile.TemporaryDirectory() as d:  # and pyarrow: its first Parquet write costs ~0.3 s once
        run_sweep(_campaign(True), d, workers=1)
    direct = min(_direct(c) for _ in range(2))
    out: dict[str, Any] = {"sweep_runs": c.runs, "sweep_direct_s": direct}

    for key, kw in (
        ("one_process", {"workers": 1}),
        ("local", {"workers": os.cpu_count() or 1}),
        ("ray", {"backend": "ray"} if find_spec("ray") else None),
    ):
        if kw is None:
            out[f"sweep_runs_per_s_{key}"] = None
            continue
        with tempfile.TemporaryDirectory() as d:
            r = run_sweep(c, d, **kw)
            # the fixed cost: the same sweep again, every batch done (folder, table assembly, summary)
            fixed = run_sweep(c, d, **kw)["wall_s"] if key == "one_process" else 0.0
        out[f"sweep_runs_per_s_{key}"] = c.runs / r["wall_s"]
        if key == "one_process":
            out["sweep_fixed_s"] = fixed
            out["sweep_overhead_per_run"] = (r["wall_s"] - fixed) / direct - 1.0
            out["sweep_overhead_total"] = r["wall_s"] / direct - 1.0
    out["sweep_per_run_ms_direct"] = 1000 * direct / c.runs if c.runs else math.nan
    return out
