"""Experiments 4: transport (few points, planned route) and inspection (dense points) on the
three maps (thesis Fig. 4.10–4.15).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..execution.schemas import OPEN_LOOP, TABLE_4_6
from ..maps.io import load_map
from ..maps.model import TopoMap
from ..maps.track import TrackPath
from ..missions import MISSION_SIM, MissionOptions, run_inspection, run_transport, tour_route
from ..planning.routes import plan_route
from ..planning.trajectory import plan_trajectory
from ..planning.waypoints import Waypoints, route_waypoints
from ..simulation.engine import simulate
from .protocol import (FACTORY_TOUR, LEFT_TRACK_M, MODES_TEXT, ReproduceConfig, finding, idealised_config,
                       realistic_config, start_heading, trace, track_xy)
from .stats import mm, pct, summary_stats

__all__ = ["TRANSPORT_CASES", "INSPECTION_POINTS", "INSPECTION_SPACING_M", "route_of", "ideal_run", "mission_summary",
           "exp_transport", "exp_inspection"]


TRANSPORT_CASES = (("office", "M'", "B", 15), ("office", "J", "A5", 20), ("piping", "L", "C", 30),
                   ("piping", "I", "T", 21), ("factory", "B", "K", 12), ("factory", "B", "H", 14),
                   ("factory", "B", "E", 12), ("factory", "tour", "", 53))


#: The thesis' inspection point counts (section 4.5) per map.
INSPECTION_POINTS = {"office": 1700, "piping": 1200, "factory": 3100}


#: Dense spacing [m]: the factory tour (67.2 m) in the thesis' 3100 points.
INSPECTION_SPACING_M = 0.0217


def route_of(m: TopoMap, a: str, b: str):
    return tour_route(m, FACTORY_TOUR) if a == "tour" else plan_route(m, a, b)


def ideal_run(m: TopoMap, route, path: TrackPath, w: Waypoints, seed: int, record: float | None = 0.05):
    plan = plan_trajectory(w, start_heading=start_heading(m, route))
    return simulate(plan, path, seeds=[seed], weights=OPEN_LOOP, config=idealised_config(record)), plan


def mission_summary(results) -> dict[str, Any]:
    return {"reached": float(np.mean([r.reached for r in results])),
            "on_track": float(np.mean([r.max_error_m <= LEFT_TRACK_M for r in results])),
            "max_error_m": summary_stats([r.max_error_m for r in results]),
            "rms_error_m": summary_stats([r.rms_error_m for r in results]),
            "time_s": summary_stats([r.time_s for r in results]),
            "outcomes": {o: int(sum(r.outcome == o for r in results)) for o in sorted({r.outcome for r in results})}}


def _transport_like(cfg: ReproduceConfig, inspection: bool) -> dict[str, Any]:
    seeds = list(cfg.seeds)
    cases = TRANSPORT_CASES if not cfg.quick else (TRANSPORT_CASES[0], TRANSPORT_CASES[4])
    out, rows, series = {}, [], {}
    for mapname, a, b, n_thesis in cases:
        m = load_map(mapname)
        route = route_of(m, a, b)
        key = f"{mapname}/{a}-{b}" if b else f"{mapname}/tour"
        rec: dict[str, Any] = {"route": list(route.nodes), "thesis_points": INSPECTION_POINTS[mapname] if inspection
                               else n_thesis}
        if inspection:
            variants = {"dense": dict(precision="dense", corners="rotate", spacing_m=INSPECTION_SPACING_M,
                                      max_turn_deg=5.0)}
        else:
            variants = {"low": dict(precision="low", corners="aid-points", max_turn_deg=45.0),
                        "high": dict(precision="high", corners="aid-points", max_turn_deg=45.0)}
        path = TrackPath.from_route(m, route)
        series[key] = {"map": mapname, "track": track_xy(path, 10), "runs": {}}
        for vname, kw in variants.items():
            w = route_waypoints(m, route, **kw)
            ideal, plan = ideal_run(m, route, path, w, seeds[0])
            opts = MissionOptions(sim=replace(MISSION_SIM, mode="dynamic", record_every_s=0.1), faults=cfg.fault("light"), **kw)
            if inspection or a == "tour":
                real = run_inspection(m, route.nodes, seeds=seeds, options=opts)
            else:
                real = run_transport(m, a, b, seeds=seeds, options=opts)
            arcs = [abs(math.degrees(sg.turn_rad)) for sg in plan.segments if sg.kind == "arc"]
            rec[vname] = {"points": len(w), "arc_turn_deg": summary_stats(arcs),
                          "idealised": {"max_error_m": float(ideal.max_error_m[0]),
                                        "rms_error_m": float(ideal.rms_error_m[0]), "time_s": float(ideal.time_s[0])},
                          "realistic": mission_summary(real)}
            rr = rec[vname]["realistic"]
            series[key]["runs"][vname] = trace(ideal) | {
                "label": f"{vname}, idealised: {len(w)} pts, max {mm(float(ideal.max_error_m[0]))}", "style": "-"}
            tr = real[0].trace()
            series[key]["runs"][f"{vname} realistic"] = {
                "x": tr[:, 1].tolist(), "y": tr[:, 2].tolist(), "style": "--",
                "label": f"{vname}, realistic seed {seeds[0]}: {real[0].outcome}, max {mm(real[0].max_error_m)}"}
            rows.append({"map": mapname, "case": key, "waypoints": vname, "points": len(w),
                         "thesis_points": rec["thesis_points"],
                         "ideal_max_error_m": float(ideal.max_error_m[0]), "ideal_time_s": float(ideal.time_s[0]),
                         "real_reached_share": rr["reached"], "real_on_track_share": rr["on_track"],
                         "real_max_error_median_m": rr["max_error_m"]["median"],
                         "real_max_error_p90_m": rr["max_error_m"]["p90"], "real_time_median_s": rr["time_s"]["median"]})
        out[key] = rec
    return {"results": out, "rows": rows, "series": series, "seeds": seeds}


def exp_transport(cfg: ReproduceConfig) -> dict[str, Any]:
    r = _transport_like(cfg, inspection=False)
    out = r["results"]
    hi_ideal = [v["high"]["idealised"]["max_error_m"] for v in out.values()]
    lo_ideal = [v["low"]["idealised"]["max_error_m"] for v in out.values()]
    hi_real = [v["high"]["realistic"] for v in out.values()]
    reached = np.mean([h["reached"] for h in hi_real])
    n_ok_hi = sum(e <= LEFT_TRACK_M for e in hi_ideal)
    counts = ", ".join(f"{k.split('/')[1]} {v['high']['points']} ({v['thesis_points']})" for k, v in out.items())
    return {
        "title": "Transport: few points on a planned route (Fig. 4.10–4.12)",
        "protocol": "Plan the route (Dijkstra, default tie-break), take its nodes (low precision) or its edges' "
                    "control points (high), with aid points at τ = l where the turn exceeds 45°, plan one arc per "
                    "point and drive it: office M'→B and J→A5, piping L→C and I→T, factory B→K, B→H, B→E and the "
                    "tour B–C–M–J–K–L–M–G–H–I–M–D–E–F–M–A–B.",
        "modes": MODES_TEXT["idealised"] + " — open loop, as in section 4.5 (figures); " + MODES_TEXT["realistic"]
                 + f" — Table 4.6 weights, light faults, {len(r['seeds'])} seeds, full AuRA mission.",
        "parameters": {"cases": [list(c) for c in TRANSPORT_CASES], "corners": "aid-points", "tau": "l",
                       "max_turn_deg": 45.0, "realistic_faults": "light"},
        "results": out,
        "findings": [
            finding("points used per route (thesis count in brackets)", "high precision: " + counts, "n/a",
                     "the thesis does not say how it chose its points; ours are every control point of the edges"),
            finding("despite few points, the planned trajectory is precise enough to follow the line (open loop)",
                     f"idealised, high precision: {n_ok_hi}/{len(hi_ideal)} routes within 10 mm (max error "
                     f"{mm(min(hi_ideal))}–{mm(max(hi_ideal))}); low precision (nodes only): "
                     f"{mm(min(lo_ideal))}–{mm(max(lo_ideal))}",
                     "yes" if n_ok_hi == len(hi_ideal) else ("partly" if n_ok_hi else "no"),
                     "one arc per point ends at heading θ + 2φ: a heading error e at one point becomes −e at the "
                     "next (exactly so on a circle), it never decays, so on a curve the heading swings about each chord "
                     "(median |γ| per arc "
                     + ", ".join(f"{v['high']['arc_turn_deg']['median']:.0f}°" for v in out.values())
                     + ") and each arc bulges off the line by centimetres; aid points at τ = l cut every corner by "
                       "construction (see the aid-points experiment)"),
            finding("(realistic) the same few points with the hybrid controller",
                     f"reached the goal in {pct(reached)} of route × seed runs; "
                     + ", ".join(f"{k.split('/')[1]} {pct(h['reached'])}" for k, h in zip(out, hi_real)),
                     "n/a", "the zig-zag of the sparse one-arc plan swings the sensors off the line for longer "
                            f"than the {realistic_config().lost_after_s:g} s that count as lost; P_line = "
                            f"{TABLE_4_6.free.line:g} cannot pull the robot back in time. The "
                            "same routes on dense points (the inspection experiment) are held in every run"),
        ],
        "tables": {"transport": r["rows"]}, "series": r["series"],
    }


def exp_inspection(cfg: ReproduceConfig) -> dict[str, Any]:
    r = _transport_like(cfg, inspection=True)
    out = r["results"]
    ideal = [v["dense"]["idealised"]["max_error_m"] for v in out.values()]
    real = [v["dense"]["realistic"] for v in out.values()]
    on = np.mean([h["on_track"] for h in real])
    counts = ", ".join(f"{k} {v['dense']['points']}" for k, v in out.items())
    return {
        "title": "Inspection: dense points (Fig. 4.13–4.15)",
        "protocol": f"The transport routes driven on dense points every {INSPECTION_SPACING_M * 100:.2f} cm along "
                    "the track (the spacing that puts the factory tour in the thesis' 3100 points), turning in "
                    "place at kinks of the painted track over 5°.",
        "modes": MODES_TEXT["idealised"] + " — open loop (figures); " + MODES_TEXT["realistic"]
                 + f" — Table 4.6 weights, light faults, {len(r['seeds'])} seeds.",
        "parameters": {"spacing_m": INSPECTION_SPACING_M, "corners": "rotate", "max_turn_deg": 5.0,
                       "realistic_faults": "light"},
        "results": out,
        "findings": [
            finding("inspection used about 1700 / 1200 / 3100 points (office / piping / factory)", counts, "n/a",
                     "the thesis' inspection tours are not given; we drive the transport routes densely"),
            finding("with dense points the robot follows the track with minimal deviation",
                     f"idealised max error {mm(min(ideal))}–{mm(max(ideal))}; realistic: on track in "
                     f"{pct(on)} of route × seed runs, median max error "
                     + ", ".join(f"{k.split('/')[1]} {mm(h['max_error_m']['median'])}" for k, h in zip(out, real)),
                     "yes" if max(ideal) <= LEFT_TRACK_M and on >= 0.9 else "partly"),
        ],
        "tables": {"inspection": r["rows"]}, "series": r["series"],
    }
