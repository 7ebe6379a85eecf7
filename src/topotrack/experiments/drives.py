"""Experiments 4's runs: the thesis' transport routes (and the factory tour) driven at each point
density, idealised and with both realistic controllers — what the transport (:mod:`.transport`) and
inspection (:mod:`.inspection`) experiments judge (thesis Fig. 4.10–4.15).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from ..execution.weights import OPEN_LOOP
from ..maps.io import load_map
from ..maps.model import TopoMap
from ..maps.track import TrackPath
from ..missions import MissionOptions, run_inspection, run_transport, tour_route
from ..planning.routes import plan_route
from ..planning.spread import spread_waypoints
from ..planning.trajectory import plan_trajectory
from ..planning.waypoints import Waypoints, route_waypoints
from ..robot import load_profile
from ..simulation.engine import simulate
from .protocol import (
    FACTORY_TOUR,
    LEFT_TRACK_M,
    MODES_TEXT,
    ReproduceConfig,
    behaviours_text,
    idealised_config,
    missions_sim,
    modes_behaviours,
    start_heading,
    thesis_controller,
    trace,
    track_xy,
)
from .stats import mm, summary_stats

__all__ = [
    "TRANSPORT_CASES",
    "INSPECTION_POINTS",
    "INSPECTION_SPACING_M",
    "TABLE_TAU_M",
    "CONTROLLERS",
    "aid_taus",
    "dead_band_m_s",
    "tau_suffix",
    "route_of",
    "ideal_run",
    "mission_summary",
    "transport_like",
    "controller_behaviours",
    "realistic_text",
    "outcomes_text",
]

TRANSPORT_CASES = (
    ("office", "M'", "B", 15),
    ("office", "J", "A5", 20),
    ("piping", "L", "C", 30),
    ("piping", "I", "T", 21),
    ("factory", "B", "K", 12),
    ("factory", "B", "H", 14),
    ("factory", "B", "E", 12),
    ("factory", "tour", "", 53),
)


#: The thesis' inspection point counts (section 4.5) per map.
INSPECTION_POINTS = {"office": 1700, "piping": 1200, "factory": 3100}


#: Dense spacing [m]: the factory tour (67.2 m) in the thesis' 3100 points.
INSPECTION_SPACING_M = 0.0217


#: The aid points' distance from their node in the thesis' tables [m] (Table 4.5, annex E tables
#: E.4, E.8, E.12: e.g. PAUX_CM(2) = (7.9956, 0.00902) beside M = (8, 0)); the text says τ = l.
TABLE_TAU_M = 0.01


def aid_taus() -> tuple[float, float]:
    """The aid-point distances the transports run [m]: the tables' 1 cm, and the text's τ = l (the wheel base)."""

    return TABLE_TAU_M, load_profile().wheel_base_m


def dead_band_m_s() -> float:

    return load_profile().dead_band_m_s


def tau_suffix(tau: float) -> str:
    """Variant names: ``high`` at the text's τ = l (the earlier runs' name), ``high@0.01`` otherwise."""
    return "" if tau == aid_taus()[-1] else f"@{tau:g}"


def route_of(m: TopoMap, a: str, b: str):
    return tour_route(m, FACTORY_TOUR) if a == "tour" else plan_route(m, a, b)


def ideal_run(m: TopoMap, route, path: TrackPath, w: Waypoints, seed: int, record: float | None = 0.05):
    plan = plan_trajectory(w, start_heading=start_heading(m, route))
    return simulate(plan, path, seeds=[seed], weights=OPEN_LOOP, config=idealised_config(record)), plan


def mission_summary(results) -> dict[str, Any]:
    return {
        "reached": float(np.mean([r.reached for r in results])),
        "on_track": float(np.mean([r.max_error_m <= LEFT_TRACK_M for r in results])),
        "max_error_m": summary_stats([r.max_error_m for r in results]),
        "rms_error_m": summary_stats([r.rms_error_m for r in results]),
        "time_s": summary_stats([r.time_s for r in results]),
        "outcomes": {o: int(sum(r.outcome == o for r in results)) for o in sorted({r.outcome for r in results})},
        "events": dict(sorted(Counter(e["event"] for r in results for e in r.events).items())),
    }


#: The two realistic controllers the missions run: the thesis' (``realistic``, what its results are
#: compared with) and ours beside it (``missions``: closed rotations, goal-mark stop, lost-line search).
CONTROLLERS = {"realistic": thesis_controller(missions_sim(0.1)), "missions": missions_sim(0.1)}


def _drive(m: TopoMap, a: str, b: str, route, kw: dict[str, Any], cfg: ReproduceConfig, sim) -> list:
    """The realistic runs of one variant on every seed with the controller ``sim``: a tour (``a`` =
    "tour") and dense points as an inspection of the route's nodes, the rest as a transport a → b."""
    opts = MissionOptions(sim=sim, faults=cfg.fault("light"), **kw)
    if a == "tour" or kw.get("precision") == "dense":
        return run_inspection(m, route.nodes, seeds=list(cfg.seeds), options=opts)
    return run_transport(m, a, b, seeds=list(cfg.seeds), options=opts)


