"""Experiment 2: aid points at 90° and 60° corners, τ = l, 2l, 3l, and rotation in place
(thesis Fig. 4.7–4.8).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..execution.weights import OPEN_LOOP, TABLE_4_6
from ..maps.shapes import corner_map
from ..maps.track import TrackPath
from ..planning.routes import plan_route
from ..planning.trajectory import TrajectoryParams, plan_trajectory
from ..planning.waypoints import route_waypoints
from ..simulation.engine import simulate
from .protocol import (
    LEFT_TRACK_M,
    MODES_TEXT,
    ReproduceConfig,
    both_modes_behaviours,
    finding,
    idealised_config,
    realistic_config,
    sensor_lead_text,
    trace,
    track_xy,
)
from .stats import mm, pct, spread_mm, summary_stats
from .verdicts import EXACT_M, ON_LINE_M, compare, not_compared, part, verdict

__all__ = ["exp_aid_points"]


def _corner_cases(cfg: ReproduceConfig, l_m: float) -> list[tuple[str, dict[str, Any]]]:
    cases = [(f"tau={k}l", {"corners": "aid-points", "tau_m": k * l_m}) for k in (1, 2, 3)]
    cases.append(("rotate", {"corners": "rotate", "tau_m": None}))
    return cases


def exp_aid_points(cfg: ReproduceConfig) -> dict[str, Any]:
    from ..robot import load_profile

    l_m = load_profile().wheel_base_m
    seeds = list(cfg.seeds)
    out: dict[str, Any] = {}
    rows, series = [], {}
    for turn in (90.0, 60.0):
        m = corner_map(turn)
        route = plan_route(m, "A", "C")
        path = TrackPath.from_route(m, route)
        series[f"{turn:g}"] = {"track": track_xy(path, 2), "runs": {}}
        for label, kw in _corner_cases(cfg, l_m):
            w = route_waypoints(m, route, precision="high", max_turn_deg=45.0, **kw)
            plan = plan_trajectory(w, start_heading=0.0)
            ideal = simulate(plan, path, seeds=[seeds[0]], weights=OPEN_LOOP, config=idealised_config(0.02))
            code = simulate(plan_trajectory(w, start_heading=0.0, params=TrajectoryParams.for_speed_law("code")),
                            path, seeds=[seeds[0]], weights=OPEN_LOOP, config=idealised_config())
            real = simulate(plan, path, seeds=seeds, weights=TABLE_4_6, faults=cfg.fault("light"),
                            config=realistic_config())
            rec = {
                "idealised": {"max_error_m": float(ideal.max_error_m[0]), "rms_error_m": float(ideal.rms_error_m[0]),
                              "time_s": float(ideal.time_s[0]), "waypoints": len(w)},
                "idealised_code_speed_law": {"max_error_m": float(code.max_error_m[0]), "time_s": float(code.time_s[0])},
                "realistic": {"max_error_m": summary_stats(real.max_error_m), "rms_error_m": summary_stats(real.rms_error_m),
                              "time_s": summary_stats(real.time_s), "completed": float(np.mean(real.completed)),
                              "on_track": float(np.mean(real.max_error_m <= LEFT_TRACK_M))},
                "plan_time_s": plan.duration_s,
            }
            out[f"{turn:g}deg/{label}"] = rec
            series[f"{turn:g}"]["runs"][label] = trace(ideal)
            rows.append({"turn_deg": turn, "case": label, "tau_m": kw["tau_m"] if kw["tau_m"] else 0.0,
                         "ideal_max_error_m": rec["idealised"]["max_error_m"],
                         "ideal_rms_error_m": rec["idealised"]["rms_error_m"], "ideal_time_s": rec["idealised"]["time_s"],
                         "ideal_code_law_time_s": rec["idealised_code_speed_law"]["time_s"],
                         "real_max_error_median_m": rec["realistic"]["max_error_m"]["median"],
                         "real_max_error_p90_m": rec["realistic"]["max_error_m"]["p90"],
                         "real_time_median_s": rec["realistic"]["time_s"]["median"],
                         "real_on_track_share": rec["realistic"]["on_track"]})
    findings = []
    for turn in ("90", "60"):
        findings += _corner_findings(turn, out)
    r90 = out["90deg/tau=1l"]["realistic"]
    findings.append(finding(
        "(not studied in the thesis) the same corners on the realistic robot with Table 4.6 and light faults",
        f"90°, τ = l: max error {spread_mm(r90['max_error_m'])}, on track in {pct(r90['on_track'])} of "
        f"{len(seeds)} seeds; rotate: {spread_mm(out['90deg/rotate']['realistic']['max_error_m'])}",
        not_compared("not studied in the thesis"), f"the line sensors sit {sensor_lead_text()} ahead of the axle and see the outgoing line early, so "
               "follow-line and the aid-point arc turn twice"))
    return {
        "title": "Aid points at sharp corners (Fig. 4.7, 4.8)",
        "protocol": f"Two 1 m straights meeting at a 90° and a 60° turn. Waypoints: the control points, with the "
                    f"corner node replaced by two aid points at τ = l, 2l, 3l (l = {l_m} m) on the track before and "
                    "after it, or kept and turned in place. One arc per waypoint. Error = lateral distance of the "
                    "axle to the painted corner.",
        "behaviours": both_modes_behaviours(),
        "modes": MODES_TEXT["idealised"] + " — open loop, as in section 4.3 (the figures); "
                 + MODES_TEXT["realistic"] + f" — Table 4.6 weights, light faults, {len(seeds)} seeds (table only). "
                 "The idealised runs are repeated with annex F.2's speed law (V_m = 0.3|R| + 0.01 m/s) for the timings.",
        "parameters": {"turns_deg": [90, 60], "leg_m": 1.0, "l_m": l_m, "tau_m": [l_m, 2 * l_m, 3 * l_m],
                       "realistic_faults": "light", "speed_laws": {k: TrajectoryParams.for_speed_law(k).__dict__
                                                                    for k in ("text", "code")}},
        "results": out, "findings": findings, "tables": {"aid_points": rows}, "series": series,
    }


def _corner_findings(turn: str, out: dict[str, Any]) -> list[dict[str, str]]:
    tp, cp = TrajectoryParams(), TrajectoryParams.for_speed_law("code")
    err = {lab: out[f"{turn}deg/{lab}"]["idealised"]["max_error_m"] for lab in ("tau=1l", "tau=2l", "tau=3l", "rotate")}
    taus = [k for k in err if k != "rotate"]
    rows = [finding(
        f"{turn}° corner: no aid-point trajectory follows the track exactly; τ = l is precise; larger τ is "
        "worse (Fig. 4.7–4.8)",
        "idealised max error " + ", ".join(f"{k} {mm(err[k])}" for k in taus),
        verdict(("on-line", "compare"), [
            part("none exact", min(err[k] for k in taus) > EXACT_M, f"least {mm(min(err[k] for k in taus))}"),
            part("τ = l precise", err["tau=1l"] <= ON_LINE_M, mm(err["tau=1l"])),
            part("2l worse than l", compare(err["tau=2l"], err["tau=1l"]) > 0),
            part("3l worse than 2l", compare(err["tau=3l"], err["tau=2l"]) > 0)]),
        "" if err["tau=1l"] <= ON_LINE_M else "an aid point τ along the track before and after the node cuts the "
        "corner by construction: the arc between them stays inside it")]
    for law, key, p in (("text", "idealised", tp), ("code", "idealised_code_speed_law", cp)):
        tim = {lab: out[f"{turn}deg/{lab}"][key]["time_s"] for lab in ("tau=1l", "rotate")}
        slower = compare(tim["rotate"], tim["tau=1l"]) > 0
        rows.append(finding(
            f"{turn}° corner: rotating in place at the node is more precise, but slower — speed law of the "
            + ("text (eq. 3.11)" if law == "text" else "code (annex F.2)"),
            f"rotate: max error {mm(err['rotate'])}, {tim['rotate']:.1f} s vs τ = l {mm(err['tau=1l'])}, "
            f"{tim['tau=1l']:.1f} s (V_m = {p.speed_gain_per_s:g}|R| + {p.speed_offset_m_s:g} m/s, rotation "
            f"{p.rotation_speed_m_s:g} m/s)",
            verdict("compare", [part("more precise", compare(err["rotate"], err["tau=1l"]) < 0),
                                part("slower", slower, f"{tim['rotate']:.2f} s vs {tim['tau=1l']:.2f} s")]),
            "" if slower else f"the law drives the tight aid-point arc at V_m = {p.speed_gain_per_s:g}|R| + "
            f"{p.speed_offset_m_s:g} m/s, nearly as slowly as the rotation's {p.rotation_speed_m_s:g} m/s wheels, "
            "so the rotation costs no extra time"))
    return rows
