"""Annex G's second path and its conclusions: A→F, A→E and A→D from the rose's start (our factory's
B→K, B→H and B→E), at the tour's density of 124 points, A→D with aid points and with a rotation in
place at the centre; Fig. 16's A→F at 5 / 11 / 31 points with aid points 0.2 m from the centre; and
the article's conclusions checked on these runs and the tour's.

The article's workbenches A, F, E, D are the petal tips its tour visits in that order; ours visits
B, K, H, E, so A = B, F = K, E = H and D = E. Its "A to D … going to point E and then rotating" is
read as a rotation in place at the centre, where the route to D turns; what it calls processing
time is measured as the planner's wall time (the median of repeated plans, results.json only: a
timing is never in the CSVs, which are deterministic).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..execution.weights import OPEN_LOOP
from ..maps.track import TrackPath
from ..planning.routes import plan_route
from ..planning.spread import rose_waypoints
from ..planning.trajectory import TrajectoryParams, plan_trajectory
from .protocol import finding, idealised_config, start_heading, trace
from .stats import mm
from .verdicts import GOOD_FACTOR, ON_LINE_M, compare, good, part, verdict

# Imported inside the functions that use them: for start-up time, numba loads only when those functions run.

__all__ = ["SECOND_PATH", "FIG16_POINTS", "second_path", "second_path_findings", "conclusion_findings"]

#: The article's second path on our map: its name → (start, goal) here.
SECOND_PATH = {"A→F": ("B", "K"), "A→E": ("B", "H"), "A→D": ("B", "E")}

#: Fig. 16: A→F with aid points 0.2 m from the centre, at points proportional to the tour's 17, 41, 124.
FIG16_POINTS = (5, 11, 31)

#: Repetitions of a plan for its planning time (the median is kept).
_PLAN_REPEATS = 51


def _planning_s(w, heading: float, params: TrajectoryParams | None = None) -> float:
    times = []
    for _ in range(_PLAN_REPEATS):
        t0 = time.perf_counter()
        plan_trajectory(w, start_heading=heading, params=params)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def _run(m, route, path, n: int, aid: float | None, rotate: bool, seed: int) -> tuple[dict[str, Any], dict]:
    """One idealised open-loop run of ``n`` points (at least the route's nodes and aid points) under both speed laws."""
    from ..simulation.engine import simulate

    heading = start_heading(m, route)
    fixed = len(route.nodes) + (1 if aid is not None else 0) * sum(1 for x in route.nodes[1:-1] if x == "M")
    w = rose_waypoints(m, route, path, max(n, fixed), aid, rotate)
    plan = plan_trajectory(w, start_heading=heading)
    code_params = TrajectoryParams.for_speed_law("code")
    ideal = simulate(plan, path, seeds=[seed], weights=OPEN_LOOP, config=idealised_config(0.05))
    code = simulate(
        plan_trajectory(w, start_heading=heading, params=code_params),
        path,
        seeds=[seed],
        weights=OPEN_LOOP,
        config=idealised_config(),
    )
    return {
        "points": len(w),
        "points_asked": n,
        "max_error_m": float(ideal.max_error_m[0]),
        "time_s": float(ideal.time_s[0]),
        "time_code_law_s": float(code.time_s[0]),
        "segments": len(plan.segments),
        "planning_s": _planning_s(w, heading),
    }, trace(ideal)


def second_path(m, tour_length_m: float, seed: int) -> tuple[dict[str, Any], list[dict[str, Any]], dict]:
    """The second path's runs and Fig. 16's; returns (results, CSV rows, traces for the figure)."""
    out: dict[str, Any] = {}
    rows, traces = [], {}
    cases = [(name, ends, 0.1, False) for name, ends in SECOND_PATH.items()]
    cases.append(("A→D, rotate at C", SECOND_PATH["A→D"], None, True))
    cases += [(f"A→F, {n} points, aid 0.2", SECOND_PATH["A→F"], 0.2, False) for n in FIG16_POINTS]
    for label, (a, b), aid, rot in cases:
        route = plan_route(m, a, b)
        path = TrackPath.from_route(m, route)
        # the article: the points "chosen with the same proportion" as the tour's 124
        n = int(label.split(", ")[1].split()[0]) if "points" in label else round(124 * path.s[-1] / tour_length_m)
        rec, traces[label] = _run(m, route, path, n, aid, rot, seed)
        out[label] = rec | {"route": list(route.nodes), "aid_m": aid, "rotate": rot}
        rows.append(
            {
                "case": label,
                "route": "-".join(route.nodes),
                "points": rec["points"],
                "aid_m": aid or 0.0,
                "rotate": rot,
                "ideal_max_error_m": rec["max_error_m"],
                "ideal_time_s": rec["time_s"],
                "ideal_code_law_time_s": rec["time_code_law_s"],
                "segments": rec["segments"],
            }
        )
    return out, rows, traces


def second_path_findings(sp: dict[str, Any], tour124_m: float) -> list[dict[str, str]]:
    """Annex G §6: A→F and A→E 'highly accurate with minimal error'; A→D with rotation more accurate but
    'more processing and execution time'."""
    e = {k: v["max_error_m"] for k, v in sp.items()}
    af, ae, ad, rot = "A→F", "A→E", "A→D", "A→D, rotate at C"
    v1 = verdict(
        "compare",
        [
            part(
                f"{k} no less accurate than the tour at 124 points",
                compare(e[k], tour124_m) <= 0,
                f"{mm(e[k])} vs {mm(tour124_m)}; {'within' if e[k] <= ON_LINE_M else 'beyond'} the "
                f"{ON_LINE_M * 1000:g} mm line",
            )
            for k in (af, ae)
        ],
    )
    parts = [part("rotation more accurate", compare(e[rot], e[ad]) < 0, f"{mm(e[rot])} vs {mm(e[ad])}")]
    for law, key in (("text's speed law", "time_s"), ("code's speed law", "time_code_law_s")):
        parts.append(
            part(
                f"rotation takes longer ({law})",
                compare(sp[rot][key], sp[ad][key]) > 0,
                f"{sp[rot][key]:.1f} s vs {sp[ad][key]:.1f} s",
            )
        )
    parts.append(
        part(
            "rotation takes more processing (planning)",
            compare(sp[rot]["planning_s"], sp[ad]["planning_s"]) > 0,
            f"{sp[rot]['planning_s'] * 1e3:.2f} ms vs {sp[ad]['planning_s'] * 1e3:.2f} ms",
        )
    )
    v2 = verdict("compare", parts)
    return [
        finding(
            "second path: A→F and A→E followed successfully, 'highly accurate with minimal error' (annex G §6)",
            f"idealised max error at the tour's density: A→F {mm(e[af])} ({sp[af]['points']} points), A→E "
            f"{mm(e[ae])} ({sp[ae]['points']} points); the whole tour at 124 points {mm(tour124_m)}",
            v1,
            "judged against the tour at the same density, which the article calls followed successfully",
        ),
        finding(
            "second path: A→D with a rotation at the centre is more accurate than with aid points, but takes "
            "more processing and execution time (annex G §6)",
            f"A→D aid 0.1: {mm(e[ad])}, {sp[ad]['time_s']:.1f} s; rotate: {mm(e[rot])}, {sp[rot]['time_s']:.1f} s "
            f"(annex F.2's speed law: {sp[ad]['time_code_law_s']:.1f} s vs {sp[rot]['time_code_law_s']:.1f} s); "
            f"planning {sp[ad]['planning_s'] * 1e3:.2f} vs {sp[rot]['planning_s'] * 1e3:.2f} ms",
            v2,
            ""
            if v2.agree == "yes"
            else "a rotation in place replaces the two aid points' arcs by one node and a turn on the spot: the "
            "plan has as many segments ("
            f"{sp[ad]['segments']} vs {sp[rot]['segments']}), and the "
            "rotation's wheels turn at the speed law's rotation speed",
        ),
    ]


def conclusion_findings(sp: dict[str, Any], tour: dict[str, Any]) -> list[dict[str, str]]:
    """Annex G §7: fewer points, less accurate but faster; 41 points satisfactory; aid points faster at acute
    curves because the robot does not stop."""
    fig16 = [f"A→F, {n} points, aid 0.2" for n in FIG16_POINTS]
    sets = {"tour": ["17 points, through C", "41 points, aid 0.1", "124 points, aid 0.1"], "Fig. 16": fig16}
    runs = {
        k: {"max_error_m": v["idealised"]["max_error_m"], "time_s": v["idealised"]["time_s"], "points": v["points"]}
        for k, v in tour.items()
    } | sp
    parts = []
    for name, keys in sets.items():
        for few, many in zip(keys, keys[1:]):
            a, b = runs[few], runs[many]
            parts += [
                part(
                    f"{name}: {a['points']} less accurate than {b['points']}",
                    compare(a["max_error_m"], b["max_error_m"]) > 0,
                    f"{mm(a['max_error_m'])} vs {mm(b['max_error_m'])}",
                ),
                part(
                    f"{name}: {a['points']} faster than {b['points']}",
                    compare(a["time_s"], b["time_s"]) < 0,
                    f"{a['time_s']:.1f} s vs {b['time_s']:.1f} s",
                ),
            ]
    v_few = verdict("compare", parts)
    e41, e124 = (tour[k]["idealised"]["max_error_m"] for k in ("41 points, aid 0.1", "124 points, aid 0.1"))
    v41 = verdict(
        "good",
        [
            part(
                "41 points satisfactory",
                good({41: e41, 124: e124}, 41),
                f"{mm(e41)}, ×{e41 / e124:.2f} of 124 points' {mm(e124)}; "
                f"{'within' if e41 <= ON_LINE_M else 'beyond'} the {ON_LINE_M * 1000:g} mm line",
            )
        ],
    )
    faster = []
    for name, aid, rot in (
        ("A→D", sp["A→D"], sp["A→D, rotate at C"]),
        ("tour", tour["124 points, aid 0.1"]["idealised"], tour["124 points, rotate at C"]["idealised"]),
    ):
        faster.append(
            part(
                f"{name}: aid points faster than the rotation",
                compare(aid["time_s"], rot["time_s"]) < 0,
                f"{aid['time_s']:.1f} s vs {rot['time_s']:.1f} s",
            )
        )
    v_aid = verdict("compare", faster)
    tp = TrajectoryParams()
    times = {k: runs[k]["time_s"] for k in sets["tour"]}
    return [
        finding(
            "fewer points: trajectories less accurate but faster (annex G §7)",
            "; ".join(
                f"{name}: "
                + ", ".join(
                    f"{runs[k]['points']} points {mm(runs[k]['max_error_m'])} in {runs[k]['time_s']:.0f} s"
                    for k in keys
                )
                for name, keys in sets.items()
            ),
            v_few,
            ""
            if v_few.agree == "yes"
            else "the drive time is set by the speed law along the same track, not by the number of points: the tour "
            "takes " + ", ".join(f"{t:.0f} s" for t in times.values()) + " at 17, 41 and 124 points",
        ),
        finding(
            "41 points give satisfactory results (annex G §7, Fig. 8)",
            f"idealised max error at 41 points {mm(e41)}, at 124 points {mm(e124)}",
            v41,
            "" if v41.agree == "yes" else f"41 points are more than ×{GOOD_FACTOR:g} of 124 points' error",
        ),
        finding(
            "at acute curves aid points are better: faster, since the robot does not stop (annex G §7)",
            "; ".join(f"{p.claim}: {p.evidence}" for p in faster),
            v_aid,
            ""
            if v_aid.agree == "yes"
            else f"the tight aid-point arcs at the centre are driven at V_m = {tp.speed_gain_per_s:g}|R| + "
            f"{tp.speed_offset_m_s:g} m/s (eq. 3.11), hardly faster than the rotation's "
            f"{tp.rotation_speed_m_s:g} m/s wheels, so not stopping saves little or no time",
        ),
    ]
