"""Experiment 7: annex G's rose tour A→F→E→D→A with 17, 41 and 124 control points, aid points at
0.1, 0.2 and 0.3 m from the centre node.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..execution.schemas import OPEN_LOOP, TABLE_4_6
from ..maps.io import load_map
from ..maps.track import TrackPath
from ..missions import tour_route
from ..planning.spread import rose_waypoints
from ..planning.trajectory import plan_trajectory
from ..simulation.engine import simulate
from .protocol import (FACTORY_TOUR, LEFT_TRACK_M, MODES_TEXT, ReproduceConfig, finding, idealised_config,
                       realistic_config, start_heading, trace, track_xy)
from .stats import mm, summary_stats

__all__ = ["exp_rose"]


def exp_rose(cfg: ReproduceConfig) -> dict[str, Any]:
    m = load_map("factory")
    route = tour_route(m, FACTORY_TOUR)
    path = TrackPath.from_route(m, route)
    heading = start_heading(m, route)
    seeds = list(cfg.seeds)
    cases = [("17 points, through C", 17, None, False), ("41 points, aid 0.1", 41, 0.1, False),
             ("124 points, aid 0.1", 124, 0.1, False), ("124 points, aid 0.2", 124, 0.2, False),
             ("124 points, aid 0.3", 124, 0.3, False), ("124 points, rotate at C", 124, None, True)]
    out, rows, series = {}, [], {"track": track_xy(path, 10), "runs": {}, "points": {}}
    for label, n, aid, rot in cases:
        w = rose_waypoints(m, route, path, n, aid, rot)
        plan = plan_trajectory(w, start_heading=heading)
        ideal = simulate(plan, path, seeds=[seeds[0]], weights=OPEN_LOOP, config=idealised_config(0.05))
        real = simulate(plan, path, seeds=seeds, weights=TABLE_4_6, faults=cfg.fault("light"), config=realistic_config())
        # the error near the centre node: how close the robot passes to C (M in our factory map)
        c = ideal.columns(0)
        cx, cy = m.node("M").xy
        near_c = float(np.min(np.hypot(c["x_m"] - cx, c["y_m"] - cy)))
        rec = {"points": len(w), "plan_time_s": plan.duration_s,
               "idealised": {"max_error_m": float(ideal.max_error_m[0]), "rms_error_m": float(ideal.rms_error_m[0]),
                             "time_s": float(ideal.time_s[0]), "closest_to_centre_m": near_c},
               "realistic": {"max_error_m": summary_stats(real.max_error_m), "time_s": summary_stats(real.time_s),
                             "completed": float(np.mean(real.completed)),
                             "on_track": float(np.mean(real.max_error_m <= LEFT_TRACK_M))}}
        out[label] = rec
        series["runs"][label] = trace(ideal)
        series["points"][label] = {"x": w.xy[:, 0].tolist(), "y": w.xy[:, 1].tolist()}
        rows.append({"case": label, "points": len(w), "aid_m": aid or 0.0, "rotate": rot,
                     "ideal_max_error_m": rec["idealised"]["max_error_m"], "ideal_time_s": rec["idealised"]["time_s"],
                     "ideal_closest_to_centre_m": near_c, "real_completed_share": rec["realistic"]["completed"],
                     "real_max_error_median_m": rec["realistic"]["max_error_m"]["median"],
                     "real_on_track_share": rec["realistic"]["on_track"]})
    e = {k: v["idealised"]["max_error_m"] for k, v in out.items()}
    t = {k: v["idealised"]["time_s"] for k, v in out.items()}
    k17, k41, k124 = "17 points, through C", "41 points, aid 0.1", "124 points, aid 0.1"
    a1, a2, a3 = (f"124 points, aid 0.{d}" for d in (1, 2, 3))
    rot = "124 points, rotate at C"
    findings = [
        finding("17 points: the robot passes through all of them but leaves the path; 41 and 124 follow it; more "
                 "points, more precision",
                 f"idealised max error: 17 → {mm(e[k17])}, 41 → {mm(e[k41])}, 124 → {mm(e[k124])}",
                 "yes" if e[k17] > e[k41] > e[k124] else ("partly" if e[k17] > e[k124] else "no")),
        finding("aid points 0.2 from C are more accurate than 0.1 or 0.3; 0.3 passes far from C",
                 f"idealised max error: 0.1 → {mm(e[a1])}, 0.2 → {mm(e[a2])}, 0.3 → {mm(e[a3])}; closest "
                 f"approach to C: " + ", ".join(f"{d} → {mm(out[k]['idealised']['closest_to_centre_m'])}"
                                               for d, k in (("0.1", a1), ("0.2", a2), ("0.3", a3))),
                 "yes" if e[a2] < min(e[a1], e[a3]) and e[a3] > e[a1] else
                 ("partly" if e[a3] > e[a2] else "no"),
                 "" if e[a2] < min(e[a1], e[a3]) else
                 "the aid points sit on our smooth track; a 0.1 m cut of a 45° crossing is already small"),
        finding("rotating at C is more accurate but takes longer",
                 f"rotate: {mm(e[rot])}, {t[rot]:.0f} s vs aid 0.1: {mm(e[a1])}, {t[a1]:.0f} s",
                 "yes" if e[rot] < e[a1] and t[rot] > t[a1] else "partly"),
    ]
    return {
        "title": "Annex G: the four-petal rose A→F→E→D→A",
        "protocol": "The article's rose is our factory map (the thesis' Fig. 3.3): its tour B–C–M–J–K–L–M–G–H–I–M–"
                    "D–E–F–M–A–B visits the four petal tips through the centre M (the article's C). Control points: "
                    "the 17 nodes, or the nodes plus points spread over the edges by length (41, 124 in all); at "
                    "the four passes through the centre, the node is replaced by two aid points 0.1, 0.2 or 0.3 m "
                    "along the track before and after it, or kept and turned in place.",
        "modes": MODES_TEXT["idealised"] + " — open loop, as the article (figures); " + MODES_TEXT["realistic"]
                 + f" — Table 4.6, light faults, {len(seeds)} seeds (table).",
        "parameters": {"tour": list(FACTORY_TOUR), "cases": [[c[0], c[1], c[2], c[3]] for c in cases],
                       "centre": "M", "realistic_faults": "light"},
        "results": out, "findings": findings, "tables": {"rose": rows}, "series": series,
    }
