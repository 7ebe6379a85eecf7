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
from ..robot import load_profile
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
from .verdicts import EXACT_M, ON_LINE_M, compare, least, not_compared, part, verdict

__all__ = ["exp_aid_points"]


def _corner_cases(cfg: ReproduceConfig, l_m: float) -> list[tuple[str, dict[str, Any]]]:
    cases = [(f"tau={k}l", {"corners": "aid-points", "tau_m": k * l_m}) for k in (1, 2, 3)]
    cases.append(("rotate", {"corners": "rotate", "tau_m": None}))
    return cases


def exp_aid_points(cfg: ReproduceConfig) -> dict[str, Any]:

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
            code = simulate(
                plan_trajectory(w, start_heading=0.0, params=TrajectoryParams.for_speed_law("code")),
                path,
                seeds=[seeds[0]],
                weights=OPEN_LOOP,
                config=idealised_config(),
            )
            real = simulate(
                plan, path, seeds=seeds, weights=TABLE_4_6, faults=cfg.fault("light"), config=realistic_config()
            )
            rec = _corner_record(ideal, code, real, len(w), plan.duration_s)
            out[f"{turn:g}deg/{label}"] = rec
            series[f"{turn:g}"]["runs"][label] = trace(ideal)
            rows.append(_corner_row(turn, label, kw["tau_m"] if kw["tau_m"] else 0.0, rec))
    findings = []
    for turn in ("90", "60"):
        findings += _corner_findings(turn, out)
    findings.append(_half_l_finding(l_m))
    r90 = out["90deg/tau=1l"]["realistic"]
    findings.append(
        finding(
            "(not studied in the thesis) the same corners on the realistic robot with Table 4.6 and light faults",
            f"90°, τ = l: max error {spread_mm(r90['max_error_m'])}, on track in {pct(r90['on_track'])} of "
            f"{len(seeds)} seeds; rotate: {spread_mm(out['90deg/rotate']['realistic']['max_error_m'])}",
            not_compared("not studied in the thesis"),
            f"the line sensors sit {sensor_lead_text()} ahead of the axle and see the outgoing line early, so "
            "follow-line and the aid-point arc turn twice",
        )
    )
    return {
        "title": "Aid points at sharp corners (Fig. 4.7, 4.8)",
        "protocol": f"Two 1 m straights meeting at a 90° and a 60° turn. Waypoints: the control points, with the "
        f"corner node replaced by two aid points at τ = l, 2l, 3l (l = {l_m} m) on the track before and "
        "after it, or kept and turned in place. One arc per waypoint. Error = lateral distance of the "
        "axle to the painted corner.",
        "behaviours": both_modes_behaviours(),
        "modes": MODES_TEXT["idealised"]
        + " — open loop, as in section 4.3 (the figures); "
        + MODES_TEXT["realistic"]
        + f" — Table 4.6 weights, light faults, {len(seeds)} seeds (table only). "
        "The idealised runs are repeated with annex F.2's speed law (V_m = 0.3|R| + 0.01 m/s) for the timings.",
        "parameters": {
            "turns_deg": [90, 60],
            "leg_m": 1.0,
            "l_m": l_m,
            "tau_m": [l_m, 2 * l_m, 3 * l_m],
            "realistic_faults": "light",
            "speed_laws": {k: TrajectoryParams.for_speed_law(k).__dict__ for k in ("text", "code")},
        },
        "results": out,
        "findings": findings,
        "tables": {"aid_points": rows},
        "series": series,
    }


def _corner_record(ideal, code, real, n_waypoints: int, plan_time_s: float) -> dict[str, Any]:
    """One corner case's results: the idealised run, the same with annex F.2's speed law, the realistic seeds."""
    return {
        "idealised": {
            "max_error_m": float(ideal.max_error_m[0]),
            "rms_error_m": float(ideal.rms_error_m[0]),
            "time_s": float(ideal.time_s[0]),
            "waypoints": n_waypoints,
        },
        "idealised_code_speed_law": {"max_error_m": float(code.max_error_m[0]), "time_s": float(code.time_s[0])},
        "realistic": {
            "max_error_m": summary_stats(real.max_error_m),
            "rms_error_m": summary_stats(real.rms_error_m),
            "time_s": summary_stats(real.time_s),
            "completed": float(np.mean(real.completed)),
            "on_track": float(np.mean(real.max_error_m <= LEFT_TRACK_M)),
        },
        "plan_time_s": plan_time_s,
    }