def transport_like(cfg: ReproduceConfig, inspection: bool) -> dict[str, Any]:
    seeds = list(cfg.seeds)
    cases = TRANSPORT_CASES if not cfg.quick else (TRANSPORT_CASES[0], TRANSPORT_CASES[4])
    out, rows, series = {}, [], {}
    dead_band = dead_band_m_s()
    for mapname, a, b, n_thesis in cases:
        m = load_map(mapname)
        route = route_of(m, a, b)
        key = f"{mapname}/{a}-{b}" if b else f"{mapname}/tour"
        rec: dict[str, Any] = {
            "route": list(route.nodes),
            "ends": [a, b],
            "thesis_points": INSPECTION_POINTS[mapname] if inspection else n_thesis,
        }
        if inspection:
            variants = {
                "dense": dict(precision="dense", corners="rotate", spacing_m=INSPECTION_SPACING_M, max_turn_deg=5.0)
            }
        else:
            variants = {
                f"{prec}{tau_suffix(tau)}": dict(precision=prec, corners="aid-points", max_turn_deg=45.0, tau_m=tau)
                for tau in aid_taus()
                for prec in ("low", "high")
            }
        path = TrackPath.from_route(m, route)
        series[key] = {"map": mapname, "track": track_xy(path, 10), "runs": {}}
        for vname, kw in variants.items():
            w = route_waypoints(m, route, **kw)
            ideal, plan = ideal_run(m, route, path, w, seeds[0])
            real, ours = (_drive(m, a, b, route, kw, cfg, sim) for sim in CONTROLLERS.values())
            arcs = [abs(math.degrees(sg.turn_rad)) for sg in plan.segments if sg.kind == "arc"]
            slow = [sg for sg in plan.segments if sg.kind == "arc" and min(abs(sg.v_left), abs(sg.v_right)) < dead_band]
            rec[vname] = {
                "points": len(w),
                "arc_turn_deg": summary_stats(arcs),
                "arcs_under_dead_band": len(slow),
                "tightest_slow_arc_m": min((abs(sg.radius_m) for sg in slow), default=None),
                "idealised": {
                    "max_error_m": float(ideal.max_error_m[0]),
                    "rms_error_m": float(ideal.rms_error_m[0]),
                    "time_s": float(ideal.time_s[0]),
                },
                "realistic": mission_summary(real),
                "missions": mission_summary(ours),
            }
            rr, ro = rec[vname]["realistic"], rec[vname]["missions"]
            if vname != "low" + tau_suffix(TABLE_TAU_M):  # the figure: nodes only at τ = l, the rest all
                series[key]["runs"][vname] = trace(ideal) | {
                    "label": f"{vname}, idealised: {len(w)} pts, max {mm(float(ideal.max_error_m[0]))}",
                    "style": "-",
                }
            if vname.startswith("high") or inspection:
                tr = real[0].trace()
                series[key]["runs"][f"{vname} realistic"] = {
                    "x": tr[:, 1].tolist(),
                    "y": tr[:, 2].tolist(),
                    "style": "--",
                    "label": f"{vname}, realistic (thesis' controller) seed {seeds[0]}: {real[0].outcome}, max "
                    f"{mm(real[0].max_error_m)}",
                }
            rows.append(
                {
                    "map": mapname,
                    "case": key,
                    "waypoints": vname,
                    "points": len(w),
                    "tau_m": kw.get("tau_m"),
                    "thesis_points": rec["thesis_points"],
                    "ideal_max_error_m": float(ideal.max_error_m[0]),
                    "ideal_time_s": float(ideal.time_s[0]),
                    "real_reached_share": rr["reached"],
                    "real_on_track_share": rr["on_track"],
                    "real_max_error_median_m": rr["max_error_m"]["median"],
                    "real_max_error_p90_m": rr["max_error_m"]["p90"],
                    "real_time_median_s": rr["time_s"]["median"],
                    "missions_reached_share": ro["reached"],
                    "missions_on_track_share": ro["on_track"],
                    "missions_max_error_median_m": ro["max_error_m"]["median"],
                    "missions_time_median_s": ro["time_s"]["median"],
                }
            )
        if not inspection:
            rec["thesis-count"] = _thesis_count(m, route, path, n_thesis, seeds[0])
            rows.append(
                {
                    "map": mapname,
                    "case": key,
                    "waypoints": "thesis-count",
                    "points": rec["thesis-count"]["points"],
                    "tau_m": aid_taus()[-1],
                    "thesis_points": n_thesis,
                    "ideal_max_error_m": rec["thesis-count"]["idealised"]["max_error_m"],
                    "ideal_time_s": rec["thesis-count"]["idealised"]["time_s"],
                }
            )
        out[key] = rec
    return {"results": out, "rows": rows, "series": series, "seeds": seeds}


