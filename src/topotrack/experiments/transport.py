"""Experiments 4: transport (few points, planned route) and inspection (dense points) on the
three maps (thesis Fig. 4.10–4.15).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from ..execution.weights import OPEN_LOOP, TABLE_4_6
from ..maps.io import load_map
from ..maps.model import TopoMap
from ..maps.track import TrackPath
from ..missions import MissionOptions, run_inspection, run_transport, tour_route
from ..planning.routes import plan_route
from ..planning.spread import spread_waypoints
from ..planning.trajectory import plan_trajectory
from ..planning.waypoints import Waypoints, route_waypoints
from ..simulation.engine import simulate
from .protocol import (
    FACTORY_TOUR,
    LEFT_TRACK_M,
    MODES_TEXT,
    ReproduceConfig,
    behaviours_text,
    finding,
    idealised_config,
    missions_sim,
    modes_behaviours,
    realistic_config,
    start_heading,
    thesis_controller,
    trace,
    track_xy,
)
from .stats import mm, pct, summary_stats
from .verdicts import ON_LINE_M, SEED_SHARE, compare, not_compared, part, verdict

__all__ = ["TRANSPORT_CASES", "INSPECTION_POINTS", "INSPECTION_SPACING_M", "TABLE_TAU_M", "aid_taus", "route_of", "ideal_run", "mission_summary",
           "exp_transport", "exp_inspection"]


TRANSPORT_CASES = (("office", "M'", "B", 15), ("office", "J", "A5", 20), ("piping", "L", "C", 30),
                   ("piping", "I", "T", 21), ("factory", "B", "K", 12), ("factory", "B", "H", 14),
                   ("factory", "B", "E", 12), ("factory", "tour", "", 53))


#: The thesis' inspection point counts (section 4.5) per map.
INSPECTION_POINTS = {"office": 1700, "piping": 1200, "factory": 3100}


#: Dense spacing [m]: the factory tour (67.2 m) in the thesis' 3100 points.
INSPECTION_SPACING_M = 0.0217


#: The aid points' distance from their node in the thesis' tables [m] (Table 4.5, annex E tables
#: E.4, E.8, E.12: e.g. PAUX_CM(2) = (7.9956, 0.00902) beside M = (8, 0)); the text says τ = l.
TABLE_TAU_M = 0.01


def aid_taus() -> tuple[float, float]:
    """The aid-point distances the transports run [m]: the tables' 1 cm, and the text's τ = l (the wheel base)."""
    from ..robot import load_profile

    return TABLE_TAU_M, load_profile().wheel_base_m


def _dead_band_m_s() -> float:
    from ..robot import load_profile

    return load_profile().dead_band_m_s


def _tau_suffix(tau: float) -> str:
    """Variant names: ``high`` at the text's τ = l (the earlier runs' name), ``high@0.01`` otherwise."""
    return "" if tau == aid_taus()[-1] else f"@{tau:g}"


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
            "outcomes": {o: int(sum(r.outcome == o for r in results)) for o in sorted({r.outcome for r in results})},
            "events": dict(sorted(Counter(e["event"] for r in results for e in r.events).items()))}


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


def _transport_like(cfg: ReproduceConfig, inspection: bool) -> dict[str, Any]:
    seeds = list(cfg.seeds)
    cases = TRANSPORT_CASES if not cfg.quick else (TRANSPORT_CASES[0], TRANSPORT_CASES[4])
    out, rows, series = {}, [], {}
    dead_band = _dead_band_m_s()
    for mapname, a, b, n_thesis in cases:
        m = load_map(mapname)
        route = route_of(m, a, b)
        key = f"{mapname}/{a}-{b}" if b else f"{mapname}/tour"
        rec: dict[str, Any] = {"route": list(route.nodes), "ends": [a, b], "thesis_points": INSPECTION_POINTS[mapname] if inspection
                               else n_thesis}
        if inspection:
            variants = {"dense": dict(precision="dense", corners="rotate", spacing_m=INSPECTION_SPACING_M,
                                      max_turn_deg=5.0)}
        else:
            variants = {f"{prec}{_tau_suffix(tau)}": dict(precision=prec, corners="aid-points", max_turn_deg=45.0,
                                                           tau_m=tau)
                        for tau in aid_taus() for prec in ("low", "high")}
        path = TrackPath.from_route(m, route)
        series[key] = {"map": mapname, "track": track_xy(path, 10), "runs": {}}
        for vname, kw in variants.items():
            w = route_waypoints(m, route, **kw)
            ideal, plan = ideal_run(m, route, path, w, seeds[0])
            real, ours = (_drive(m, a, b, route, kw, cfg, sim) for sim in CONTROLLERS.values())
            arcs = [abs(math.degrees(sg.turn_rad)) for sg in plan.segments if sg.kind == "arc"]
            slow = [sg for sg in plan.segments if sg.kind == "arc" and min(abs(sg.v_left), abs(sg.v_right)) < dead_band]
            rec[vname] = {"points": len(w), "arc_turn_deg": summary_stats(arcs),
                          "arcs_under_dead_band": len(slow),
                          "tightest_slow_arc_m": min((abs(sg.radius_m) for sg in slow), default=None),
                          "idealised": {"max_error_m": float(ideal.max_error_m[0]),
                                        "rms_error_m": float(ideal.rms_error_m[0]), "time_s": float(ideal.time_s[0])},
                          "realistic": mission_summary(real), "missions": mission_summary(ours)}
            rr, ro = rec[vname]["realistic"], rec[vname]["missions"]
            if vname != "low" + _tau_suffix(TABLE_TAU_M):  # the figure: nodes only at τ = l, the rest all
                series[key]["runs"][vname] = trace(ideal) | {
                    "label": f"{vname}, idealised: {len(w)} pts, max {mm(float(ideal.max_error_m[0]))}", "style": "-"}
            if vname.startswith("high") or inspection:
                tr = real[0].trace()
                series[key]["runs"][f"{vname} realistic"] = {
                    "x": tr[:, 1].tolist(), "y": tr[:, 2].tolist(), "style": "--",
                    "label": f"{vname}, realistic (thesis' controller) seed {seeds[0]}: {real[0].outcome}, max "
                             f"{mm(real[0].max_error_m)}"}
            rows.append({"map": mapname, "case": key, "waypoints": vname, "points": len(w), "tau_m": kw.get("tau_m"),
                         "thesis_points": rec["thesis_points"],
                         "ideal_max_error_m": float(ideal.max_error_m[0]), "ideal_time_s": float(ideal.time_s[0]),
                         "real_reached_share": rr["reached"], "real_on_track_share": rr["on_track"],
                         "real_max_error_median_m": rr["max_error_m"]["median"],
                         "real_max_error_p90_m": rr["max_error_m"]["p90"], "real_time_median_s": rr["time_s"]["median"],
                         "missions_reached_share": ro["reached"], "missions_on_track_share": ro["on_track"],
                         "missions_max_error_median_m": ro["max_error_m"]["median"],
                         "missions_time_median_s": ro["time_s"]["median"]})
        if not inspection:
            rec["thesis-count"] = _thesis_count(m, route, path, n_thesis, seeds[0])
            rows.append({"map": mapname, "case": key, "waypoints": "thesis-count", "points": rec["thesis-count"]["points"],
                         "tau_m": aid_taus()[-1], "thesis_points": n_thesis,
                         "ideal_max_error_m": rec["thesis-count"]["idealised"]["max_error_m"],
                         "ideal_time_s": rec["thesis-count"]["idealised"]["time_s"]})
        out[key] = rec
    return {"results": out, "rows": rows, "series": series, "seeds": seeds}


def _thesis_count(m: TopoMap, route, path: TrackPath, n: int, seed: int) -> dict[str, Any]:
    """The route at the thesis' own point count (section 4.5): the nodes, aid points at τ = l where the turn
    exceeds 45°, and control points spread over the track by length up to ``n`` (idealised, open loop)."""
    base = route_waypoints(m, route, precision="low", corners="aid-points", max_turn_deg=45.0, tau_m=aid_taus()[-1])
    w = spread_waypoints(base, route, path, n)
    ideal, _ = ideal_run(m, route, path, w, seed, record=None)
    return {"points": len(w), "points_asked": n, "idealised": {"max_error_m": float(ideal.max_error_m[0]),
                                                               "time_s": float(ideal.time_s[0])}}


def _behaviours() -> dict[str, list[str]]:
    return modes_behaviours(idealised=idealised_config(), **CONTROLLERS)


def _realistic_text(r: dict[str, Any]) -> str:
    return (MODES_TEXT["realistic"] + f" — Table 4.6 weights, light faults, {len(r['seeds'])} seeds, the full AuRA "
            "mission; beside it, labelled 'missions', the same runs with " + behaviours_text(CONTROLLERS["missions"]))


def exp_transport(cfg: ReproduceConfig) -> dict[str, Any]:
    r = _transport_like(cfg, inspection=False)
    out = r["results"]
    taus = aid_taus()
    counts = ", ".join(f"{k.split('/')[1]} {v['high']['points']} ({v['thesis_points']})" for k, v in out.items())
    findings = [finding("points used per route (thesis count in brackets)", "high precision: " + counts,
                        not_compared("the thesis does not say how it chose its points"),
                        "ours are every control point of the edges")]
    for tau in taus:
        findings += _transport_findings(out, tau)
    findings.append(_count_finding(out))
    return {
        "title": "Transport: few points on a planned route (Fig. 4.10–4.12)",
        "protocol": "Plan the route (Dijkstra, default tie-break), take its nodes (low precision) or its edges' "
                    "control points (high), with aid points where the turn exceeds 45°, at the tables' "
                    f"{TABLE_TAU_M * 100:g} cm from the node and at the text's τ = l, plan one arc per point and "
                    "drive it: office M'→B and J→A5, piping L→C and I→T, factory B→K, B→H, B→E and the tour "
                    "B–C–M–J–K–L–M–G–H–I–M–D–E–F–M–A–B.",
        "modes": MODES_TEXT["idealised"] + " — open loop, as in section 4.5 (figures); " + _realistic_text(r),
        "behaviours": _behaviours(),
        "parameters": {"cases": [list(c) for c in TRANSPORT_CASES], "corners": "aid-points", "tau": "l",
                       "aid_tau_m": list(taus), "max_turn_deg": 45.0, "realistic_faults": "light"},
        "results": out, "findings": findings, "tables": {"transport": r["rows"]}, "series": r["series"],
    }


def _transport_findings(out: dict[str, Any], tau: float) -> list[dict[str, str]]:
    hi, lo = "high" + _tau_suffix(tau), "low" + _tau_suffix(tau)
    hi_ideal = {k.split("/")[1]: v[hi]["idealised"]["max_error_m"] for k, v in out.items()}
    lo_ideal = [v[lo]["idealised"]["max_error_m"] for v in out.values()]
    hi_real = {k.split("/")[1]: v[hi]["realistic"] for k, v in out.items()}
    hi_ours = {k.split("/")[1]: v[hi]["missions"] for k, v in out.items()}
    events: Counter[str] = Counter()
    for h in hi_real.values():
        events.update(h["events"])
    slow = sum(v[hi]["arcs_under_dead_band"] for v in out.values())
    radii = [v[hi]["tightest_slow_arc_m"] for v in out.values() if v[hi]["tightest_slow_arc_m"] is not None]
    label = f"aid points {tau * 100:g} cm from the node" + (" (the tables)" if tau == TABLE_TAU_M else " (τ = l)")
    v = verdict("on-line", [part(k, e <= ON_LINE_M, mm(e)) for k, e in hi_ideal.items()])
    n_ok = sum(e <= ON_LINE_M for e in hi_ideal.values())
    return [
        finding(f"despite few points, the planned trajectory is precise enough to follow the line (open loop) — "
                f"{label}",
                f"idealised, high precision: {n_ok}/{len(hi_ideal)} routes within {ON_LINE_M * 1000:g} mm (max error "
                f"{mm(min(hi_ideal.values()))}–{mm(max(hi_ideal.values()))}); low precision (nodes only): "
                f"{mm(min(lo_ideal))}–{mm(max(lo_ideal))}", v,
                "" if v.agree == "yes" else
                "one arc per point ends at heading θ + 2φ: a heading error e at one point becomes −e at the next "
                "(exactly so on a circle), it never decays, so on a curve the heading swings about each chord (median "
                "|γ| per arc " + ", ".join(f"{x[hi]['arc_turn_deg']['median']:.0f}°" for x in out.values())
                + ") and each arc bulges off the line by centimetres" + ("; aid points at τ = l cut every corner by "
                                                                         "construction" if tau > TABLE_TAU_M else "")),
        finding(f"(realistic, the thesis' controller) the same few points with the hybrid controller — {label}",
                f"reached the goal in {pct(np.mean([h['reached'] for h in hi_real.values()]))} of route × seed runs; "
                + ", ".join(f"{k} {pct(h['reached'])}" for k, h in hi_real.items()),
                not_compared("the thesis ran its transports in simulation as planned, not with our robot"),
                _outcomes_text(hi_real) + ". "
                + (f"{slow} arcs of these plans command a wheel under the motors' {_dead_band_m_s():g} m/s dead band "
                   f"(the tightest R = {min(radii) * 100:.1f} cm, between the two aid points of a corner), where the "
                   "robot can stall. " if slow and events.get("stalled") else "")
                + ("The zig-zag of the sparse one-arc plan swings the sensors off the line for longer than the "
                   f"{realistic_config().lost_after_s:g} s that count as lost, and this controller does not search "
                   f"for it; P_line = {TABLE_4_6.free.line:g} cannot pull the robot back in time"
                   if events.get("lost") else "")),
        finding(f"(ours) the same runs with topotrack's missions ({', '.join(_behaviours()['missions'])}) — {label}",
                f"reached the goal in {pct(np.mean([h['reached'] for h in hi_ours.values()]))} of route × seed runs "
                f"(the thesis' controller: {pct(np.mean([h['reached'] for h in hi_real.values()]))}); "
                + ", ".join(f"{k} {pct(h['reached'])}" for k, h in hi_ours.items()),
                not_compared("our behaviours, beyond the thesis"), _outcomes_text(hi_ours)),
    ]


def _count_finding(out: dict[str, Any]) -> dict[str, str]:
    """The precision claim again, at the thesis' own point counts (15, 20, 30, 21, 12, 14, 12, 53)."""
    c = {k.split("/")[1]: v["thesis-count"] for k, v in out.items()}
    hi = {k.split("/")[1]: v["high"]["idealised"]["max_error_m"] for k, v in out.items()}
    v = verdict("on-line", [part(f"{k} at {x['points']} points", x["idealised"]["max_error_m"] <= ON_LINE_M,
                                 mm(x["idealised"]["max_error_m"])) for k, x in c.items()])
    return finding("the transports at the thesis' own point counts: precise enough to follow the line (open loop)",
                   "idealised max error at the thesis' count (nodes, aid points at τ = l over 45°, the rest spread "
                   "by length; ours with every control point in brackets): "
                   + ", ".join(f"{k} {x['points']} pts {mm(x['idealised']['max_error_m'])} ({mm(hi[k])})"
                               + ("" if x["points"] == x["points_asked"] else f" [asked {x['points_asked']}: fewer than "
                                                                               "the nodes and aid points]")
                               for k, x in c.items()), v,
                   "" if v.agree == "yes" else "the thesis does not say where its points were (spread by length "
                   "here); the error at its count ÷ ours: " + ", ".join(
                       f"{k} {x['idealised']['max_error_m'] / hi[k]:.2f}" for k, x in c.items())
                   + " — the aid points at τ = l cut the corners whatever the count")