def _corner_row(turn: float, label: str, tau_m: float, rec: dict[str, Any]) -> dict[str, Any]:
    """The table row of one corner case's record ``rec``."""
    return {
        "turn_deg": turn,
        "case": label,
        "tau_m": tau_m,
        "ideal_max_error_m": rec["idealised"]["max_error_m"],
        "ideal_rms_error_m": rec["idealised"]["rms_error_m"],
        "ideal_time_s": rec["idealised"]["time_s"],
        "ideal_code_law_time_s": rec["idealised_code_speed_law"]["time_s"],
        "real_max_error_median_m": rec["realistic"]["max_error_m"]["median"],
        "real_max_error_p90_m": rec["realistic"]["max_error_m"]["p90"],
        "real_time_median_s": rec["realistic"]["time_s"]["median"],
        "real_on_track_share": rec["realistic"]["on_track"],
    }


def _corner_findings(turn: str, out: dict[str, Any]) -> list[dict[str, str]]:
    err = {lab: out[f"{turn}deg/{lab}"]["idealised"]["max_error_m"] for lab in ("tau=1l", "tau=2l", "tau=3l", "rotate")}
    taus = [k for k in err if k != "rotate"]
    v = verdict(
        ("on-line", "least", "compare"),
        [
            part("none exact", min(err[k] for k in taus) > EXACT_M, f"least {mm(min(err[k] for k in taus))}"),
            part(
                "τ = l precise (the least of the three τ)",
                least({k: err[k] for k in taus}, "tau=1l"),
                f"{mm(err['tau=1l'])}, {'within' if err['tau=1l'] <= ON_LINE_M else 'beyond'} the "
                f"{ON_LINE_M * 1000:g} mm line",
            ),
            part("2l worse than l", compare(err["tau=2l"], err["tau=1l"]) > 0),
            part("3l worse than 2l", compare(err["tau=3l"], err["tau=2l"]) > 0),
        ],
    )
    rows = [
        finding(
            f"{turn}° corner: no aid-point trajectory follows the track exactly; τ = l is precise; larger τ is "
            "worse (Fig. 4.7–4.8)",
            "idealised max error " + ", ".join(f"{k} {mm(err[k])}" for k in taus),
            v,
            "an aid point τ along the track before and after the node cuts the corner by construction: the arc "
            f"between them stays inside it, so even τ = l is {mm(err['tau=1l'])} off at the corner"
            if err["tau=1l"] > ON_LINE_M
            else "",
        )
    ]
    tim = {lab: out[f"{turn}deg/{lab}"]["idealised"]["time_s"] for lab in ("tau=1l", "rotate")}
    rows.append(
        finding(
            f"{turn}° corner: for tasks that need great precision, rotating in place at the node is more convenient "
            "than aid points (§4.3)",
            f"rotate: max error {mm(err['rotate'])} vs τ = l {mm(err['tau=1l'])} (and {tim['rotate']:.1f} s vs "
            f"{tim['tau=1l']:.1f} s; §4.3 says nothing of time: annex G's 'more processing and execution time' is "
            "judged on its own trajectory, the rose's A→D)",
            verdict(
                "compare",
                [
                    part(
                        "more precise",
                        compare(err["rotate"], err["tau=1l"]) < 0,
                        f"{mm(err['rotate'])} vs {mm(err['tau=1l'])}",
                    )
                ],
            ),
        )
    )
    return rows


def _half_l_finding(l_m: float) -> dict[str, str]:
    """§4.3: 'com τ = l/2 uma das rodas pára' — the arc between aid points l/2 from a corner (one-arc plan)."""
    slowest = {}
    for turn in (90.0, 60.0):
        m = corner_map(turn)
        route = plan_route(m, "A", "C")
        w = route_waypoints(m, route, precision="high", max_turn_deg=45.0, corners="aid-points", tau_m=l_m / 2)
        arcs = [s for s in plan_trajectory(w, start_heading=0.0).segments if s.kind == "arc"]
        slowest[turn] = min(min(abs(s.v_left), abs(s.v_right)) / max(abs(s.v_left), abs(s.v_right)) for s in arcs)
    v = verdict(
        "exact",
        [
            part(
                "90°: the inner wheel stops on the corner's arc",
                slowest[90.0] < 1e-9,
                f"slowest wheel {slowest[90.0]:.1e} × the other",
            )
        ],
    )
    return finding(
        "with τ = l/2 one of the wheels stops (§4.3: why τ = l, 2l, 3l were tried)",
        "one-arc plan through two aid points l/2 before and after the corner, the slowest wheel's speed ÷ "
        "the other's: " + ", ".join(f"{t:g}° {x:.3g}" for t, x in slowest.items()),
        v,
        "at 90° the arc between the aid points has radius τ, and a wheel stops where the radius is half "
        "the wheel base; at 60° the radius is τ/tan 30°, so neither wheel stops there",
    )
