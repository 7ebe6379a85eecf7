"""The thesis' experiments (chapter 4 and annex G), rerun with many seeds.

Each experiment is a function of a :class:`ReproduceConfig` returning a plain dict:

- ``title``, ``protocol`` (what was run, in words), ``modes`` (which simulation mode each part uses),
- ``parameters`` (everything chosen, for ``results.json``),
- ``results`` (the numbers, JSON-ready),
- ``findings``: rows of the report's table — ``thesis`` (what the thesis found), ``measured``
  (what we measured, with spread), ``agree`` (``yes`` / ``partly`` / ``no`` / ``n/a``) and
  ``why`` (the likely reason where we disagree),
- ``tables``: CSV name → list of flat rows (one CSV per sweep),
- ``series``: arrays for the figures only (not written to JSON).

Two simulation modes (see :class:`~topotrack.simulation.params.SimConfig`):

- **idealised** — the thesis' Simulink setup: kinematic robot (the wheels do what is commanded),
  plan driven by time, follow-line fed the true distance at the wheel axle (CDRT block);
- **realistic** — ours: PMDC motors with the firmware's PI loop and dead band, odometry
  schedule, follow-line fed by the two phototransistors through the Table 4.1 calibration,
  the robot stops and alerts when it loses the line.

Every sweep is one batched simulation (all gains or weight pairs × faults × seeds of a track at
once). Metrics: eq. 4.1 "quadratic error" Δx = sqrt(Σe²/(n(n−1))) over every 1 ms step, the
maximum lateral error of the axle, and "left the track" = max error > 0.01 m (the thesis' rule).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ..execution.perception import TABLE_4_1_DM, TABLE_4_1_DS_M, fit_line_calibration
from ..execution.schemas import OPEN_LOOP, REACTIVE_ONLY, TABLE_4_6, SchemaWeights
from ..maps.io import build_map, load_map
from ..maps.model import TopoMap
from ..maps.track import TrackPath, track_network
from ..planning.routes import plan_route
from ..planning.trajectory import TrajectoryPlan, plan_trajectory
from ..planning.waypoints import Waypoints, route_waypoints
from ..simulation.engine import simulate
from ..missions import MISSION_SIM, MissionOptions, run_inspection, run_transport, tour_route
from ..simulation.params import FAULTS, SimConfig

__all__ = ["ReproduceConfig", "EXPERIMENTS", "run_experiment", "LEFT_TRACK_M", "FACTORY_TOUR"]

#: The thesis' rule: a maximum error above this means the robot left the track [m].
LEFT_TRACK_M = 0.01
#: The thesis' factory tour (Fig. 4.12d), which is also annex G's rose A→F→E→D→A.
FACTORY_TOUR = tuple("B C M J K L M G H I M D E F M A B".split())


@dataclass(frozen=True)
class ReproduceConfig:
    """What to run.

    Attributes:
        seeds: the seed of every trial (one simulated robot each).
        quick: coarser sweeps and fewer cases (the test suite's run).
        noise_hold_s: how long a fault's noise value is held [s] (the thesis does not say).
    """

    seeds: tuple[int, ...] = tuple(range(1, 21))
    quick: bool = False
    noise_hold_s: float = FAULTS["light"].noise_hold_s

    def __post_init__(self) -> None:
        if not self.seeds:
            raise ValueError("reproduce needs at least one seed")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct [got {list(self.seeds)}]")
        if not (math.isfinite(self.noise_hold_s) and self.noise_hold_s > 0):
            raise ValueError(f"the fault noise hold time must be a positive number of seconds [got {self.noise_hold_s!r}]")

    def fault(self, name: str):
        return replace(FAULTS[name], noise_hold_s=self.noise_hold_s)


def idealised_config(record_every_s: float | None = None) -> SimConfig:
    """The thesis' Simulink setup: kinematic, time schedule, true offset at the axle, never stops."""
    return SimConfig(mode="kinematic", schedule="time", offset_source="cdrt-axle", record_every_s=record_every_s,
                     stop_on_alert=False, lost_after_s=1e6, stall_after_s=None)


def realistic_config(record_every_s: float | None = None) -> SimConfig:
    """Our robot: dynamic motors, odometry schedule, line sensors; stops and alerts when lost."""
    return SimConfig(mode="dynamic", schedule="odometry", offset_source="sensors", record_every_s=record_every_s,
                     reanchor_at_marks=True)


MODES_TEXT = {
    "idealised": "idealised (thesis): kinematic robot, plan by time, follow-line fed the true offset at the axle",
    "realistic": "realistic (ours): PMDC motors + PI speed loop + dead band, plan by odometry re-anchored at "
                 "node marks, follow-line fed by the two line sensors, stop and alert when the line is lost for 2 s",
}


# --------------------------------------------------------------------------- helpers
def _stats(v: Sequence[float] | np.ndarray) -> dict[str, float]:
    a = np.asarray(v, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"mean": math.nan, "std": math.nan, "p10": math.nan, "median": math.nan, "p90": math.nan,
                "min": math.nan, "max": math.nan, "n": 0}
    return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "p10": float(np.percentile(a, 10)), "median": float(np.median(a)), "p90": float(np.percentile(a, 90)),
            "min": float(a.min()), "max": float(a.max()), "n": int(a.size)}


def _mm(x: float) -> str:
    return f"{x * 1000:.1f} mm" if math.isfinite(x) else "n/a"


def _spread_mm(s: dict[str, float]) -> str:
    """'median 4.1 mm (p10–p90 3.0–5.2)'."""
    if not s["n"]:
        return "n/a"
    if s["n"] == 1 or s["p10"] == s["p90"]:
        return _mm(s["median"])
    return f"{s['median'] * 1000:.1f} mm (p10–p90 {s['p10'] * 1000:.1f}–{s['p90'] * 1000:.1f})"


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _trace(res, i: int = 0, every: int = 1) -> dict[str, list[float]]:
    c = res.columns(i)
    return {"x": c["x_m"][::every].tolist(), "y": c["y_m"][::every].tolist()}


def _track_xy(path: TrackPath, step: int = 5) -> dict[str, list[float]]:
    return {"x": path.xy[::step, 0].tolist(), "y": path.xy[::step, 1].tolist()}


def _start_heading(m: TopoMap, route) -> float:
    """The track's heading where ``route`` starts: the robot starts on the line, facing along it."""
    e0 = route.edges[0]
    return track_network(m)[e0.id].heading_at(0.0, reversed=e0.reversed)


def _test_track(name: str) -> tuple[TopoMap, TrackPath, TrajectoryPlan]:
    """A built-in test track driven end to end on its control points (one arc each)."""
    m = load_map(name)
    route = plan_route(m, m.nodes[0].name, m.nodes[-1].name)
    path = TrackPath.from_route(m, route)
    plan = plan_trajectory(route_waypoints(m, route, precision="high", corners="none"),
                           start_heading=_start_heading(m, route))
    return m, path, plan


def _finding(thesis: str, measured: str, agree: str, why: str = "") -> dict[str, str]:
    assert agree in ("yes", "partly", "no", "n/a")
    return {"thesis": thesis, "measured": measured, "agree": agree, "why": why}


