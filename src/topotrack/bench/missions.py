"""The mission planner's figures of ``topotrack bench``: multi-stop orders and pickup-and-delivery
against OR-Tools' routing at the same time limit, coverage tours, and the tours against networkx's
Chinese postman where the weights are the same both ways (where the windy postman is that problem).

OR-Tools (``ortools``, the ``bench`` extra) is what people reach for: ``RoutingModel`` with one
vehicle from the start to the goal, the arc costs in micro-units (it takes integers), the cheapest
arc first and guided local search for the whole time limit; pickup and delivery as its
``AddPickupAndDelivery`` with the same vehicle and a cumulative dimension keeping each drop after
its pickup. Ours is ``planning.multistop.order_stops`` with the same limit (it stops early when it
has proved its order optimal). Both get the same cost matrices: random stops on an 11 × 11 grid map
with random weights each way, the least cost between every two stops.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Any

import numpy as np

from ..maps import build_map, load_map
from ..planning.tours import cover_tour
from .maps import grid_map

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run; the optional extras topotrack[bench] (networkx), topotrack[bench] (ortools) only where used.

__all__ = [
    "ortools_order",
    "order_instances",
    "multistop",
    "jobs_vs_ortools",
    "multistop_vs_ortools",
    "tours",
    "postman_vs_networkx",
]

#: micro-units of cost per unit, for OR-Tools' integer arc costs
_SCALE = 1e6


def ortools_order(c: np.ndarray, time_limit_s: float, pairs: tuple[tuple[int, int], ...] = ()) -> list[int]:
    """OR-Tools' order of the stops 1 … n of ``c`` (start row 0, goal the last row) within
    ``time_limit_s`` [s], each (pickup, drop) of ``pairs`` in that order. Raises ImportError without it."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    n = c.shape[0]
    cm = np.where(np.isfinite(c), np.round(c * _SCALE), 1e12).astype(np.int64).tolist()
    man = pywrapcp.RoutingIndexManager(n, 1, [0], [n - 1])
    model = pywrapcp.RoutingModel(man)
    arc = model.RegisterTransitCallback(lambda i, j: cm[man.IndexToNode(i)][man.IndexToNode(j)])
    model.SetArcCostEvaluatorOfAllVehicles(arc)
    if pairs:
        model.AddDimension(arc, 0, 10**15, True, "cost")
        dim = model.GetDimensionOrDie("cost")
        for p, d in pairs:
            pi, di = man.NodeToIndex(p), man.NodeToIndex(d)
            model.AddPickupAndDelivery(pi, di)
            model.solver().Add(model.VehicleVar(pi) == model.VehicleVar(di))
            model.solver().Add(dim.CumulVar(pi) <= dim.CumulVar(di))
    prm = pywrapcp.DefaultRoutingSearchParameters()
    prm.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    prm.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    prm.time_limit.FromMilliseconds(max(1, int(time_limit_s * 1000)))
    sol = model.SolveWithParameters(prm)
    if sol is None:
        raise RuntimeError("OR-Tools found no order")
    order, idx = [], sol.Value(model.NextVar(model.Start(0)))
    while not model.IsEnd(idx):
        order.append(man.IndexToNode(idx))
        idx = sol.Value(model.NextVar(idx))
    return order


def order_instances(count: int, lo: int, hi: int, seed: int, jobs: bool = False) -> list[np.ndarray]:
    """``count`` cost matrices of lo … hi stops (``jobs``: lo … hi jobs, a pickup and a drop each, the
    route ending at its last drop) between random distinct nodes of the bench's grid map."""
    from ..planning.multistop import stop_costs

    m = grid_map(11)[0]
    names = [n.name for n in m.nodes]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = int(rng.integers(lo, hi + 1)) * (2 if jobs else 1)
        stops = [names[k] for k in rng.choice(len(names), n + 2, replace=False)]
        c = stop_costs(m, stops)
        if jobs:  # as plan_jobs without a goal: the way from the last drop to the end is free
            c[:, -1] = 0.0
        out.append(c)
    return out


def _side_by_side(instances: list[np.ndarray], time_limit_s: float, jobs: bool) -> dict[str, Any]:
    """Ours and OR-Tools on every instance at ``time_limit_s``: cost ratios, times, proofs."""
    from ..planning.multistop import order_cost, order_stops

    ratios, ours_s, proved = [], [], []
    for c in instances:
        n = c.shape[0] - 2
        before = [[] if k % 2 == 0 else [k] for k in range(n)] if jobs else None
        pairs = tuple((k, k + 1) for k in range(1, n + 1, 2)) if jobs else ()
        t = time.perf_counter()
        order, cost, bound, _ = order_stops(c, before=before, time_limit_s=time_limit_s)
        ours_s.append(time.perf_counter() - t)
        proved.append(cost <= bound + 1e-9 * max(1.0, bound))
        theirs = order_cost(c, ortools_order(c, time_limit_s, pairs))
        ratios.append(cost / theirs)
    r = np.array(ratios)
    return {
        "vs_ortools_share": float(np.mean(r <= 1.0 + 1e-9)),
        "cost_ratio_p05": float(np.quantile(r, 0.05)),
        "cost_ratio_median": float(np.median(r)),
        "cost_ratio_max": float(r.max()),
        "ours_s_median": float(np.median(ours_s)),
        "proved_share": float(np.mean(proved)),
        "instances": len(r),
        "cost_ratios": [round(float(v), 6) for v in r],
    }


