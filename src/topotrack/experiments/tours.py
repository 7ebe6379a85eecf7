"""Beyond the thesis: the mission planner its conclusion asks for — inspection tours computed, not typed.

Chapter 5: Dijkstra "possui a limitação de encontrar o melhor caminho apenas em casos de um único
objetivo", and the future work is to make the mission planning "mais dinâmica e automática". The
thesis' factory inspection (Fig. 4.12d) is a tour written by hand. Here ``planning.tours.cover_tour``
computes, for each built-in map, the least-cost closed walk that drives every edge (the windy postman:
each direction costs its own weight ψ = d·σ), with the lower bound that proves it optimal; the
factory's tour starts where the thesis' does (B). Each tour, and the thesis' hand tour beside the
factory's, is checked for covering every edge and driven as an inspection by the missions'
controller (dynamic mode, light and severe faults, every seed): cost, track length, time driven,
share of runs that end at the start on the line.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..maps import load_map
from ..maps.track import track_network
from ..planning.routes import Route, route_cost
from ..planning.tours import cover_tour
from .protocol import (
    FACTORY_TOUR,
    LEFT_TRACK_M,
    ReproduceConfig,
    behaviours_text,
    finding,
    missions_sim,
    modes_behaviours,
)
from .stats import mm, pct, summary_stats
from .verdicts import not_compared

# Imported inside the functions that use them: for start-up time, numba loads only when those functions run.

__all__ = ["exp_tours", "TOUR_MAPS"]

#: map → the node its computed tour starts at (the factory's: where the thesis' hand tour starts)
TOUR_MAPS = {"factory": FACTORY_TOUR[0], "office": None, "piping": None}
FAULT_LEVELS = ("light", "severe")


def _measure(m, route: Route) -> dict[str, Any]:
    """What a tour is on paper: its cost from the map's weights, its track length [m], the edges it
    leaves undriven (none for a tour that covers the map) and how often it turns back on an edge."""
    net = track_network(m)
    driven = {e.id for e in route.edges}
    return {
        "nodes": list(route.nodes),
        "edges": [{"id": e.id, "reversed": e.reversed} for e in route.edges],
        "cost": route_cost(m, route.edges),
        "length_m": float(sum(net[e.id].length_m for e in route.edges)),
        "edges_driven": len(route.edges),
        "map_edges": len(m.edges),
        "uncovered": sorted({e.id for e in m.edges} - driven),
        "turn_backs": sum(a.id == b.id for a, b in zip(route.edges, route.edges[1:])),
    }


def _drive(cfg: ReproduceConfig, m, route: Route, fault: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The tour driven by the missions' controller on every seed: summary and one row per seed."""
    from ..missions import MissionOptions, run_inspection

    opts = MissionOptions(faults=cfg.fault(fault), sim=missions_sim())
    rs = run_inspection(m, route, seeds=list(cfg.seeds), options=opts)
    rows = [
        {
            "seed": r.seed,
            "faults": fault,
            "reached": r.reached,
            "outcome": r.outcome,
            "time_s": r.time_s,
            "distance_m": r.distance_m,
            "max_error_m": r.max_error_m,
        }
        for r in rs
    ]
    on_line = [r.reached and r.max_error_m <= LEFT_TRACK_M for r in rs]
    done = [r for r in rs if r.reached] or rs
    return {
        "on_line": float(np.mean(on_line)),
        "outcomes": sorted({r.outcome for r in rs}),
        "time_s": summary_stats([r.time_s for r in done]),
        "distance_m": summary_stats([r.distance_m for r in done]),
        "max_error_m": summary_stats([r.max_error_m for r in done]),
    }, rows