# --------------------------------------------------------------------------- 1 calibration
def exp_calibration(cfg: ReproduceConfig) -> dict[str, Any]:
    cal = fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM)
    lin = fit_line_calibration(TABLE_4_1_DS_M, TABLE_4_1_DM, degree=1)
    res = np.polyval(cal.coefficients, TABLE_4_1_DM) - TABLE_4_1_DS_M
    grid = np.linspace(cal.dm_min, cal.dm_max, 200)
    rows = [{"delta_s_m": float(s), "delta_m": float(d), "fit_m": float(s + r), "residual_m": float(r)}
            for s, d, r in zip(TABLE_4_1_DS_M, TABLE_4_1_DM, res)]
    cv = {str(k): v for k, v in sorted(cal.cv_rms_m.items())}
    return {
        "title": "Line sensor calibration ΔM → ΔS (Table 4.1, Fig. 4.3)",
        "protocol": "Fit ΔS (m) as a polynomial of ΔM = left − right reading to the 21 points of Table 4.1. "
                    "Degree chosen by leave-one-out cross-validation among the degrees whose fit is monotone "
                    "over the measured range (a calibration that is not cannot be inverted between points).",
        "modes": "no simulation",
        "parameters": {"max_degree": 10, "points": len(TABLE_4_1_DM)},
        "results": {"degree": cal.degree, "coefficients": list(cal.coefficients), "rms_residual_m": cal.rms_residual_m,
                    "max_abs_residual_m": float(np.max(np.abs(res))), "cv_rms_m_by_degree": cv,
                    "linear_rms_residual_m": lin.rms_residual_m, "dm_range": [cal.dm_min, cal.dm_max]},
        "findings": [
            _finding("ΔS vs ΔM is a smooth, monotone, S-shaped curve over ±10 mm, fitted by a polynomial (Fig. 4.3; "
                     "the degree is not stated)",
                     f"degree {cal.degree} by cross-validation (LOO rms {cal.cv_rms_m[cal.degree] * 1000:.2f} mm); "
                     f"residual rms {cal.rms_residual_m * 1000:.2f} mm, max {np.max(np.abs(res)) * 1000:.2f} mm; a "
                     f"straight line leaves {lin.rms_residual_m * 1000:.2f} mm rms",
                     "yes", "the S shape (flat beyond ±7 mm, where a sensor leaves the line) needs a high degree"),
        ],
        "tables": {"calibration": rows},
        "series": {"ds": TABLE_4_1_DS_M.tolist(), "dm": TABLE_4_1_DM.tolist(), "grid_dm": grid.tolist(),
                   "grid_ds": np.polyval(cal.coefficients, grid).tolist(),
                   "grid_ds_linear": np.polyval(lin.coefficients, grid).tolist(), "residual": res.tolist(),
                   "degree": cal.degree},
    }


# --------------------------------------------------------------------------- 2 aid points
def corner_map(turn_deg: float, leg_m: float = 1.0) -> TopoMap:
    """Two straight legs of ``leg_m`` meeting at node B with a turn of ``turn_deg`` (left)."""
    a = math.radians(turn_deg)
    bx, by = leg_m, 0.0
    cx, cy = bx + leg_m * math.cos(a), by + leg_m * math.sin(a)

    def line(x0, y0, x1, y1, n=5):
        return [(x0 + (x1 - x0) * k / (n - 1), y0 + (y1 - y0) * k / (n - 1)) for k in range(n)]

    w = leg_m / 0.3  # eq. 3.1-like weight, unused here
    return build_map(f"corner-{turn_deg:g}", [("A", 0.0, 0.0), ("B", bx, by), ("C", cx, cy)],
                         [("T1", "A", "B", w, w, line(0.0, 0.0, bx, by)), ("T2", "B", "C", w, w, line(bx, by, cx, cy))])


def _corner_cases(cfg: ReproduceConfig, l_m: float) -> list[tuple[str, dict[str, Any]]]:
    cases = [(f"tau={k}l", {"corners": "aid-points", "tau_m": k * l_m}) for k in (1, 2, 3)]
    cases.append(("rotate", {"corners": "rotate", "tau_m": None}))
    return cases


def exp_aid_points(cfg: ReproduceConfig) -> dict[str, Any]:
    from ..robot import load_profile

    l_m = load_profile("asuro").wheel_base_m
    seeds = list(cfg.seeds)
    out: dict[str, Any] = {}
    rows, series = [], {}
    for turn in (90.0, 60.0):
        m = corner_map(turn)
        route = plan_route(m, "A", "C")
        path = TrackPath.from_route(m, route)
        series[f"{turn:g}"] = {"track": _track_xy(path, 2), "runs": {}}
        for label, kw in _corner_cases(cfg, l_m):
            w = route_waypoints(m, route, precision="high", max_turn_deg=45.0, **kw)
            plan = plan_trajectory(w, start_heading=0.0)
            ideal = simulate(plan, path, seeds=[seeds[0]], weights=OPEN_LOOP, config=idealised_config(0.02))
            real = simulate(plan, path, seeds=seeds, weights=TABLE_4_6, faults=cfg.fault("light"),
                            config=realistic_config())
            rec = {
                "idealised": {"max_error_m": float(ideal.max_error_m[0]), "rms_error_m": float(ideal.rms_error_m[0]),
                              "time_s": float(ideal.time_s[0]), "waypoints": len(w)},
                "realistic": {"max_error_m": _stats(real.max_error_m), "rms_error_m": _stats(real.rms_error_m),
                              "time_s": _stats(real.time_s), "completed": float(np.mean(real.completed)),
                              "on_track": float(np.mean(real.max_error_m <= LEFT_TRACK_M))},
                "plan_time_s": plan.duration_s,
            }
            out[f"{turn:g}deg/{label}"] = rec
            series[f"{turn:g}"]["runs"][label] = _trace(ideal)
            rows.append({"turn_deg": turn, "case": label, "tau_m": kw["tau_m"] if kw["tau_m"] else 0.0,
                         "ideal_max_error_m": rec["idealised"]["max_error_m"],
                         "ideal_rms_error_m": rec["idealised"]["rms_error_m"], "ideal_time_s": rec["idealised"]["time_s"],
                         "real_max_error_median_m": rec["realistic"]["max_error_m"]["median"],
                         "real_max_error_p90_m": rec["realistic"]["max_error_m"]["p90"],
                         "real_time_median_s": rec["realistic"]["time_s"]["median"],
                         "real_on_track_share": rec["realistic"]["on_track"]})
    findings = []
    for turn in ("90", "60"):
        err = {lab: out[f"{turn}deg/{lab}"]["idealised"]["max_error_m"] for lab in ("tau=1l", "tau=2l", "tau=3l", "rotate")}
        tim = {lab: out[f"{turn}deg/{lab}"]["idealised"]["time_s"] for lab in err}
        grows = err["tau=1l"] < err["tau=2l"] < err["tau=3l"]
        findings.append(_finding(
            f"{turn}° corner: no aid-point trajectory follows the track exactly; τ = l is precise; larger τ is "
            "worse (Fig. 4.7–4.8)",
            "idealised max error " + ", ".join(f"{k} {_mm(v)}" for k, v in err.items() if k != "rotate"),
            "yes" if grows and err["tau=1l"] > 0.001 else "partly",
            "" if grows else "the error does not grow monotonically with τ here"))
        findings.append(_finding(
            f"{turn}° corner: rotating in place at the node is more precise, but slower",
            f"rotate: max error {_mm(err['rotate'])}, {tim['rotate']:.1f} s vs τ = l {_mm(err['tau=1l'])}, "
            f"{tim['tau=1l']:.1f} s",
            "yes" if err["rotate"] < err["tau=1l"] and tim["rotate"] > tim["tau=1l"] else
            ("partly" if err["rotate"] < err["tau=1l"] else "no"),
            "" if tim["rotate"] > tim["tau=1l"] else "eq. 3.11 drives the tight aid-point arc at V_m = 0.2|R| + "
            "0.05 m/s, nearly as slowly as the rotation's 0.05 m/s wheels, so the rotation costs no extra time"))
    r90 = out["90deg/tau=1l"]["realistic"]
    findings.append(_finding(
        "(not studied in the thesis) the same corners on the realistic robot with Table 4.6 and light faults",
        f"90°, τ = l: max error {_spread_mm(r90['max_error_m'])}, on track in {_pct(r90['on_track'])} of "
        f"{len(seeds)} seeds; rotate: {_spread_mm(out['90deg/rotate']['realistic']['max_error_m'])}",
        "n/a", "the line sensors sit 3 cm ahead of the axle and see the outgoing line early, so follow-line "
               "and the aid-point arc turn twice"))
    return {
        "title": "Aid points at sharp corners (Fig. 4.7, 4.8)",
        "protocol": f"Two 1 m straights meeting at a 90° and a 60° turn. Waypoints: the control points, with the "
                    f"corner node replaced by two aid points at τ = l, 2l, 3l (l = {l_m} m) on the track before and "
                    "after it, or kept and turned in place. One arc per waypoint. Error = lateral distance of the "
                    "axle to the painted corner.",
        "modes": MODES_TEXT["idealised"] + " — open loop, as in section 4.3 (the figures); "
                 + MODES_TEXT["realistic"] + f" — Table 4.6 weights, light faults, {len(seeds)} seeds (table only).",
        "parameters": {"turns_deg": [90, 60], "leg_m": 1.0, "l_m": l_m, "tau_m": [l_m, 2 * l_m, 3 * l_m],
                       "realistic_faults": "light"},
        "results": out, "findings": findings, "tables": {"aid_points": rows}, "series": series,
    }


