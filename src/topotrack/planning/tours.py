"""Coverage tours: the least-cost closed walk from a node that drives every required edge at least once.

Every edge has a weight per direction (ψ = d·σ, thesis eq. 3.1–3.3), so covering edges is the
*windy* postman problem. It is solved exactly as an integer programme over the map's directed
traversals (scipy's ``milp``, HiGHS): ``x⁺ₑ``, ``x⁻ₑ`` ≥ 0 whole traversals of edge e each way (a
direction the map closes has none), at least one of them for a required edge, as many walks into
every node as out of it, each traversal costing its direction's weight. Where the edges driven
fall apart into pieces that the start does not reach (required edges far from each other, the
"rural" case), a cut is added — a closed walk from the start that enters a set of nodes also
leaves it: at least two traversals across its boundary — and the programme solved again, until
the walk is one piece. The walk itself is an Euler circuit of the traversals (Hierholzer). HiGHS
proves the bound; past the time limit the best walk found and its gap are reported.

>>> from topotrack.maps import load_map
>>> t = cover_tour(load_map("factory"), "B")
>>> t.optimal, t.nodes[0] == t.nodes[-1] == "B", len(t.covered)
(True, True, 16)
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import MapError, NoRouteError
from .graph import blocked_set, components
from .routes import Route, RouteEdge

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = ["Tour", "cover_tour"]


@dataclass(frozen=True)
class Tour:
    """A closed walk: its nodes (first = last = start), its edges with direction, its cost, the proved
    lower bound, whether it is optimal, the edges it had to cover, the solver and its wall time."""

    map_name: str
    start: str
    nodes: tuple[str, ...]
    edges: tuple[RouteEdge, ...]
    cost: float
    lower_bound: float
    optimal: bool
    covered: tuple[str, ...]
    solver: str
    wall_s: float

    def route(self) -> Route:
        """The tour as a :class:`Route` (to draw it, or to drive it as an inspection)."""
        return Route(self.map_name, self.nodes, self.edges, self.cost)

    def to_dict(self) -> dict:
        """The ``topotrack tour --json`` object."""
        return {
            "map": self.map_name,
            "start": self.start,
            "nodes": list(self.nodes),
            "edges": [{"id": e.id, "reversed": e.reversed} for e in self.edges],
            "cost": self.cost,
            "lower_bound": self.lower_bound,
            "optimal": self.optimal,
            "covered": list(self.covered),
            "solver": self.solver,
            "wall_s": self.wall_s,
        }


def _arcs(m: TopoMap, blocked: frozenset[str]) -> list[tuple[str, bool, str, str, float]]:
    """Every open direction of every edge not blocked: (edge id, reversed, from, to, weight)."""
    arcs = []
    for e in m.edges:
        if e.id in blocked:
            continue
        if e.forward_weight is not None:
            arcs.append((e.id, False, e.start, e.end, float(e.forward_weight)))
        if e.backward_weight is not None:
            arcs.append((e.id, True, e.end, e.start, float(e.backward_weight)))
    return arcs


def _pieces(arcs: list, x: np.ndarray, start: str) -> list[set[str]]:
    """The node sets of the pieces of the walk's traversals that do not hold ``start``."""
    used = [a for a, k in zip(arcs, x) if k > 0.5]
    index = {n: i for i, n in enumerate(dict.fromkeys(n for _, _, u, v, _ in used for n in (u, v)))}
    label = components(len(index), [(index[u], index[v]) for _, _, u, v, _ in used])
    groups: dict[int, set[str]] = defaultdict(set)
    for _, _, u, v, _ in used:
        groups[int(label[index[u]])] |= {u, v}
    return [g for g in groups.values() if start not in g]