def _outcomes_text(runs: dict[str, dict[str, Any]]) -> str:
    """The outcomes and events of a variant's runs over every route, in words."""
    outcomes: Counter[str] = Counter()
    events: Counter[str] = Counter()
    for h in runs.values():
        outcomes.update(h["outcomes"])
        events.update(h["events"])
    return ("outcomes: " + ", ".join(f"{o} {n}" for o, n in sorted(outcomes.items())) + " (events: "
            + (", ".join(f"{o} {n}" for o, n in sorted(events.items())) or "none") + ")")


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
        "modes": MODES_TEXT["idealised"] + " — open loop (figures); " + _realistic_text(r),
        "behaviours": _behaviours(),
        "parameters": {"spacing_m": INSPECTION_SPACING_M, "corners": "rotate", "max_turn_deg": 5.0,
                       "realistic_faults": "light"},
        "results": out,
        "findings": [
            finding("inspection used about 1700 / 1200 / 3100 points (office / piping / factory)", counts,
                    not_compared("the thesis' inspection tours are not given"),
                    "we drive the transport routes densely"),
            finding("with dense points the robot follows the track with minimal deviation",
                    f"idealised max error {mm(min(ideal))}–{mm(max(ideal))}; realistic: on track in "
                    f"{pct(on)} of route × seed runs, median max error "
                    + ", ".join(f"{k.split('/')[1]} {mm(h['max_error_m']['median'])}" for k, h in zip(out, real)),
                    verdict("on-line", [part(f"{k.split('/')[1]} idealised", e <= ON_LINE_M, mm(e))
                                        for k, e in zip(out, ideal)]
                            + [part(f"{k.split('/')[1]} realistic", h["on_track"] >= SEED_SHARE, pct(h["on_track"]))
                               for k, h in zip(out, real)])),
            finding(f"(ours) the same runs with topotrack's missions ({', '.join(_behaviours()['missions'])})",
                    "on track in " + ", ".join(f"{k.split('/')[1]} {pct(v['dense']['missions']['on_track'])}"
                                               for k, v in out.items())
                    + f" (the thesis' controller: {pct(on)} over all)",
                    not_compared("our behaviours, beyond the thesis"),
                    _outcomes_text({k: v["dense"]["missions"] for k, v in out.items()})),
            _slower_finding(cfg, out),
        ],
        "tables": {"inspection": r["rows"]}, "series": r["series"],
    }