# --------------------------------------------------------------------------- 3 routes
FIG_4_9 = (("Q", "H"), ("B", "U"), ("L", "J"), ("H", "K"))


def exp_routes(cfg: ReproduceConfig) -> dict[str, Any]:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    fig = {}
    m = load_map("piping")
    for a, b in FIG_4_9:
        rt = plan_route(m, a, b, tie_break="thesis")
        rd = plan_route(m, a, b)
        fig[f"{a}-{b}"] = {"edges": [str(e) for e in rt.edges], "nodes": list(rt.nodes), "cost": rt.cost,
                           "default_tie_break_nodes": list(rd.nodes), "default_tie_break_cost": rd.cost}
    maps_out, rows = {}, []
    for name in ("factory", "office", "piping"):
        m = load_map(name)
        names = [n.name for n in m.nodes]
        idx = {n: k for k, n in enumerate(names)}
        dense = np.full((len(names), len(names)), np.inf)
        for e in m.edges:  # the cheapest of parallel edges, each direction on its own
            for a, b, wgt in ((e.start, e.end, e.forward_weight), (e.end, e.start, e.backward_weight)):
                if wgt is not None:
                    dense[idx[a], idx[b]] = min(dense[idx[a], idx[b]], wgt)
        ii, jj = np.nonzero(np.isfinite(dense))
        dist = dijkstra(csr_matrix((dense[ii, jj], (ii, jj)), shape=dense.shape), directed=True)
        t0 = time.perf_counter()
        worst, ties, n_pairs, hops = 0.0, 0, 0, []
        for a in names:
            for b in names:
                if a == b:
                    continue
                rd = plan_route(m, a, b)
                rt = plan_route(m, a, b, tie_break="thesis")
                n_pairs += 1
                worst = max(worst, abs(rd.cost - dist[idx[a], idx[b]]), abs(rt.cost - dist[idx[a], idx[b]]))
                ties += rd.nodes != rt.nodes
                hops.append(len(rd.edges))
                rows.append({"map": name, "start": a, "goal": b, "cost": rd.cost, "nodes": " ".join(rd.nodes),
                             "thesis_tie_break_nodes": " ".join(rt.nodes), "scipy_cost": float(dist[idx[a], idx[b]])})
        maps_out[name] = {"pairs": n_pairs, "max_cost_difference_vs_scipy": worst, "tie_break_differs": ties,
                          "edges_per_route": _stats(hops), "wall_s": time.perf_counter() - t0}
    series = {"routes": {k: v["edges"] for k, v in fig.items()}, "nodes": {k: v["nodes"] for k, v in fig.items()}}
    fig_text = "; ".join(f"{k.replace('-', '→')}: {' '.join(v['edges'])}" for k, v in fig.items())
    total = sum(v["pairs"] for v in maps_out.values())
    worst = max(v["max_cost_difference_vs_scipy"] for v in maps_out.values())
    ties = sum(v["tie_break_differs"] for v in maps_out.values())
    return {
        "title": "Path planning: Dijkstra on the directed weights (Fig. 4.9)",
        "protocol": "The four routes of Fig. 4.9 on the piping map with the MATLAB tie-break of annex F.1 "
                    "(first minimum in node order), and every ordered pair of nodes on the three maps with both "
                    "tie-breaks; every cost cross-checked against scipy.sparse.csgraph's Dijkstra.",
        "modes": "no simulation",
        "parameters": {"tie_breaks": ["thesis", "default"], "fig_4_9": [list(p) for p in FIG_4_9]},
        "results": {"fig_4_9": fig, "all_pairs": maps_out},
        "findings": [
            _finding("Fig. 4.9: Dijkstra finds the least-cost routes Q→H, B→U, L→J, H→K (the routes are omitted "
                     "from our copy of the thesis)", fig_text, "n/a",
                     "computed, not compared: the thesis copy omits them. Q→H has a tie: the default rule "
                     f"(fewest edges) picks {' '.join(fig['Q-H']['default_tie_break_nodes'])}"),
            _finding("the planner returns least-cost routes on every map",
                     f"{total} ordered pairs on 3 maps: largest cost difference to scipy {worst:.1e}; the two "
                     f"tie-breaks pick different routes (same cost) for {ties} pairs", "yes" if worst < 1e-9 else "no"),
        ],
        "tables": {"routes": rows},
        "series": series,
    }


# --------------------------------------------------------------------------- 4 transport and inspection
TRANSPORT_CASES = (("office", "M'", "B", 15), ("office", "J", "A5", 20), ("piping", "L", "C", 30),
                   ("piping", "I", "T", 21), ("factory", "B", "K", 12), ("factory", "B", "H", 14),
                   ("factory", "B", "E", 12), ("factory", "tour", "", 53))