def _thesis_count(m: TopoMap, route, path: TrackPath, n: int, seed: int) -> dict[str, Any]:
    """The route at the thesis' own point count (section 4.5): the nodes, aid points at τ = l where the turn
    exceeds 45°, and control points spread over the track by length up to ``n`` (idealised, open loop)."""
    base = route_waypoints(m, route, precision="low", corners="aid-points", max_turn_deg=45.0, tau_m=aid_taus()[-1])
    w = spread_waypoints(base, route, path, n)
    ideal, _ = ideal_run(m, route, path, w, seed, record=None)
    return {
        "points": len(w),
        "points_asked": n,
        "idealised": {"max_error_m": float(ideal.max_error_m[0]), "time_s": float(ideal.time_s[0])},
    }


def controller_behaviours() -> dict[str, list[str]]:
    return modes_behaviours(idealised=idealised_config(), **CONTROLLERS)


def realistic_text(r: dict[str, Any]) -> str:
    return (
        MODES_TEXT["realistic"] + f" — Table 4.6 weights, light faults, {len(r['seeds'])} seeds, the full AuRA "
        "mission; beside it, labelled 'missions', the same runs with " + behaviours_text(CONTROLLERS["missions"])
    )


def outcomes_text(runs: dict[str, dict[str, Any]]) -> str:
    """The outcomes and events of a variant's runs over every route, in words."""
    outcomes: Counter[str] = Counter()
    events: Counter[str] = Counter()
    for h in runs.values():
        outcomes.update(h["outcomes"])
        events.update(h["events"])
    return (
        "outcomes: "
        + ", ".join(f"{o} {n}" for o, n in sorted(outcomes.items()))
        + " (events: "
        + (", ".join(f"{o} {n}" for o, n in sorted(events.items())) or "none")
        + ")"
    )