def _solve(arcs: list, nodes: list[str], required: set[str], cuts: list[set[str]], time_limit_s: float):
    from scipy.optimize import Bounds, LinearConstraint, milp

    n = len(arcs)
    index = {name: i for i, name in enumerate(nodes)}
    rows, lo, hi = [], [], []
    balance = np.zeros((len(nodes), n))
    for k, (_, _, u, v, _) in enumerate(arcs):
        balance[index[u], k] += 1.0
        balance[index[v], k] -= 1.0
    rows.append(balance)
    lo.append(np.zeros(len(nodes)))
    hi.append(np.zeros(len(nodes)))
    for eid in sorted(required):
        rows.append(np.array([[1.0 if a[0] == eid else 0.0 for a in arcs]]))
        lo.append([1.0])
        hi.append([np.inf])
    for s in cuts:
        rows.append(np.array([[1.0 if (a[2] in s) != (a[3] in s) else 0.0 for a in arcs]]))
        lo.append([2.0])
        hi.append([np.inf])
    res = milp(
        np.array([a[4] for a in arcs]),
        integrality=np.ones(n),
        constraints=LinearConstraint(np.vstack(rows), np.concatenate(lo), np.concatenate(hi)),
        bounds=Bounds(0, np.inf),
        options={"time_limit": max(time_limit_s, 0.1)},
    )
    return res


def _euler(arcs: list, x: np.ndarray, start: str) -> tuple[list[str], list[RouteEdge]]:
    """An Euler circuit from ``start`` through every traversal (Hierholzer), as nodes and edges."""
    out: dict[str, list[int]] = defaultdict(list)
    for k, (_, _, u, _, _) in enumerate(arcs):
        out[u] += [k] * int(round(x[k]))
    for u in out:
        out[u].reverse()  # pop from the end: the map's order first
    stack, walk = [(start, -1)], []
    while stack:
        u, via = stack[-1]
        if out[u]:
            k = out[u].pop()
            stack.append((arcs[k][3], k))
        else:
            walk.append(stack.pop())
    walk.reverse()
    return [u for u, _ in walk], [RouteEdge(arcs[k][0], arcs[k][1]) for _, k in walk[1:]]


def cover_tour(
    m: TopoMap,
    start: str,
    *,
    cover: Iterable[str] | None = None,
    blocked: Iterable[str] = (),
    time_limit_s: float = 60.0,
) -> Tour:
    """The least-cost closed walk from ``start`` that drives every edge of ``cover`` (default: every edge
    not blocked) at least once, each way costing its weight. Raises ``UnknownNodeError`` /
    ``UnknownEdgeError`` for names not on the map, ``MapError`` for a required edge that is blocked,
    ``NoRouteError`` when no closed walk from ``start`` can cover them."""
    t0 = time.perf_counter()
    m.node(start)
    blocked_ids = blocked_set(m, blocked)
    required = set(blocked_set(m, cover)) if cover is not None else {e.id for e in m.edges} - blocked_ids
    if required & blocked_ids:
        raise MapError(f"map {m.name!r}: edges {sorted(required & blocked_ids)} are both to cover and blocked")
    arcs = _arcs(m, blocked_ids)
    nodes = list(m.nodes.names)
    cuts: list[set[str]] = []
    while True:
        res = _solve(arcs, nodes, required, cuts, time_limit_s - (time.perf_counter() - t0))
        if res.x is None and res.status == 2:  # infeasible: no closed walk from the start covers them
            raise NoRouteError(m.name, start, start, blocked_ids)
        if res.x is None:
            raise MapError(
                f"map {m.name!r}: no tour found within the time limit of {time_limit_s:g} s ({res.message.strip()})"
            )
        x = np.round(res.x)
        pieces = [
            p
            for p in _pieces(arcs, x, start)
            if any(a[0] in required and a[2] in p for a, k in zip(arcs, x) if k > 0.5)
        ]
        if not pieces:
            break
        cuts += pieces  # a required stretch the start's walk does not reach: enter and leave it
    stray = set().union(*_pieces(arcs, x, start))  # closed walks the start never reaches: none required
    x[[k for k, a in enumerate(arcs) if a[2] in stray]] = 0.0
    walk_nodes, walk_edges = _euler(arcs, x, start) if x.any() else ([start], [])
    cost = float(sum(a[4] * k for a, k in zip(arcs, x)))
    bound = float(getattr(res, "mip_dual_bound", cost) if res.status != 0 else cost)
    optimal = res.status == 0 and math.isclose(cost, bound, rel_tol=1e-9, abs_tol=1e-12)
    return Tour(
        m.name,
        start,
        tuple(walk_nodes),
        tuple(walk_edges),
        cost,
        min(bound, cost),
        optimal,
        tuple(sorted(required)),
        "scipy.milp (HiGHS)",
        time.perf_counter() - t0,
    )