def _tour_case(
    cfg: ReproduceConfig, name: str, label: str, m, route: Route, extra: dict[str, Any]
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """One tour on paper and driven at each fault level; the CSV rows carry the map and the tour."""
    case = {**_measure(m, route), **extra, "driven": {}}
    rows = []
    for fault in FAULT_LEVELS:
        case["driven"][fault], got = _drive(cfg, m, route, fault)
        rows += [{"map": name, "tour": label, **r} for r in got]
    return case, rows


def _driven_text(c: dict[str, Any]) -> str:
    d = c["driven"]
    return (
        f"cost {c['cost']:.2f}, {c['length_m']:.2f} m of track, driven in "
        f"{d['light']['time_s']['median']:.1f} s (median, light faults), on the line "
        + ", ".join(f"{pct(d[f]['on_line'])} {f}" for f in FAULT_LEVELS)
        + f", median max error {mm(d['light']['max_error_m']['median'])} light, "
        f"{mm(d['severe']['max_error_m']['median'])} severe"
    )


def _covered_text(*cases: dict[str, Any]) -> str:
    """Whether every tour drives every edge of its map (checked, not assumed)."""
    missed = sorted({e for c in cases for e in c["uncovered"]})
    return f"every one of {cases[0]['map_edges']} edges driven by both" if not missed else f"edges missed: {missed}"


def exp_tours(cfg: ReproduceConfig) -> dict[str, Any]:
    """Computed coverage tours of the three maps, and the thesis' hand tour of the factory beside its own."""
    results: dict[str, Any] = {}
    drawn: dict[str, tuple[str, Route]] = {}
    rows: list[dict[str, Any]] = []
    for name, start in TOUR_MAPS.items():
        m = load_map(name)
        t = cover_tour(m, start or m.nodes[0].name)
        results[name], got = _tour_case(
            cfg,
            name,
            "computed",
            m,
            t.route(),
            {"lower_bound": t.lower_bound, "optimal": t.optimal, "solver": t.solver, "solve_s": t.wall_s},
        )
        rows += got
        drawn[name] = (name, t.route())
        if name == "factory":
            from ..missions.inspection import tour_route

            hand = tour_route(m, FACTORY_TOUR)
            results["factory (thesis, by hand)"], got = _tour_case(cfg, name, "thesis", m, hand, {})
            rows += got
            drawn["factory (thesis, by hand)"] = (name, hand)
    hand, auto = results["factory (thesis, by hand)"], results["factory"]
    others = [n for n in TOUR_MAPS if n != "factory"]
    return {
        "title": "Beyond the thesis: inspection tours computed (the mission planner of chapter 5)",
        "protocol": "Each built-in map's least-cost closed walk over every edge (windy postman, each direction "
        "its own weight ψ; integer programme, HiGHS, with its proved lower bound), from B on the "
        "factory (where the thesis' hand tour starts) and from the first node elsewhere; each tour "
        "and the thesis' factory tour checked to cover every edge and driven as an inspection "
        f"(missions' controller, dynamic mode, light and severe faults, {len(cfg.seeds)} seeds).",
        "behaviours": modes_behaviours(missions=missions_sim()),
        "modes": "missions (dynamic, " + behaviours_text(missions_sim()) + "; beyond the thesis)",
        "parameters": {
            "starts": {n: s or load_map(n).nodes[0].name for n, s in TOUR_MAPS.items()},
            "faults": list(FAULT_LEVELS),
        },
        "results": results,
        "findings": [
            finding(
                "(future work, ch. 5) the mission planning should be more automatic; the factory tour "
                "(Fig. 4.12d) is written by hand",
                f"factory from B, {_covered_text(auto, hand)} — computed: "
                f"{_driven_text(auto)}, {'proved optimal' if auto['optimal'] else 'not proved optimal'} "
                f"(bound {auto['lower_bound']:.2f}, {auto['solve_s']:.2f} s); thesis' hand tour: "
                f"{_driven_text(hand)}; the computed tour costs {1 - auto['cost'] / hand['cost']:.0%} less",
                not_compared("future work of the thesis, not a result of it"),
                "the cost ψ = d·σ prices each direction's preference, not time: both tours drive every edge "
                "once, the computed one in more preferred directions",
            ),
            finding(
                "(ours) the office's and the piping's whole networks, toured",
                "; ".join(
                    f"{n}: {_driven_text(results[n])}, {results[n]['turn_backs']} half turns at dead "
                    f"ends, {'proved optimal' if results[n]['optimal'] else 'gap open'}"
                    for n in others
                ),
                not_compared("beyond the thesis"),
                "under the severe faults the robot leaves the 1 cm band where it drives off after a half turn "
                "at a dead end: the wheels' bias moves the axle off the line during the 3 s turn on the spot, "
                "and the sensors, 3 cm ahead, close the turn on the line with the axle still beside it"
                if any(
                    results[n]["driven"]["severe"]["on_line"] < results[n]["driven"]["light"]["on_line"] for n in others
                )
                else "",
            ),
        ],
        "tables": {"tours": rows},
        "series": {"tours": drawn},
    }
