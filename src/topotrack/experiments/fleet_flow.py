"""Beyond the thesis: do the preferred directions ease a fleet's flow? The reason the thesis gives for ν.

Section 3 (eq. 3.1–3.3): every two-way edge gets a preferred direction, ν = 0.5 added to the safety
factor against it, "de forma a facilitar o fluxo caso haja mais robôs" — so that the flow is easier
when there are more robots. The thesis drove one robot; here K = 2…8 robots share the factory for a
shift under ``reservations`` traffic control, carrying the same seeded jobs, once with routes planned
on the map's two-way weights (ν on) and once on each edge's plain length both ways (ν off). Same seed,
same jobs and noise: the runs are paired, and the claim is decided by the ``better`` rule per K
(a one-sided paired Wilcoxon signed-rank test over seeds on the jobs carried per hour).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..fleet.jobs import generate_jobs
from ..fleet.options import JOBS_PER_ROBOT_HOUR, FleetOptions
from ..maps import load_map
from .protocol import ReproduceConfig, behaviours_text, finding, modes_behaviours
from .verdicts import ALPHA, better, part, verdict

# Imported inside the functions that use them: for start-up time, numba loads only when those functions run.

__all__ = ["exp_fleet_flow", "knee"]

#: robots per shift, the shift [h] and how many of the run's seeds (full run; quick run)
_FULL = ((2, 3, 4, 5, 6, 7, 8), 1.0, 10)
_QUICK = ((2, 4), 0.2, 2)
#: a robot more that adds less than this share of throughput is past the knee
KNEE_GAIN = 0.10


def knee(ks: list[int], throughput: list[float], gain: float = KNEE_GAIN) -> int | None:
    """The largest K after which one robot more adds less than ``gain`` of the throughput (``None``:
    every robot added still pays).

    >>> knee([1, 2, 3, 4], [30.0, 55.0, 75.0, 78.0])
    3
    """
    for k, a, b in zip(ks, throughput, throughput[1:]):
        if b < a * (1 + gain):
            return k
    return None


def _knee_text(k: int | None) -> str:
    return "no K in the range" if k is None else f"K = {k}"


def _shift(k: int, seed: int, nu: bool, hours: float) -> dict[str, Any]:
    from ..fleet.runner import run_fleet

    m = load_map("factory")
    o = FleetOptions(robots=k, hours=hours, seed=seed, nu=nu)
    d = run_fleet(m, o, generate_jobs(m, JOBS_PER_ROBOT_HOUR * k, hours, seed)).to_dict()
    return {
        "robots": k,
        "seed": seed,
        "nu": "on" if nu else "off",
        "hours": hours,
        **{
            key: d[key]
            for key in (
                "jobs_released",
                "jobs_done",
                "jobs_per_hour",
                "collisions",
                "deadlocks_detected",
                "deadlocks_unresolved",
                "wait_s_mean",
                "wait_s_p95",
                "distance_m",
            )
        },
    }  # no wall time: the table is the same on every run


def exp_fleet_flow(cfg: ReproduceConfig) -> dict[str, Any]:
    """The factory's throughput and waits with ν on and off, K robots, paired over seeds."""
    ks, hours, n_seeds = _QUICK if cfg.quick else _FULL
    seeds = list(cfg.seeds[:n_seeds])
    rows = [_shift(k, s, nu, hours) for k in ks for s in seeds for nu in (True, False)]
    per: dict[str, Any] = {}
    parts = []
    for k in ks:
        on = np.array([r["jobs_per_hour"] for r in rows if r["robots"] == k and r["nu"] == "on"])
        off = np.array([r["jobs_per_hour"] for r in rows if r["robots"] == k and r["nu"] == "off"])
        w_on = np.array([r["wait_s_mean"] for r in rows if r["robots"] == k and r["nu"] == "on"])
        w_off = np.array([r["wait_s_mean"] for r in rows if r["robots"] == k and r["nu"] == "off"])
        p = better(on, off)
        per[str(k)] = {
            "on": on.tolist(),
            "off": off.tolist(),
            "wait_on_s": w_on.tolist(),
            "wait_off_s": w_off.tolist(),
            "p": p,
        }
        parts.append(
            part(
                f"K = {k}",
                p < ALPHA,
                f"{on.mean():.1f} vs {off.mean():.1f} jobs/h, waits "
                f"{w_on.mean():.1f} vs {w_off.mean():.1f} s, p = {p:.3g}",
            )
        )

    def total(key: str, nu: str) -> float:
        return float(sum(r[key] for r in rows if r["nu"] == nu))

    per_job = {nu: total("distance_m", nu) / max(total("jobs_done", nu), 1.0) for nu in ("on", "off")}
    cycles = {nu: total("deadlocks_detected", nu) for nu in ("on", "off")}
    mean_on = [float(np.mean(per[str(k)]["on"])) for k in ks]
    mean_off = [float(np.mean(per[str(k)]["off"])) for k in ks]
    knees = {"on": knee(list(ks), mean_on), "off": knee(list(ks), mean_off)}
    v = verdict("better", parts)
    gain = [a / b - 1 for a, b in zip(mean_on, mean_off) if b > 0]
    collisions = sum(r["collisions"] for r in rows)
    unresolved = sum(r["deadlocks_unresolved"] for r in rows)
    return {
        "title": "Beyond the thesis: the preferred directions (ν) and a fleet's flow",
        "protocol": f"K = {', '.join(map(str, ks))} robots on the factory for {hours:g} h shifts, reservations "
        f"traffic control, kinematic mode, light faults, jobs drawn at 60 per robot and hour (more than "
        f"the fleet carries); routes on the map's two-way weights (ν on) or on each edge's length both "
        f"ways (ν off); {len(seeds)} seeds, each run twice with the same jobs and noise (paired).",
        "behaviours": modes_behaviours(fleet=_fleet_sim()),
        "modes": "fleet (kinematic, reservations, " + behaviours_text(_fleet_sim()) + "; beyond the thesis)",
        "parameters": {"robots": list(ks), "hours": hours, "seeds": seeds, "traffic": "reservations"},
        "results": {"per_k": per, "knee": knees, "collisions": collisions, "deadlocks_unresolved": unresolved},
        "findings": [
            finding(
                "(section 3, eq. 3.1–3.3) one direction of each two-way edge is preferred (ν = 0.5 against it) "
                '"to ease the flow should there be more robots"',
                "jobs per hour, ν on vs off: "
                + "; ".join(f"K = {k}: {a:.1f} vs {b:.1f}" for k, a, b in zip(ks, mean_on, mean_off))
                + f" (ν on {min(gain):+.0%} to {max(gain):+.0%}); one robot more adds under {KNEE_GAIN:.0%} past "
                f"{_knee_text(knees['on'])} with ν, {_knee_text(knees['off'])} without; track driven per job "
                f"{per_job['on']:.1f} m with ν, {per_job['off']:.1f} m without; cycles of waits {cycles['on']:.0f} "
                f"with ν, {cycles['off']:.0f} without; {collisions} collisions, {unresolved} unresolved deadlocks "
                f"over all {len(rows)} shifts"
                if gain
                else "no throughput to compare",
                v,
                "two effects pull apart: with ν each loop is driven one way, so robots follow each other and meet "
                "head-on (a cycle of waits to break) only where a job pays for the dearer way; but a job against a "
                "loop's direction goes round the loop, so every job is longer. Without ν the routes are the "
                "shortest and meet head-on more often. The track per job and the cycles counted above are the "
                "two sides of that balance",
            )
        ],
        "tables": {"fleet_flow": rows},
        "series": {"fleet_flow": {"ks": list(ks), "per_k": per}},
    }


def _fleet_sim():
    """The controller every robot of the fleet drives with (the fleet's default driving options)."""

    o = FleetOptions()
    return replace(o.driving.sim_config(), mode=o.mode)