#: The thesis' inspection point counts (section 4.5) per map.
INSPECTION_POINTS = {"office": 1700, "piping": 1200, "factory": 3100}
#: Dense spacing [m]: the factory tour (67.2 m) in the thesis' 3100 points.
INSPECTION_SPACING_M = 0.0217


def _route_of(m: TopoMap, a: str, b: str):
    return tour_route(m, FACTORY_TOUR) if a == "tour" else plan_route(m, a, b)


def _ideal_run(m: TopoMap, route, path: TrackPath, w: Waypoints, seed: int, record: float | None = 0.05):
    plan = plan_trajectory(w, start_heading=_start_heading(m, route))
    return simulate(plan, path, seeds=[seed], weights=OPEN_LOOP, config=idealised_config(record)), plan


def _mission_summary(results) -> dict[str, Any]:
    return {"reached": float(np.mean([r.reached for r in results])),
            "on_track": float(np.mean([r.max_error_m <= LEFT_TRACK_M for r in results])),
            "max_error_m": _stats([r.max_error_m for r in results]),
            "rms_error_m": _stats([r.rms_error_m for r in results]),
            "time_s": _stats([r.time_s for r in results]),
            "outcomes": {o: int(sum(r.outcome == o for r in results)) for o in sorted({r.outcome for r in results})}}


def _transport_like(cfg: ReproduceConfig, inspection: bool) -> dict[str, Any]:
    seeds = list(cfg.seeds)
    cases = TRANSPORT_CASES if not cfg.quick else (TRANSPORT_CASES[0], TRANSPORT_CASES[4])
    out, rows, series = {}, [], {}
    for mapname, a, b, n_thesis in cases:
        m = load_map(mapname)
        route = _route_of(m, a, b)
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
        series[key] = {"map": mapname, "track": _track_xy(path, 10), "runs": {}}
        for vname, kw in variants.items():
            w = route_waypoints(m, route, **kw)
            ideal, plan = _ideal_run(m, route, path, w, seeds[0])
            opts = MissionOptions(sim=replace(MISSION_SIM, mode="dynamic", record_every_s=0.1), faults=cfg.fault("light"), **kw)
            if inspection or a == "tour":
                real = run_inspection(m, route.nodes, seeds=seeds, options=opts)
            else:
                real = run_transport(m, a, b, seeds=seeds, options=opts)
            arcs = [abs(math.degrees(sg.turn_rad)) for sg in plan.segments if sg.kind == "arc"]
            rec[vname] = {"points": len(w), "arc_turn_deg": _stats(arcs),
                          "idealised": {"max_error_m": float(ideal.max_error_m[0]),
                                        "rms_error_m": float(ideal.rms_error_m[0]), "time_s": float(ideal.time_s[0])},
                          "realistic": _mission_summary(real)}
            rr = rec[vname]["realistic"]
            series[key]["runs"][vname] = _trace(ideal) | {
                "label": f"{vname}, idealised: {len(w)} pts, max {_mm(float(ideal.max_error_m[0]))}", "style": "-"}
            tr = real[0].trace()
            series[key]["runs"][f"{vname} realistic"] = {
                "x": tr[:, 1].tolist(), "y": tr[:, 2].tolist(), "style": "--",
                "label": f"{vname}, realistic seed {seeds[0]}: {real[0].outcome}, max {_mm(real[0].max_error_m)}"}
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
            _finding("points used per route (thesis count in brackets)", "high precision: " + counts, "n/a",
                     "the thesis does not say how it chose its points; ours are every control point of the edges"),
            _finding("despite few points, the planned trajectory is precise enough to follow the line (open loop)",
                     f"idealised, high precision: {n_ok_hi}/{len(hi_ideal)} routes within 10 mm (max error "
                     f"{_mm(min(hi_ideal))}–{_mm(max(hi_ideal))}); low precision (nodes only): "
                     f"{_mm(min(lo_ideal))}–{_mm(max(lo_ideal))}",
                     "yes" if n_ok_hi == len(hi_ideal) else ("partly" if n_ok_hi else "no"),
                     "one arc per point ends at heading θ + 2φ: a heading error e at one point becomes −e at the "
                     "next (exactly so on a circle), it never decays, so on a curve the heading swings about each chord "
                     "(median |γ| per arc "
                     + ", ".join(f"{v['high']['arc_turn_deg']['median']:.0f}°" for v in out.values())
                     + ") and each arc bulges off the line by centimetres; aid points at τ = l cut a 90° corner by "
                       "~3 cm by construction"),
            _finding("(realistic) the same few points with the hybrid controller",
                     f"reached the goal in {_pct(reached)} of route × seed runs; "
                     + ", ".join(f"{k.split('/')[1]} {_pct(h['reached'])}" for k, h in zip(out, hi_real)),
                     "n/a", "the zig-zag of the sparse one-arc plan swings the sensors off the 2 cm line for longer "
                            "than the 2 s that count as lost; P_line = 0.2 cannot pull the robot back in time. The "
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
            _finding("inspection used about 1700 / 1200 / 3100 points (office / piping / factory)", counts, "n/a",
                     "the thesis' inspection tours are not given; we drive the transport routes densely"),
            _finding("with dense points the robot follows the track with minimal deviation",
                     f"idealised max error {_mm(min(ideal))}–{_mm(max(ideal))}; realistic: on track in "
                     f"{_pct(on)} of route × seed runs, median max error "
                     + ", ".join(f"{k.split('/')[1]} {_mm(h['max_error_m']['median'])}" for k, h in zip(out, real)),
                     "yes" if max(ideal) <= LEFT_TRACK_M and on >= 0.9 else "partly"),
        ],
        "tables": {"inspection": r["rows"]}, "series": r["series"],
    }


# --------------------------------------------------------------------------- 5 gain sweep
def _gains(cfg: ReproduceConfig) -> list[float]:
    return [1.0, 3.0, 5.0, 8.0, 10.0, 12.0, 15.0] if cfg.quick else [float(k) for k in range(1, 16)]


