"""Experiment 7: annex G's rose tour A→F→E→D→A with 17, 41 and 124 control points, aid points at
0.1, 0.2 and 0.3 m from the centre node.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..execution.weights import OPEN_LOOP, TABLE_4_6
from ..maps.io import load_map
from ..maps.track import TrackPath
from ..missions import tour_route
from ..planning.spread import rose_waypoints
from ..planning.trajectory import TrajectoryParams, plan_trajectory
from ..simulation.engine import simulate
from .protocol import (
    FACTORY_TOUR,
    LEFT_TRACK_M,
    MODES_TEXT,
    ReproduceConfig,
    both_modes_behaviours,
    finding,
    idealised_config,
    realistic_config,
    start_heading,
    trace,
    track_xy,
)
from .rose_paths import conclusion_findings, second_path, second_path_findings
from .stats import mm, pct, summary_stats
from .verdicts import ON_LINE_M, compare, least, not_compared, part, verdict

#: "Near the centre": the part of the tour within this distance of the centre node [m] — where the aid
#: points act (0.1–0.3 m along the track) and the four passes cross; the petals decide the tour's maximum.
NEAR_CENTRE_M = 0.5

__all__ = ["exp_rose"]


def exp_rose(cfg: ReproduceConfig) -> dict[str, Any]:
    m = load_map("factory")
    route = tour_route(m, FACTORY_TOUR)
    path = TrackPath.from_route(m, route)
    heading = start_heading(m, route)
    seeds = list(cfg.seeds)
    cases = [
        ("17 points, through C", 17, None, False),
        ("41 points, aid 0.1", 41, 0.1, False),
        ("124 points, aid 0.1", 124, 0.1, False),
        ("124 points, aid 0.2", 124, 0.2, False),
        ("124 points, aid 0.3", 124, 0.3, False),
        ("124 points, rotate at C", 124, None, True),
    ]
    out, rows, series = {}, [], {"track": track_xy(path, 10), "runs": {}, "points": {}}
    for label, n, aid, rot in cases:
        w = rose_waypoints(m, route, path, n, aid, rot)
        plan = plan_trajectory(w, start_heading=heading)
        ideal = simulate(plan, path, seeds=[seeds[0]], weights=OPEN_LOOP, config=idealised_config(0.05))
        code = simulate(
            plan_trajectory(w, start_heading=heading, params=TrajectoryParams.for_speed_law("code")),
            path,
            seeds=[seeds[0]],
            weights=OPEN_LOOP,
            config=idealised_config(),
        )
        real = simulate(
            plan, path, seeds=seeds, weights=TABLE_4_6, faults=cfg.fault("light"), config=realistic_config()
        )
        rec = _case_record(m, w, plan.duration_s, (ideal, code, real))
        near_c = rec["idealised"]["closest_to_centre_m"]
        out[label] = rec
        series["runs"][label] = trace(ideal)
        series["points"][label] = {"x": w.xy[:, 0].tolist(), "y": w.xy[:, 1].tolist()}
        rows.append(
            {
                "case": label,
                "points": len(w),
                "aid_m": aid or 0.0,
                "rotate": rot,
                "ideal_max_error_m": rec["idealised"]["max_error_m"],
                "ideal_time_s": rec["idealised"]["time_s"],
                "ideal_closest_to_centre_m": near_c,
                "real_completed_share": rec["realistic"]["completed"],
                "real_max_error_median_m": rec["realistic"]["max_error_m"]["median"],
                "real_on_track_share": rec["realistic"]["on_track"],
            }
        )
    second, second_rows, second_traces = second_path(m, float(path.s[-1]), seeds[0])
    series["second_path"] = second_traces
    series["centre"] = list(m.node("M").xy)
    series["near_centre_m"] = NEAR_CENTRE_M
    findings = (
        _rose_findings(out)
        + second_path_findings(second, out["124 points, aid 0.1"]["idealised"]["max_error_m"])
        + conclusion_findings(second, out)
        + [_realistic_finding(out, len(seeds))]
    )
    return {
        "title": "Annex G: the four-petal rose A→F→E→D→A",
        "protocol": "The article's rose is our factory map (the thesis' Fig. 3.3): its tour B–C–M–J–K–L–M–G–H–I–M–"
        "D–E–F–M–A–B visits the four petal tips through the centre M (the article's C). Control points: "
        "the 17 nodes, or the nodes plus points spread over the edges by length (41, 124 in all); at "
        "the four passes through the centre, the node is replaced by two aid points 0.1, 0.2 or 0.3 m "
        "along the track before and after it, or kept and turned in place. The second path: A→F, A→E, "
        "A→D (our B→K, B→H, B→E) at the tour's density, aid points 0.1 m from the centre, A→D also with "
        "a rotation in place there; Fig. 16: A→F at 5 / 11 / 31 points (at least the route's nodes and "
        f"aid points) with aid points 0.2 m from the centre. Error near the centre: within "
        f"{NEAR_CENTRE_M:g} m of it.",
        "behaviours": both_modes_behaviours(),
        "modes": MODES_TEXT["idealised"]
        + " — open loop, as the article (figures); "
        + MODES_TEXT["realistic"]
        + f" — Table 4.6, light faults, {len(seeds)} seeds (table). The idealised runs are repeated with "
        "annex F.2's speed law for the timings.",
        "parameters": {
            "tour": list(FACTORY_TOUR),
            "cases": [[c[0], c[1], c[2], c[3]] for c in cases],
            "centre": "M",
            "realistic_faults": "light",
        },
        "results": out | {"second_path": second},
        "findings": findings,
        "tables": {"rose": rows, "rose_second_path": second_rows},
        "series": series,
    }


def _case_record(m, w, plan_time_s: float, runs: tuple) -> dict[str, Any]:
    """One rose case's results from its ``runs`` (idealised, idealised at annex F.2's speed law, realistic
    seeds) over waypoints ``w``: errors, times, and how close the robot passes the centre."""
    ideal, code, real = runs
    # the error near the centre node: how close the robot passes to C (M in our factory map)
    c = ideal.columns(0)
    cx, cy = m.node("M").xy
    near_c = float(np.min(np.hypot(c["x_m"] - cx, c["y_m"] - cy)))
    around = np.hypot(c["x_m"] - cx, c["y_m"] - cy) <= NEAR_CENTRE_M
    return {
        "points": len(w),
        "plan_time_s": plan_time_s,
        "idealised": {
            "max_error_m": float(ideal.max_error_m[0]),
            "rms_error_m": float(ideal.rms_error_m[0]),
            "time_s": float(ideal.time_s[0]),
            "closest_to_centre_m": near_c,
            "max_error_near_centre_m": float(np.max(np.abs(c["lateral_error_m"][around]))),
            "farthest_point_m": _farthest_point(w.xy, c["x_m"], c["y_m"]),
        },
        "idealised_code_speed_law": {"max_error_m": float(code.max_error_m[0]), "time_s": float(code.time_s[0])},
        "realistic": {
            "max_error_m": summary_stats(real.max_error_m),
            "time_s": summary_stats(real.time_s),
            "completed": float(np.mean(real.completed)),
            "on_track": float(np.mean(real.max_error_m <= LEFT_TRACK_M)),
        },
    }


def _farthest_point(xy: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
    """The largest distance from a waypoint to the recorded path (a polyline) [m]: 'passes through all'."""
    a = np.stack([x[:-1], y[:-1]], axis=1)
    d = np.stack([x[1:], y[1:]], axis=1) - a
    worst = 0.0
    for p in np.asarray(xy, dtype=float):
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-18), 0.0, 1.0)
        worst = max(worst, float(np.min(np.hypot(*(a + t[:, None] * d - p).T))))
    return worst


def _rose_findings(out: dict[str, Any]) -> list[dict[str, str]]:
    e = {k: v["idealised"]["max_error_m"] for k, v in out.items()}
    k17, k41, k124 = "17 points, through C", "41 points, aid 0.1", "124 points, aid 0.1"
    a1, a2, a3 = (f"124 points, aid 0.{d}" for d in (1, 2, 3))
    near = {d: out[k]["idealised"]["closest_to_centre_m"] for d, k in (("0.1", a1), ("0.2", a2), ("0.3", a3))}
    at_c = {d: out[k]["idealised"]["max_error_near_centre_m"] for d, k in (("0.1", a1), ("0.2", a2), ("0.3", a3))}
    through = out[k17]["idealised"]["farthest_point_m"]

    def line(x):
        return f"{mm(x)}, {'within' if x <= ON_LINE_M else 'beyond'} the {ON_LINE_M * 1000:g} mm line"

    v_aid = verdict(
        ("compare", "on-line"),
        [
            part(
                "0.2 more accurate than 0.1 near C",
                compare(at_c["0.2"], at_c["0.1"]) < 0,
                f"{mm(at_c['0.2'])} vs {mm(at_c['0.1'])}",
            ),
            part(
                "0.2 more accurate than 0.3 near C",
                compare(at_c["0.2"], at_c["0.3"]) < 0,
                f"{mm(at_c['0.2'])} vs {mm(at_c['0.3'])}",
            ),
            part("0.3 less accurate than 0.1 near C", compare(at_c["0.3"], at_c["0.1"]) > 0),
            part("0.3 gets out from the path near C", at_c["0.3"] > ON_LINE_M, mm(at_c["0.3"])),
            part(
                "0.3 passes farther from C than 0.1 and 0.2",
                compare(near["0.3"], max(near["0.1"], near["0.2"])) > 0,
                ", ".join(f"{d} → {mm(x)}" for d, x in near.items()),
            ),
        ],
    )
    return [
        finding(
            "17 points: the robot passes through all of them but leaves the path; 41 and 124 follow it; more "
            "points, more precision (annex G §6)",
            f"idealised max error: 17 → {mm(e[k17])}, 41 → {mm(e[k41])}, 124 → {mm(e[k124])}; farthest of the 17 "
            f"points from the path driven: {mm(through)}",
            verdict(
                ("on-line", "least", "compare"),
                [
                    part("passes through the 17", through <= ON_LINE_M, mm(through)),
                    part(
                        "17 leaves the path (the largest error of the three)",
                        compare(e[k17], max(e[k41], e[k124])) > 0,
                        line(e[k17]),
                    ),
                    part(
                        "41 and 124 follow it (less error than 17)",
                        least({17: e[k17], 41: e[k41], 124: e[k124]}, [41, 124]),
                        f"41 {line(e[k41])}; 124 {line(e[k124])}",
                    ),
                    part("124 more precise than 41", compare(e[k124], e[k41]) < 0),
                ],
            ),
            "judged relatively (the article judged a 16 m rose by eye); the 10 mm line is shown beside",
        ),
        finding(
            "aid points 0.2 from C are more accurate than 0.1 or 0.3; 0.3 is less accurate, 'getting out from "
            "path and pass far from point C' (annex G §6)",
            f"idealised max error within {NEAR_CENTRE_M:g} m of C: "
            + ", ".join(f"{d} → {mm(x)}" for d, x in at_c.items())
            + "; closest approach to C: "
            + ", ".join(f"{d} → {mm(x)}" for d, x in near.items())
            + f"; the whole tour's maximum (decided by the petals): 0.1 → {mm(e[a1])}, 0.2 → {mm(e[a2])}, "
            f"0.3 → {mm(e[a3])}",
            v_aid,
            ""
            if v_aid.agree == "yes"
            else f"near C the three distances differ by {(max(at_c.values()) - min(at_c.values())) * 1000:.1f} mm; an "
            "aid point τ along the track before and after the crossing cuts it by construction, more with larger τ",
        ),
    ]


def _realistic_finding(out: dict[str, Any], n_seeds: int) -> dict[str, str]:
    """The rose on our realistic robot (the thesis' controller): the table the article has no counterpart of."""
    return finding(
        "(not studied in the article) the rose on the realistic robot, Table 4.6 weights, light faults",
        f"{n_seeds} seeds — "
        + "; ".join(
            f"{k}: completed {pct(v['realistic']['completed'])}, on track {pct(v['realistic']['on_track'])}, "
            f"median max error {mm(v['realistic']['max_error_m']['median'])}"
            for k, v in out.items()
            if isinstance(v, dict) and "realistic" in v
        ),
        not_compared("the article ran the rose in simulation as planned, not on a robot"),
    )
