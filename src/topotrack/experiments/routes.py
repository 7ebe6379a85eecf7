"""Experiment 3: path planning on the three maps (thesis Fig. 4.9), cross-checked with scipy."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..maps.io import load_map
from ..planning.routes import plan_route
from .protocol import ReproduceConfig, finding
from .stats import summary_stats
from .verdicts import not_compared, part, verdict

__all__ = ["FIG_4_9", "exp_routes"]


FIG_4_9 = (("Q", "H"), ("B", "U"), ("L", "J"), ("H", "K"))


def exp_routes(cfg: ReproduceConfig) -> dict[str, Any]:

    fig = {}
    m = load_map("piping")
    for a, b in FIG_4_9:
        rt = plan_route(m, a, b, tie_break="thesis")
        rd = plan_route(m, a, b)
        fig[f"{a}-{b}"] = {
            "edges": [str(e) for e in rt.edges],
            "nodes": list(rt.nodes),
            "cost": rt.cost,
            "default_tie_break_nodes": list(rd.nodes),
            "default_tie_break_cost": rd.cost,
        }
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
                rows.append(
                    {
                        "map": name,
                        "start": a,
                        "goal": b,
                        "cost": rd.cost,
                        "nodes": " ".join(rd.nodes),
                        "thesis_tie_break_nodes": " ".join(rt.nodes),
                        "scipy_cost": float(dist[idx[a], idx[b]]),
                    }
                )
        maps_out[name] = {
            "pairs": n_pairs,
            "max_cost_difference_vs_scipy": worst,
            "tie_break_differs": ties,
            "edges_per_route": summary_stats(hops),
            "wall_s": time.perf_counter() - t0,
        }
    series = {"routes": {k: v["edges"] for k, v in fig.items()}, "nodes": {k: v["nodes"] for k, v in fig.items()}}
    fig_text = "; ".join(f"{k.replace('-', '→')}: {' '.join(v['edges'])}" for k, v in fig.items())
    total = sum(v["pairs"] for v in maps_out.values())
    worst = max(v["max_cost_difference_vs_scipy"] for v in maps_out.values())
    ties = sum(v["tie_break_differs"] for v in maps_out.values())
    return {
        "title": "Path planning: Dijkstra on the directed weights (Fig. 4.9)",
        "protocol": "The four routes of Fig. 4.9 on the piping map with the MATLAB tie-break of annex F.1 "
        "(among nodes of equal tentative distance, the one listed last in the node table is expanded "
        "first), and every ordered pair of nodes on the three maps with both "
        "tie-breaks; every cost cross-checked against scipy.sparse.csgraph's Dijkstra.",
        "behaviours": {},
        "modes": "no simulation",
        "parameters": {"tie_breaks": ["thesis", "default"], "fig_4_9": [list(p) for p in FIG_4_9]},
        "results": {"fig_4_9": fig, "all_pairs": maps_out},
        "findings": [
            finding(
                "Fig. 4.9: Dijkstra finds the least-cost routes Q→H, B→U, L→J, H→K (the routes are omitted "
                "from our copy of the thesis)",
                fig_text,
                not_compared("the thesis copy omits the routes"),
                "computed, not compared: the thesis copy omits them. Q→H has a tie: the default rule "
                f"(fewest edges) picks {' '.join(fig['Q-H']['default_tie_break_nodes'])}",
            ),
            finding(
                "the planner returns least-cost routes on every map",
                f"{total} ordered pairs on 3 maps: largest cost difference to scipy {worst:.1e}; the two "
                f"tie-breaks pick different routes (same cost) for {ties} pairs",
                verdict("exact", [part("least cost on every pair", worst < 1e-9, f"largest difference {worst:.1e}")]),
            ),
        ],
        "tables": {"routes": rows},
        "series": series,
    }