def _sweep(cfg: ReproduceConfig, track: str, mode: str, values: list, kind: str,
           faults: Sequence[str], k_r: float | None = None, gain_width_m: float | None = None,
           profile: Any = None) -> dict[str, Any]:
    """One batched simulation: every value × fault × seed on ``track``; returns per-(fault, value) stats."""
    _, path, plan = _test_track(track)
    seeds = list(cfg.seeds)
    grid = [(f, v, s) for f in faults for v in values for s in seeds]
    if kind == "k_r":
        krs = [v for _, v, _ in grid]
        ws: Any = REACTIVE_ONLY
    else:
        krs = [k_r] * len(grid)
        ws = [SchemaWeights.free_path(round(v, 10), round(1 - v, 10)) for _, v, _ in grid]
    conf = replace(idealised_config() if mode == "idealised" else realistic_config(), gain_width_m=gain_width_m)
    res = simulate(plan, path, seeds=[s for *_, s in grid], k_r=krs, weights=ws,
                   faults=[cfg.fault(f) for f, _, _ in grid], config=conf, profile=profile)
    n = len(seeds)
    out: dict[str, Any] = {}
    rows = []
    for fi, f in enumerate(faults):
        per = {}
        for vi, v in enumerate(values):
            sl = slice((fi * len(values) + vi) * n, (fi * len(values) + vi + 1) * n)
            mx, rms = res.max_error_m[sl], res.rms_error_m[sl]
            per[f"{v:g}"] = {"rms_error_m": _stats(rms), "max_error_m": _stats(mx),
                             "on_track": float(np.mean(mx <= LEFT_TRACK_M)),
                             "completed": float(np.mean(res.completed[sl])),
                             "progress_share": _stats(res.stop_progress_m[sl] / path.s[-1]),
                             "time_s": _stats(res.time_s[sl])}
            for s, a, b, c, g in zip(seeds, rms, mx, res.completed[sl], res.stop_progress_m[sl]):
                rows.append({"track": track, "mode": mode, "faults": f, kind: v, "seed": s, "rms_error_m": float(a),
                             "max_error_m": float(b), "completed": bool(c), "progress_m": float(g)})
        # best value per seed (lowest eq. 4.1 error): its spread over seeds
        block = res.rms_error_m[fi * len(values) * n:(fi + 1) * len(values) * n].reshape(len(values), n)
        best_per_seed = np.asarray(values)[np.argmin(block, axis=0)]
        means = block.mean(axis=1)
        b = int(np.argmin(means))
        # values not significantly worse than the best: paired over seeds (same seed, same noise
        # stream), mean difference under two standard errors
        diff = block - block[b]
        se = diff.std(axis=1, ddof=1) / math.sqrt(n) if n > 1 else np.zeros(len(values))
        equivalent = [float(values[k]) for k in range(len(values)) if k == b or diff[k].mean() < 2 * se[k]]
        out[f] = {"values": per, "best": float(values[b]), "equivalent": equivalent,
                  "best_per_seed": _stats(best_per_seed), "rank": [float(values[k]) for k in np.argsort(means)]}
    return {"by_fault": out, "rows": rows, "wall_s": res.wall_s, "robots": len(grid)}


def exp_gain_sweep(cfg: ReproduceConfig) -> dict[str, Any]:
    gains = _gains(cfg)
    out, rows = {}, []
    for mode in ("idealised", "realistic"):
        for track in ("straight", "curve"):
            r = _sweep(cfg, track, mode, gains, "k_r", ("light", "severe"))
            out[f"{mode}/{track}"] = r["by_fault"] | {"robots": r["robots"], "wall_s": r["wall_s"]}
            rows += r["rows"]
    findings = []
    for mode in ("idealised", "realistic"):
        for track, thesis_best in (("straight", 5.0), ("curve", 12.0)):
            bf = out[f"{mode}/{track}"]
            best = {f: bf[f]["best"] for f in ("light", "severe")}
            sp = {f: bf[f]["best_per_seed"] for f in ("light", "severe")}
            eq = {f: bf[f]["equivalent"] for f in ("light", "severe")}
            ok = [thesis_best in eq[f] for f in best]
            findings.append(_finding(
                f"best K_R on the {'5 m straight' if track == 'straight' else '2 m radius curve'}: {thesis_best:g} "
                "(Fig. 4.19–4.20)",
                f"{mode}: " + "; ".join(f"{f} faults {best[f]:g}, not significantly worse: {_ranges(eq[f])} "
                                        f"(each seed's own best: median {sp[f]['median']:g}, p10–p90 "
                                        f"{sp[f]['p10']:g}–{sp[f]['p90']:g})" for f in best),
                "yes" if all(ok) else ("partly" if any(ok) else "no"),
                "" if all(ok) else _gain_why(mode, track)))
    ten = {}
    for key, bf in out.items():
        for f in ("light", "severe"):
            v = bf[f]["values"]
            ten[f"{key}/{f}"] = v["10"]["rms_error_m"]["mean"] / v[f"{bf[f]['best']:g}"]["rms_error_m"]["mean"]
    for mode in ("idealised", "realistic"):
        sub = {k.split("/", 1)[1]: x for k, x in ten.items() if k.startswith(mode)}
        findings.append(_finding(
            "K_R = 10 is good in all four cases (5 and 12 excellent in two, poor in the others)",
            f"{mode}: mean eq. 4.1 error at K_R = 10 ÷ at the best K_R — "
            + ", ".join(f"{k.replace('/', ' ')} {x:.2f}" for k, x in sub.items()),
            "yes" if max(sub.values()) < 1.5 else ("partly" if min(sub.values()) < 1.5 else "no"),
            "" if max(sub.values()) < 1.5 else "K_R = 10 is within 1.5× of the best in "
            f"{sum(x < 1.5 for x in sub.values())} of 4 cases"))
    prog = {g: out["realistic/straight"]["light"]["values"][f"{g:g}"]["progress_share"]["median"] for g in gains}
    prog_i = {g: out["idealised/straight"]["light"]["values"][f"{g:g}"]["progress_share"]["median"] for g in gains}
    findings.append(_finding(
        "(not in the thesis) how far the robot gets: V_M is at the 0.30 m/s limit on the straight, so eq. 3.15–3.16 "
        "clamped can only slow one wheel — every correction costs speed",
        "share of the 5 m covered in the plan's time (idealised) / before the odometry says 'done' (realistic), "
        "light faults: " + ", ".join(f"K_R {g:g}: {_pct(prog_i[g])} / {_pct(prog[g])}" for g in gains
                                     if g in (1.0, 5.0, 10.0, 15.0)),
        "n/a", "a high gain turns line following into a zig-zag of one wheel stopping; the wheels' odometry "
               "counts the zig-zag, so the robot stops short"))
    return {
        "title": "Reactive gain K_R (Fig. 4.19, 4.20)",
        "protocol": "Follow-line only, weights (P_goal, P_line) = (0, 1), K_R = " + ", ".join(f"{g:g}" for g in gains)
                    + ", on the 5 m straight and the 2 m radius quarter circle, light and severe faults; all "
                      "gains × faults × seeds of a track in one batched simulation. Best K_R = lowest mean eq. 4.1 "
                      "error over seeds; 'per seed' = the spread of each seed's own best K_R.",
        "modes": "both: " + MODES_TEXT["idealised"] + "; " + MODES_TEXT["realistic"] + ".",
        "parameters": {"k_r": gains, "faults": ["light", "severe"], "weights": [0, 1], "seeds": list(cfg.seeds),
                       "noise_hold_s": cfg.noise_hold_s, "gain_width_m": 0.02},
        "results": out, "findings": findings, "tables": {"gain_sweep": rows}, "series": {"k_r": gains},
    }


def _ranges(values: list[float]) -> str:
    """[3, 4, 5, 8] → '3–5, 8' (integer runs)."""
    vs = sorted(values)
    parts, start = [], 0
    for k in range(1, len(vs) + 1):
        if k == len(vs) or vs[k] != vs[k - 1] + 1:
            parts.append(f"{vs[start]:g}" if k - 1 == start else f"{vs[start]:g}–{vs[k - 1]:g}")
            start = k
    return ", ".join(parts)