def _slower_finding(cfg: ReproduceConfig, out: dict[str, Any]) -> dict[str, str]:
    """§4.5: inspection's many points 'increase the execution time of the path' — against the transport's
    high-precision points at τ = l on the same route (idealised, noise-free: the compare rule)."""
    kw = dict(precision="high", corners="aid-points", max_turn_deg=45.0, tau_m=aid_taus()[-1])
    times = {}
    for key, rec in out.items():
        m = load_map(key.split("/")[0])
        route = route_of(m, *rec["ends"])
        ideal, _ = ideal_run(m, route, TrackPath.from_route(m, route), route_waypoints(m, route, **kw),
                             cfg.seeds[0], record=None)
        times[key.split("/")[1]] = (rec["dense"]["idealised"]["time_s"], float(ideal.time_s[0]))
    v = verdict("compare", [part(f"{k} slower", compare(d, t) > 0, f"{d:.1f} s dense vs {t:.1f} s transport")
                            for k, (d, t) in times.items()])
    return finding("inspection's dense points increase the execution time of the path (§4.5, 'aumentando o tempo "
                   "de execução do percurso')",
                   "idealised drive time, dense vs the transport's high-precision points (τ = l): "
                   + ", ".join(f"{k} {d:.1f} / {t:.1f} s" for k, (d, t) in times.items()), v,
                   "" if v.agree == "yes" else
                   "dense time ÷ transport time: " + ", ".join(f"{k} {d / t:.2f}" for k, (d, t) in times.items())
                   + " — the same track at the same speed law, so the dense runs are not slower (the thesis gives "
                   "no times)")

