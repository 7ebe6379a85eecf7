"""Benchmark of a fleet's shift: wall time of 8 robots for 8 hours, and what its time goes to."""

from __future__ import annotations

import time
from typing import Any

from ..fleet.jobs import generate_jobs
from ..fleet.options import JOBS_PER_ROBOT_HOUR, FleetOptions
from ..maps import load_map
from ..missions.options import MissionOptions
from ..planning.routes import start_heading

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["fleet_bench"]


def _single_robot_rate() -> float:
    """Robot-steps per second of one robot driving the factory tour alone in the kernel (the floor)."""
    from ..experiments.protocol import FACTORY_TOUR
    from ..missions.inspection import tour_route
    from ..missions.legs import leg_plan
    from ..simulation import simulate

    m = load_map("factory")
    r = tour_route(m, FACTORY_TOUR)
    o = MissionOptions()
    path, plan = leg_plan(m, r, o, None, start_heading(m, r))
    cfg = o.sim_config()
    simulate(plan, path, seeds=[0], config=cfg, faults="light")  # warm
    t0 = time.perf_counter()
    res = simulate(plan, path, seeds=[1], config=cfg, faults="light")
    return float(res.time_s[0]) / cfg.dt_s / (time.perf_counter() - t0)


def fleet_bench(quick: bool) -> dict[str, Any]:
    """One reservations shift of 8 robots on the factory (8 h; 0.5 h with ``quick``), kinematic, light faults."""
    from ..fleet.runner import run_fleet

    hours = 0.5 if quick else 8.0
    m = load_map("factory")
    o = FleetOptions(robots=8, hours=hours, seed=1)
    d = run_fleet(m, o, generate_jobs(m, JOBS_PER_ROBOT_HOUR * 8, hours, 1)).to_dict()
    steps = 8 * hours * 3600.0 / 0.001
    rate = steps / d["wall_s"]
    floor = _single_robot_rate()
    return {
        "fleet_hours": hours,
        "fleet_wall_s": d["wall_s"],
        "fleet_8h_wall_s": None if quick else d["wall_s"],
        "fleet_robot_steps_per_s": rate,
        "fleet_vs_one_robot_kernel": rate / floor,
        "fleet_kernel_share": d["kernel_s"] / d["wall_s"],
        "fleet_traffic_share": d["traffic_share"],
        "fleet_setup_share": d["setup_s"] / d["wall_s"],
        "fleet_collisions": d["collisions"],
    }