def _gain_why(mode: str, track: str) -> str:
    return ("gains in the 'not significantly worse' set cannot be told apart with these seeds, and a single run "
            "(as in the thesis) may pick any of them. " + _gain_mode_why(mode))


def _gain_mode_why(mode: str) -> str:
    if mode == "idealised":
        return ("the CDRT offset at the axle leaves the proportional law undamped: larger K_R oscillates "
                "faster, and which gain 'wins' depends on the noise realisation (see the per-seed spread)")
    return ("the PI speed loop rejects the motor noise (the encoders see it), so only the unseen bias is left "
            "to correct, and a higher gain mostly adds the line sensors' quantisation limit cycle: the lowest "
            "gain wins under severe faults; all errors stay below 1.5 mm")


# --------------------------------------------------------------------------- 6 weight sweep
def _pairs(cfg: ReproduceConfig) -> list[float]:
    return [0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0] if cfg.quick else [round(0.1 * k, 1) for k in range(11)]


def _pair_name(p_goal: float) -> str:
    return f"({p_goal:g};{1 - p_goal:.1f})".replace("1.0)", "1)").replace("0.0)", "0)")


def exp_weight_sweep(cfg: ReproduceConfig) -> dict[str, Any]:
    pairs = _pairs(cfg)
    out, rows = {}, []
    thesis_kr = {"straight": 5.0, "curve": 12.0, "composite": 10.0}
    for mode in ("idealised", "realistic"):
        for track in ("straight", "curve"):
            r = _sweep(cfg, track, mode, pairs, "p_goal", ("light", "severe"), k_r=thesis_kr[track])
            out[f"{mode}/{track}"] = r["by_fault"] | {"k_r": thesis_kr[track], "robots": r["robots"]}
            rows += r["rows"]
        r = _sweep(cfg, "composite", mode, pairs, "p_goal", ("severe",), k_r=10.0)
        out[f"{mode}/composite"] = r["by_fault"] | {"k_r": 10.0, "robots": r["robots"]}
        rows += r["rows"]
    # the composite track's trajectory with (0.8, 0.2), severe faults, first seed, both modes
    _, path, plan = _test_track("composite")
    traj = {}
    for mode in ("idealised", "realistic"):
        conf = (idealised_config if mode == "idealised" else realistic_config)(0.02)
        res = simulate(plan, path, seeds=[cfg.seeds[0]], k_r=10.0, weights=SchemaWeights.free_path(0.8, 0.2),
                       faults=cfg.fault("severe"), config=conf)
        traj[mode] = _trace(res)
    findings = []
    for mode in ("idealised", "realistic"):
        findings += _weight_findings(out, mode, pairs)
    return {
        "title": "Behaviour weights (P_goal, P_line) (Fig. 4.21–4.26)",
        "protocol": "(P_goal, P_line) from (0, 1) to (1, 0) — " + ", ".join(_pair_name(p) for p in pairs)
                    + " — on the straight (K_R = 5) and the curve (K_R = 12) with light and severe faults, then the "
                      "composite track (straight, curve, straight, curve, straight) with severe faults and K_R = 10. "
                      "All pairs × faults × seeds of a track in one batched simulation.",
        "modes": "both: " + MODES_TEXT["idealised"] + "; " + MODES_TEXT["realistic"] + ". Fig. 4.26-style "
                 "trajectories: first seed.",
        "parameters": {"p_goal": pairs, "k_r": thesis_kr, "faults": {"straight": ["light", "severe"],
                                                                    "curve": ["light", "severe"],
                                                                    "composite": ["severe"]},
                       "seeds": list(cfg.seeds), "noise_hold_s": cfg.noise_hold_s},
        "results": out, "findings": findings, "tables": {"weight_sweep": rows},
        "series": {"p_goal": pairs, "composite_track": _track_xy(path, 2), "composite_runs": traj},
    }


def _weight_findings(out: dict, mode: str, pairs: list[float]) -> list[dict[str, str]]:
    def mean_rms(track, f):
        return {p: out[f"{mode}/{track}"][f]["values"][f"{p:g}"]["rms_error_m"]["mean"] for p in pairs}

    def on(track, f):
        return {p: out[f"{mode}/{track}"][f]["values"][f"{p:g}"]["on_track"] for p in pairs}

    def top(d, k=3):
        return [p for p in sorted(d, key=d.get)[:k]]

    def names(ps):
        return ", ".join(_pair_name(p) for p in ps)

    rows = []
    ls, lc = mean_rms("straight", "light"), mean_rms("curve", "light")
    ok = top(ls, 1) == [0.0] and top(lc, 1) == [1.0]
    rows.append(_finding("light faults: best on the straight (0;1) purely reactive, on the curve (1;0) purely "
                         "deliberative; (0,8;0,2) second best in both",
                         f"{mode}: straight best {names(top(ls))}; curve best {names(top(lc))}; (0,8;0,2) ranks "
                         f"{sorted(ls, key=ls.get).index(0.8) + 1 if 0.8 in ls else '-'} and "
                         f"{sorted(lc, key=lc.get).index(0.8) + 1 if 0.8 in lc else '-'} of {len(pairs)}",
                         "yes" if ok else ("partly" if top(ls, 1) == [0.0] or top(lc, 1) == [1.0] else "no"),
                         "" if ok else "light noise (±1 mm/s) barely moves any pair off the line: the ranking "
                                       "is decided by sub-millimetre differences"))
    ss, sc = mean_rms("straight", "severe"), mean_rms("curve", "severe")
    mx_open = out[f"{mode}/straight"]["severe"]["values"]["1"]["max_error_m"]["median"]
    rows.append(_finding("severe faults: (1;0) purely deliberative is bad, 'coming close to the edge of the track'",
                         f"{mode}: (1;0) max error median {_mm(mx_open)} on the straight "
                         f"(on track in {_pct(on('straight', 'severe')[1.0])} of seeds)",
                         "partly" if mx_open > LEFT_TRACK_M else "no",
                         "with the severe fault as the SPEC reads it (+0.005 m/s on one wheel, ±0.01 m/s noise) open "
                         "loop drifts far beyond the line's edge, not 'close to' it; the thesis' units or hold time "
                         "may differ" if mx_open > 0.05 else ""))
    rows.append(_finding("severe faults, best pairs: straight (0;1), (0,5;0,5), (0,3;0,7), (0,2;0,8); curve "
                         "(0,9;0,1), (0,6;0,4), (0,8;0,2)",
                         f"{mode}: straight {names(top(ss, 4))}; curve {names(top(sc, 3))}",
                         _overlap_verdict(top(ss, 4), [0.0, 0.5, 0.3, 0.2], top(sc, 3), [0.9, 0.6, 0.8]),
                         "with seeds, neighbouring pairs differ by less than their spread over seeds"))
    total = {p: ls[p] + lc[p] + ss[p] + sc[p] for p in pairs}
    rows.append(_finding("sum over the four runs: (0,8;0,2), (0,3;0,7), (0,5;0,5), (0,9;0,1) stand out",
                         f"{mode}: lowest summed mean error {names(top(total, 4))}",
                         _overlap_verdict(top(total, 4), [0.8, 0.3, 0.5, 0.9]), ""))
    oc = on("composite", "severe")
    keep = [p for p in pairs if oc[p] == 1.0]
    share = ", ".join(f"{_pair_name(p)} {_pct(oc[p])}" for p in pairs)
    thesis_keep = [0.8, 0.9]
    agree = "yes" if set(keep) == set(p for p in thesis_keep if p in pairs) else (
        "partly" if set(keep) & set(thesis_keep) else "no")
    rows.append(_finding("composite track, severe faults, K_R = 10: only (0,8;0,2) and (0,9;0,1) keep the maximum "
                         "error under 0.01 m",
                         f"{mode}: share of seeds within 0.01 m — {share}",
                         agree, "" if agree == "yes" else _composite_why(mode, keep, pairs)))
    return rows