#: the figures of one side-by-side comparison (the bench's keys: ``{prefix}_{figure}``); None without OR-Tools
_FIGURES = (
    "vs_ortools_share",
    "cost_ratio_p05",
    "cost_ratio_median",
    "cost_ratio_max",
    "ours_s_median",
    "proved_share",
    "instances",
    "time_limit_s",
)


def _warm() -> None:
    """Compile the local search once, so that no instance's time limit pays for it."""
    from ..planning.multistop import order_stops

    for c in order_instances(1, 14, 14, 99):
        order_stops(c, exact_stops=0, time_limit_s=0.05)
        order_stops(c, exact_stops=0, time_limit_s=0.05, before=[[] if k % 2 == 0 else [k] for k in range(14)])


def _vs_ortools(prefix: str, quick: bool, sizes: tuple[int, int, int, int], jobs: bool) -> dict[str, Any]:
    """``sizes`` = (instances, quick instances, fewest, most stops or jobs); 1 s each (0.5 s quick)."""
    try:
        import ortools  # noqa: F401
    except ImportError:
        return {f"{prefix}_{k}": None for k in _FIGURES}
    _warm()
    limit = 0.5 if quick else 1.0
    count, few, lo, hi = sizes
    seed = 12 if jobs else 11  # not the instances the search was tuned on
    r = _side_by_side(order_instances(few if quick else count, lo, hi, seed, jobs), limit, jobs)
    return {f"{prefix}_{k}": v for k, v in (r | {"time_limit_s": limit}).items()}


def multistop_vs_ortools(quick: bool) -> dict[str, Any]:
    """20–50 stops, 40 instances (5 with ``quick``), ours beside OR-Tools."""
    return _vs_ortools("multistop", quick, (40, 5, 20, 50), False)


def jobs_vs_ortools(quick: bool) -> dict[str, Any]:
    """Pickup and delivery, 10–25 jobs, 20 instances (3 with ``quick``), ours beside OR-Tools."""
    return _vs_ortools("jobs", quick, (20, 3, 10, 25), True)


def multistop() -> dict[str, float]:
    """The order of 12 via nodes proved optimal (Held–Karp) on a random instance: its wall time, the
    best of 3; and the local search's cost alone (no time for kicks) over that optimum."""
    from ..planning.multistop import order_stops

    rng = np.random.default_rng(0)
    pts = rng.uniform(0.0, 10.0, (14, 2))
    c = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)) * rng.uniform(1.0, 1.3, (14, 14))
    best = math.inf
    for _ in range(3):
        t = time.perf_counter()
        _, cost, _, _ = order_stops(c)
        best = min(best, time.perf_counter() - t)
    return {
        "multistop_exact_12_s": best,
        "multistop_heuristic_vs_exact_12": order_stops(c, exact_stops=0, time_limit_s=0.0)[1] / cost,
    }


def tours() -> dict[str, float]:
    """Coverage tours of every edge: the slowest of the three built-in maps and a random 11 × 11 grid of
    220 edges with a random weight each way (the issue's "200 edges"), with the gap to the bound."""

    found = [cover_tour(m, m.nodes[0].name, time_limit_s=10.0) for m in map(load_map, ("factory", "office", "piping"))]
    grid = grid_map(11)[0]
    t = cover_tour(grid, grid.nodes[0].name, time_limit_s=60.0)
    return {
        "tour_builtin_max_s": max(x.wall_s for x in found),
        "tour_builtin_optimal": float(all(x.optimal for x in found)),
        "tour_grid220_s": t.wall_s,
        "tour_grid220_gap": (t.cost - t.lower_bound) / t.cost,
    }


def _symmetric(m):
    """``m`` with each edge's backward weight set to its forward weight (one-way edges made two-way)."""

    return build_map(
        m.name,
        [(n.name, n.x, n.y) for n in m.nodes],
        [
            (
                e.id,
                e.start,
                e.end,
                e.forward_weight if e.forward_weight is not None else e.backward_weight,
                e.forward_weight if e.forward_weight is not None else e.backward_weight,
                e.points,
            )
            for e in m.edges
        ],
    )


def _networkx_postman(m) -> float:
    """The Chinese postman's cost by networkx: every edge once, plus a minimum-weight perfect matching
    of the odd-degree nodes by their shortest distances."""
    import networkx as nx

    g = nx.MultiGraph()
    g.add_weighted_edges_from([(e.start, e.end, e.forward_weight) for e in m.edges])
    odd = [v for v, d in g.degree() if d % 2]
    dist = dict(nx.all_pairs_dijkstra_path_length(g))
    k = nx.Graph()
    k.add_weighted_edges_from((a, b, -dist[a][b]) for a, b in itertools.combinations(odd, 2))
    match = nx.max_weight_matching(k, maxcardinality=True)
    return sum(w for _, _, w in g.edges(data="weight")) + sum(dist[a][b] for a, b in match)


def postman_vs_networkx() -> dict[str, float | None]:
    """Our tour's cost on the built-in maps and the bench grid with symmetric weights, against networkx's
    Chinese postman on the same maps: the largest relative difference (0 when they agree)."""
    try:
        import networkx  # noqa: F401
    except ImportError:
        return {"postman_vs_networkx_max_rel_diff": None, "postman_maps": None}

    maps = [_symmetric(m) for m in (*map(load_map, ("factory", "office", "piping")), grid_map(11)[0])]
    diff = max(abs(cover_tour(m, m.nodes[0].name).cost / _networkx_postman(m) - 1.0) for m in maps)
    return {"postman_vs_networkx_max_rel_diff": diff, "postman_maps": len(maps)}