def _overlap_verdict(got_a, want_a, got_b=None, want_b=None) -> str:
    hits = len(set(got_a) & set(want_a)) + (len(set(got_b) & set(want_b)) if got_b is not None else 0)
    size = len(want_a) + (len(want_b) if want_b is not None else 0)
    return "yes" if hits >= size - 1 else ("partly" if hits else "no")


def _composite_why(mode: str, keep: list[float], pairs: list[float]) -> str:
    lost = [p for p in pairs if p not in keep]
    text = (f"held by {', '.join(_pair_name(p) for p in keep) or 'no pair'}; not by "
            f"{', '.join(_pair_name(p) for p in lost) or 'none'}. ")
    if mode == "idealised":
        return text + ("The severe fault's constant bias on one wheel is corrected only by the line term "
                       "(P_line·K_R); with the true offset at the axle and no damping, the more weight on "
                       "follow-goal, the further the bias pushes the robot. The outcome depends strongly on the "
                       "noise hold time (see the sensitivity section).")
    return text + ("Our robot's PI speed loop rejects the motor noise (the encoders see it), leaving the unseen "
                   "bias, which any line weight of 0.2 or more corrects; the sensors 3 cm ahead of the axle damp "
                   "the loop. The thesis' Simulink model had neither.")


# --------------------------------------------------------------------------- 7 rose (annex G)
def _allocate(total: int, lengths: np.ndarray) -> np.ndarray:
    """Largest-remainder split of ``total`` interior points over edges by length."""
    share = total * lengths / lengths.sum()
    k = np.floor(share).astype(int)
    for j in np.argsort(-(share - k))[: total - k.sum()]:
        k[j] += 1
    return k


def rose_waypoints(m: TopoMap, route, path: TrackPath, n_points: int, aid_m: float | None,
                   rotate_centre: bool = False, centre: str = "M") -> Waypoints:
    """Annex G's control points on the tour, ``n_points`` in all: the nodes (at each interior pass
    through ``centre``, two aid points ``aid_m`` along the track before and after it instead, or
    the node itself with a turn in place if ``rotate_centre``), plus points spread evenly over the
    rest of the track, split between its stretches by length."""
    node_s = np.asarray(path.node_s, dtype=float)
    fixed: list[tuple[float, str, str | None]] = []
    gaps: list[bool] = []  # per interval between consecutive fixed points: may hold control points
    for j, s0 in enumerate(node_s):
        name = path.nodes[j]
        if name == centre and aid_m is not None and 0 < j < len(node_s) - 1:
            fixed += [(s0 - aid_m, "aid", None), (s0 + aid_m, "aid", None)]
            gaps += [False, True]
        else:
            fixed.append((float(s0), "node", name))
            gaps.append(True)
    gaps = gaps[: len(fixed) - 1]
    starts = np.array([f[0] for f in fixed])
    if np.any(np.diff(starts) <= 0):
        raise ValueError(f"aid points {aid_m} m from {centre} overlap a neighbouring node")
    lengths = np.diff(starts) * np.array(gaps, dtype=float)
    extra = n_points - len(fixed)
    if extra < 0:
        raise ValueError(f"{n_points} control points cannot hold the tour's {len(fixed)} nodes and aid points")
    interior = _allocate(extra, lengths) if extra else np.zeros(len(lengths), dtype=int)
    pts: list[tuple[float, str, str | None]] = []
    for k, f in enumerate(fixed):
        pts.append(f)
        if k < len(lengths) and interior[k]:
            pts += [(float(v), "control", None)
                    for v in np.linspace(starts[k], starts[k + 1], interior[k] + 2)[1:-1]]
    xy = np.array([path.point_at(v) for v, _, _ in pts])
    xy.setflags(write=False)
    kinds = tuple(k for _, k, _ in pts)
    nodes = tuple(n for _, _, n in pts)
    rotate = tuple(rotate_centre and n == centre for n in nodes)
    return Waypoints(xy, kinds, nodes, (None,) * len(xy), rotate, (0.0,) * len(xy))


def exp_rose(cfg: ReproduceConfig) -> dict[str, Any]:
    m = load_map("factory")
    route = tour_route(m, FACTORY_TOUR)
    path = TrackPath.from_route(m, route)
    heading = _start_heading(m, route)
    seeds = list(cfg.seeds)
    cases = [("17 points, through C", 17, None, False), ("41 points, aid 0.1", 41, 0.1, False),
             ("124 points, aid 0.1", 124, 0.1, False), ("124 points, aid 0.2", 124, 0.2, False),
             ("124 points, aid 0.3", 124, 0.3, False), ("124 points, rotate at C", 124, None, True)]
    out, rows, series = {}, [], {"track": _track_xy(path, 10), "runs": {}, "points": {}}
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
               "realistic": {"max_error_m": _stats(real.max_error_m), "time_s": _stats(real.time_s),
                             "completed": float(np.mean(real.completed)),
                             "on_track": float(np.mean(real.max_error_m <= LEFT_TRACK_M))}}
        out[label] = rec
        series["runs"][label] = _trace(ideal)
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
        _finding("17 points: the robot passes through all of them but leaves the path; 41 and 124 follow it; more "
                 "points, more precision",
                 f"idealised max error: 17 → {_mm(e[k17])}, 41 → {_mm(e[k41])}, 124 → {_mm(e[k124])}",
                 "yes" if e[k17] > e[k41] > e[k124] else ("partly" if e[k17] > e[k124] else "no")),
        _finding("aid points 0.2 from C are more accurate than 0.1 or 0.3; 0.3 passes far from C",
                 f"idealised max error: 0.1 → {_mm(e[a1])}, 0.2 → {_mm(e[a2])}, 0.3 → {_mm(e[a3])}; closest "
                 f"approach to C: " + ", ".join(f"{d} → {_mm(out[k]['idealised']['closest_to_centre_m'])}"
                                               for d, k in (("0.1", a1), ("0.2", a2), ("0.3", a3))),
                 "yes" if e[a2] < min(e[a1], e[a3]) and e[a3] > e[a1] else
                 ("partly" if e[a3] > e[a2] else "no"),
                 "" if e[a2] < min(e[a1], e[a3]) else
                 "the aid points sit on our smooth track; a 0.1 m cut of a 45° crossing is already small"),
        _finding("rotating at C is more accurate but takes longer",
                 f"rotate: {_mm(e[rot])}, {t[rot]:.0f} s vs aid 0.1: {_mm(e[a1])}, {t[a1]:.0f} s",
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


# --------------------------------------------------------------------------- sensitivity
def exp_sensitivity(cfg: ReproduceConfig) -> dict[str, Any]:
    """Our own choices, varied: the fault noise hold time and eq. 3.15's w."""
    holds = [0.001, 0.01, 0.05, 0.2] if not cfg.quick else [0.001, 0.05]
    out, rows = {}, []
    for hold in holds:
        c2 = replace(cfg, noise_hold_s=hold)
        for mode in ("idealised", "realistic"):
            r = _sweep(c2, "composite", mode, [0.8], "p_goal", ("severe",), k_r=10.0)
            v = r["by_fault"]["severe"]["values"]["0.8"]
            s = _sweep(c2, "straight", mode, [0.0], "p_goal", ("light",), k_r=5.0)["by_fault"]["light"]["values"]["0"]
            out[f"hold={hold:g}/{mode}"] = {"composite_severe_0.8": v, "straight_light_reactive": s}
            rows.append({"noise_hold_s": hold, "mode": mode,
                         "composite_on_track_share": v["on_track"], "composite_max_error_median_m": v["max_error_m"]["median"],
                         "straight_rms_mean_m": s["rms_error_m"]["mean"],
                         "straight_max_error_median_m": s["max_error_m"]["median"]})
    # eq. 3.15's w: the text's line width (0.02 m) vs annex F.3's code (0.2 m, a gain 10 times lower)
    pairs = _pairs(cfg)
    w_out = {}
    for mode in ("idealised", "realistic"):
        for w in (0.02, 0.2):
            r = _sweep(cfg, "composite", mode, pairs, "p_goal", ("severe",), k_r=10.0, gain_width_m=w)
            w_out[f"w={w:g}/{mode}"] = {f"{p:g}": r["by_fault"]["severe"]["values"][f"{p:g}"]["on_track"] for p in pairs}
    out["gain_width"] = w_out
    # the sensors' lead ahead of the axle (chosen: 3 cm); realistic mode only (idealised uses the axle)
    from ..robot import load_profile

    base = load_profile("asuro")
    leads = [0.0, 0.015, 0.03, 0.05] if not cfg.quick else [0.0, 0.03]
    lead_out = {}
    for lead in leads:
        prof = replace(base, line_sensors=replace(base.line_sensors, forward_m=lead))
        v = _sweep(cfg, "composite", "realistic", [0.8], "p_goal", ("severe",), k_r=10.0,
                   profile=prof)["by_fault"]["severe"]["values"]["0.8"]
        lead_out[f"{lead:g}"] = v
        rows.append({"sensor_lead_m": lead, "mode": "realistic", "composite_on_track_share": v["on_track"],
                     "composite_max_error_median_m": v["max_error_m"]["median"]})
    out["sensor_lead"] = lead_out
    lead_line = "; ".join(f"{float(k) * 100:g} cm: on track {_pct(v['on_track'])}, max {_mm(v['max_error_m']['median'])}"
                          for k, v in lead_out.items())

    def keep(key):
        return ", ".join(_pair_name(float(p)) for p, v in w_out[key].items() if v == 1.0) or "none"

    line = "; ".join(f"{r['noise_hold_s'] * 1000:g} ms: composite on track {_pct(r['composite_on_track_share'])}, "
                     f"max {_mm(r['composite_max_error_median_m'])}"
                     for r in rows if r["mode"] == "realistic" and "noise_hold_s" in r)
    line_i = "; ".join(f"{r['noise_hold_s'] * 1000:g} ms: {_pct(r['composite_on_track_share'])}, "
                       f"max {_mm(r['composite_max_error_median_m'])}"
                       for r in rows if r["mode"] == "idealised" and "noise_hold_s" in r)
    return {
        "title": "Sensitivity to our own choices",
        "protocol": "The thesis says the fault noise is uniform in ±0.001 / ±0.01 m/s but not how often it changes. "
                    "We hold each value for 50 ms by default; here the composite track (severe faults, K_R = 10, "
                    "(0,8;0,2)) and the straight (light faults, reactive only, K_R = 5) are rerun with hold times "
                    + ", ".join(f"{h * 1000:g} ms" for h in holds) + ". Then eq. 3.15's w (text vs code), and "
                    "the sensors' lead ahead of the axle: " + ", ".join(f"{v * 100:g} cm" for v in leads) + ".",
        "modes": "both modes",
        "parameters": {"noise_hold_s": holds, "gain_width_m": [0.02, 0.2], "p_goal": pairs, "sensor_lead_m": leads},
        "results": out,
        "findings": [_finding("(our choice) fault noise hold time", f"realistic — {line}; idealised — {line_i}", "n/a",
                              "a longer hold lets the noise integrate into heading drift; the thesis' choice is "
                              "unknown"),
                     _finding("(our choice) the line sensors 3 cm ahead of the axle (the thesis gives no "
                              "position): composite, severe faults, (0,8;0,2), K_R = 10, realistic",
                              lead_line, "n/a",
                              "a lead turns the offset the sensors see into offset plus heading, which damps the "
                              "proportional law; at the axle (0 cm) it is undamped, as in the thesis' CDRT"),
                     _finding("(erratum) w in eq. 3.15: 0.02 m in the text, 0.2 m in annex F.3's code; could the "
                              "code's value explain the composite result ((0,8;0,2) and (0,9;0,1) only)?",
                              "pairs on track in every seed, composite, severe: "
                              + "; ".join(f"{k}: {keep(k)}" for k in w_out), "n/a",
                              _w_verdict(w_out))],
        "tables": {"sensitivity": rows}, "series": {},
    }


def _w_verdict(w_out: dict[str, dict[str, float]]) -> str:
    hits = [k for k, v in w_out.items() if {p for p, x in v.items() if x == 1.0} == {"0.8", "0.9"}]
    if hits:
        return "reproduced with " + ", ".join(hits)
    return "neither value reproduces the thesis' composite result"


#: name → function, in report order.
EXPERIMENTS: dict[str, Callable[[ReproduceConfig], dict[str, Any]]] = {
    "calibration": exp_calibration,
    "aid-points": exp_aid_points,
    "routes": exp_routes,
    "transport": exp_transport,
    "inspection": exp_inspection,
    "gain-sweep": exp_gain_sweep,
    "weight-sweep": exp_weight_sweep,
    "rose": exp_rose,
    "sensitivity": exp_sensitivity,
}


def run_experiment(name: str, cfg: ReproduceConfig) -> dict[str, Any]:
    """Run one experiment; adds ``name`` and ``wall_s``."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; choose from {', '.join(EXPERIMENTS)}")
    t0 = time.perf_counter()
    r = EXPERIMENTS[name](cfg)
    r["name"] = name
    r["wall_s"] = time.perf_counter() - t0
    return r


def config_dict(cfg: ReproduceConfig) -> dict[str, Any]:
    d = asdict(cfg)
    d["seeds"] = list(cfg.seeds)
    return d

