"""Route planning on a topological map: Dijkstra over the directed edge weights.

Thesis section 3.3 and annex F.1. An edge used start→end costs its forward weight, used
end→start its backward weight (a reversed edge is written ``-id`` in the thesis and walks its
control points last to first). Zero weights are legal (the office map is full of them).

Tie-break (routes of equal cost are common on these maps), two documented rules:

``"default"``
    Least cost; among routes whose costs agree to 1e-9 (relative), the one with the
    fewest edges; among those, the first found when equal labels are expanded in map
    order (node listed first in the node table first, edges in edge-table order). It does
    not depend on floating-point summation order, so symmetric routes really tie.
``"thesis"``
    The thesis' MATLAB code (annex F.1) exactly: exact float comparisons; among unvisited
    nodes of equal tentative distance the one listed *last* in the node table is expanded
    first; a parent is replaced only on a strictly smaller distance, edges scanned in table
    order, each edge's forward direction before its backward one.

Engines: the first queries on a map run in pure Python (``heapq``); from the
``COMPILED_AFTER``-th on — or at once if numba is imported already, e.g. by the simulator —
a numba-compiled Dijkstra with the same rules and the same results takes over (about 20 µs a
query on the office map instead of 60). Maps over ``LARGE_MAP_NODES`` nodes are planned with
scipy.sparse.csgraph (default rule: least cost, then fewer edges through a 1e-9 per-edge bias).

>>> from topotrack.maps import load_map
>>> r = plan_route(load_map("piping"), "Q", "H")
>>> r.nodes, [str(e) for e in r.edges]
(('Q', 'O', 'M', 'N', 'F', 'H'), ['T20', 'T17', 'T14', 'T13', 'T8'])
>>> plan_route(load_map("piping"), "Q", "H", tie_break="thesis").nodes  # same cost, the thesis' pick
('Q', 'O', 'P', 'N', 'F', 'H')
"""

from __future__ import annotations

import heapq
import math
import sys

import numpy as np
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import NoRouteError, UnknownEdgeError

if TYPE_CHECKING:
    from ..maps.model import Edge, TopoMap

__all__ = ["RouteEdge", "Route", "plan_route", "route_cost", "shortest_costs", "TIE_BREAKS", "WeightFunction"]

#: ``weight(edge, reversed) -> cost or None``; ``None`` hides that direction of the edge.
WeightFunction = Callable[["Edge", bool], "float | None"]
TIE_BREAKS = ("default", "thesis")
_REL_TOL = 1e-9
#: Maps with more nodes than this are planned with scipy.sparse.csgraph (compiled Dijkstra).
LARGE_MAP_NODES = 20_000


@dataclass(frozen=True)
class RouteEdge:
    """An edge of a route with its direction of travel (``reversed`` = driven end→start)."""

    id: str
    reversed: bool = False

    def __str__(self) -> str:
        return f"-{self.id}" if self.reversed else self.id


@dataclass(frozen=True)
class Route:
    """A planned route: node names in order, the edges between them with direction, its cost."""

    map_name: str
    nodes: tuple[str, ...]
    edges: tuple[RouteEdge, ...]
    cost: float
    from_memory: bool = False
    blocked: tuple[str, ...] = field(default=())

    @property
    def start(self) -> str:
        return self.nodes[0]

    @property
    def goal(self) -> str:
        return self.nodes[-1]

    def to_dict(self) -> dict:
        """The ``topotrack plan --json`` object."""
        return {
            "map": self.map_name,
            "start": self.start,
            "goal": self.goal,
            "nodes": list(self.nodes),
            "edges": [{"id": e.id, "reversed": e.reversed} for e in self.edges],
            "cost": self.cost,
            "from_memory": self.from_memory,
        }


class _Graph:
    """Adjacency of a map by node index: per node, (neighbour, edge index, reversed) in edge-table order.

    Also as CSR arrays (``indptr``, ``nbr``, ``edge``, ``rev``; per entry its default ``weight``,
    −1 for a closed direction) for the compiled engine."""

    def __init__(self, m: TopoMap):
        self.names = [n.name for n in m.nodes]
        index = {n: i for i, n in enumerate(self.names)}
        self.adj: list[list[tuple[int, int, bool]]] = [[] for _ in self.names]
        for k, e in enumerate(m.edges):
            a, b = index[e.start], index[e.end]
            self.adj[a].append((b, k, False))
            self.adj[b].append((a, k, True))
        self.index = index
        self.default_weights = [(e.forward_weight, e.backward_weight) for e in m.edges]
        flat = [entry for row in self.adj for entry in row]
        self.indptr = np.cumsum([0] + [len(row) for row in self.adj], dtype=np.int64)
        self.nbr = np.array([v for v, _, _ in flat], dtype=np.int64)
        self.edge = np.array([k for _, k, _ in flat], dtype=np.int64)
        self.rev = np.array([r for _, _, r in flat], dtype=np.bool_)
        self.weight = self.entry_weights(self.default_weights)
        n, e = len(self.names), len(flat)
        self.packed = np.concatenate([[n, e], self.indptr, self.nbr, 2 * self.edge + self.rev]).astype(np.int64)
        ids = [ed.id for ed in m.edges]
        self.route_edges = [RouteEdge(ids[c >> 1], bool(c & 1)) for c in range(2 * len(ids))]
        self.queries = 0

    def entry_weights(self, w: list[tuple[float | None, float | None]]) -> np.ndarray:
        """Per CSR entry, its weight from per-edge (forward, backward) pairs (−1: closed)."""
        pairs = np.array([(-1.0 if f is None else f, -1.0 if b is None else b) for f, b in w], dtype=float)
        return pairs[self.edge, self.rev.astype(np.int64)] if len(self.edge) else np.zeros(0)


def _cached(m: TopoMap, key: str, build: Callable) -> Any:
    # on the map instance itself: an lru_cache would hash the whole (frozen) map on every call
    cache = m.__dict__.setdefault("_planner_cache", {})
    if key not in cache:
        cache[key] = build(m)
    return cache[key]


def _graph(m: TopoMap) -> _Graph:
    return _cached(m, "graph", _Graph)


def _weights(
    m: TopoMap, weight: WeightFunction | None, blocked: frozenset[str]
) -> list[tuple[float | None, float | None]]:
    out: list[tuple[float | None, float | None]] = []
    for e in m.edges:
        if e.id in blocked:
            out.append((None, None))
        elif weight is None:
            out.append((e.forward_weight, e.backward_weight))
        else:
            pair = []
            for rev in (False, True):
                w = weight(e, rev) if e.weight(rev) is not None else None
                if w is not None and (not math.isfinite(w) or w < 0):
                    raise ValueError(f"weight function gave {w!r} for edge {e.id} (reversed={rev}); "
                                     "weights must be finite and non-negative, or None to hide the edge")
                pair.append(w)
            out.append((pair[0], pair[1]))
    return out


def _dijkstra_default(g: _Graph, w: list, source: int, target: int | None):
    inf = math.inf
    n = len(g.names)
    dist = [inf] * n
    hops = [0] * n
    parent: list[tuple[int, int, bool] | None] = [None] * n
    done = [False] * n
    dist[source] = 0.0
    heap = [(0.0, 0, source)]  # (cost, hops, node index): the index orders equal labels by map order
    while heap:
        d, h, u = heapq.heappop(heap)
        if done[u] or d != dist[u] or h != hops[u]:  # a stale entry: u was relabelled since
            continue
        done[u] = True
        if u == target:
            break
        for v, k, rev in g.adj[u]:
            wk = w[k][1] if rev else w[k][0]
            if wk is None or done[v]:
                continue
            nd, nh = d + wk, h + 1
            dv = dist[v]
            tol = _REL_TOL * max(abs(nd), abs(dv) if dv < inf else 0.0)
            if nd < dv - tol or (abs(nd - dv) <= tol and nh < hops[v]):
                dist[v], hops[v], parent[v] = nd, nh, (u, k, rev)
                heapq.heappush(heap, (nd, nh, v))
    return dist, parent


def _dijkstra_thesis(g: _Graph, w: list, source: int, target: int | None):
    n = len(g.names)
    dist = [math.inf] * n
    parent: list[tuple[int, int, bool] | None] = [None] * n
    done = [False] * n
    dist[source] = 0.0
    heap = [(0.0, -source, source)]  # equal distance: the node listed last is expanded first
    while heap:
        d, _, u = heapq.heappop(heap)
        if done[u] or d != dist[u]:
            continue
        done[u] = True
        if u == target:
            break
        for v, k, rev in g.adj[u]:
            wk = w[k][1] if rev else w[k][0]
            if wk is None:
                continue
            nd = d + wk
            if dist[v] > nd:  # strict: never replace a parent on an equal cost
                dist[v], parent[v] = nd, (u, k, rev)
                heapq.heappush(heap, (nd, -v, v))
    return dist, parent


_ENGINES = {"default": _dijkstra_default, "thesis": _dijkstra_thesis}
#: Queries on one map answered in pure Python before the compiled engine takes over (unless numba
#: is imported already): a single query from the command line does not pay numba's import.
COMPILED_AFTER = 8


def _compiled(g: _Graph, weight: np.ndarray, source: int, target: int | None, tie_break: str):
    from ._compiled import dijkstra

    dist, pnode, pedge, prev = dijkstra(g.indptr, g.nbr, weight, g.edge, g.rev, source,
                                        -1 if target is None else target, tie_break == "thesis", _REL_TOL)
    parent = [None if p < 0 else (p, k, r) for p, k, r in zip(pnode.tolist(), pedge.tolist(), prev.tolist())]
    return dist.tolist(), parent


def _use_compiled(g: _Graph) -> bool:
    g.queries += 1
    return g.queries > COMPILED_AFTER or "numba" in sys.modules


_COMPILED_ROUTE: list[Callable] = []  # the compiled query, imported on first use


def _compiled_route() -> Callable:
    if not _COMPILED_ROUTE:
        from ._compiled import route

        _COMPILED_ROUTE.append(route)
    return _COMPILED_ROUTE[0]


def _solve(g: _Graph, w: list | None, source: int, target: int | None, tie_break: str):
    """Dijkstra (the whole tree, or up to ``target``) by the rule ``tie_break``; ``w`` = per-edge
    weight pairs (``None``: the map's)."""
    if _use_compiled(g):
        return _compiled(g, g.weight if w is None else g.entry_weights(w), source, target, tie_break)
    return _ENGINES[tie_break](g, g.default_weights if w is None else w, source, target)


def _check_tie_break(tie_break: str) -> Callable:
    try:
        return _ENGINES[tie_break]
    except KeyError:
        raise ValueError(f"unknown tie_break {tie_break!r}; choose one of {', '.join(TIE_BREAKS)}") from None


def _blocked_set(m: TopoMap, blocked: Iterable[str]) -> frozenset[str]:
    out = frozenset(blocked)
    for b in out:
        if not m.has_edge(b):
            raise UnknownEdgeError(m.name, b, [e.id for e in m.edges])
    return out


def plan_route(
    m: TopoMap,
    start: str,
    goal: str,
    *,
    blocked: Iterable[str] = (),
    weight: WeightFunction | None = None,
    tie_break: str = "default",
) -> Route:
    """The least-cost route from ``start`` to ``goal``.

    Parameters:
        m: the map.
        start, goal: node names.
        blocked: edge ids that cannot be used (in either direction), e.g. for re-planning.
        weight: optional ``weight(edge, reversed) -> float | None`` replacing the map's
            directed weights; returning ``None`` hides that direction of the edge. A direction
            the map closes (a one-way edge) stays closed.
        tie_break: ``"default"`` or ``"thesis"`` (see the module docstring).

    Returns:
        a :class:`Route`; ``start == goal`` gives a route of one node and no edge.

    Raises:
        UnknownNodeError: ``start`` or ``goal`` is not a node (the message suggests close names).
        UnknownEdgeError: a ``blocked`` id is not an edge.
        NoRouteError: the goal cannot be reached; names start, goal and the blocked edges.
    """
    engine = _check_tie_break(tie_break)
    s, t = m.node_index(start), m.node_index(goal)
    blocked_set = _blocked_set(m, blocked)
    if len(m.nodes) > LARGE_MAP_NODES and tie_break == "default":
        return _plan_large(m, s, t, start, goal, weight, blocked_set)
    g = _graph(m)
    w = None if weight is None and not blocked_set else _weights(m, weight, blocked_set)
    blocked_ids = tuple(sorted(blocked_set))
    if _use_compiled(g):
        cost, path = _compiled_route()(g.packed, g.weight if w is None else g.entry_weights(w), s, t, tie_break == "thesis",
                           _REL_TOL)
        if not path.shape[0]:
            raise NoRouteError(m.name, start, goal, blocked_set)
        k = (path.shape[0] + 1) // 2
        p = path.tolist()
        names, redges = g.names, g.route_edges
        return Route(m.name, tuple([names[i] for i in p[:k]]), tuple([redges[c] for c in p[k:]]), cost,
                     blocked=blocked_ids)
    dist, parent = engine(g, g.default_weights if w is None else w, s, t)
    if math.isinf(dist[t]):
        raise NoRouteError(m.name, start, goal, blocked_set)
    nodes = [t]
    edges: list[RouteEdge] = []
    while nodes[-1] != s:
        u, k, rev = parent[nodes[-1]]  # type: ignore[misc]
        edges.append(RouteEdge(m.edges[k].id, rev))
        nodes.append(u)
    return Route(
        map_name=m.name,
        nodes=tuple(g.names[i] for i in reversed(nodes)),
        edges=tuple(reversed(edges)),
        cost=float(dist[t]),
        blocked=blocked_ids,
    )


class _Sparse:
    """A map as a CSR matrix of directed weights (parallel edges: the cheapest kept)."""

    def __init__(self, m: TopoMap, weight: WeightFunction | None, blocked: frozenset[str]):
        from scipy.sparse import csr_matrix

        index = m._node_index
        n = len(m.nodes)
        edges = m.edges
        count = len(edges)
        # int32 indices, as csgraph uses them (int64 ones would be copied on every query)
        itype = np.int32 if max(n, count) < 2**31 - 1 else np.int64
        a = np.fromiter((index[e.start] for e in edges), dtype=itype, count=count)
        b = np.fromiter((index[e.end] for e in edges), dtype=itype, count=count)
        if weight is None:
            nan = math.nan
            wf = np.fromiter((nan if e.forward_weight is None else e.forward_weight for e in edges), float, count)
            wb = np.fromiter((nan if e.backward_weight is None else e.backward_weight for e in edges), float, count)
            if blocked:
                hide = np.fromiter((e.id in blocked for e in edges), dtype=np.bool_, count=count)
                wf[hide] = wb[hide] = nan
        else:
            pairs = _weights(m, weight, blocked)
            wf = np.array([math.nan if f is None else f for f, _ in pairs], dtype=float)
            wb = np.array([math.nan if r is None else r for _, r in pairs], dtype=float)
        k = np.arange(count, dtype=itype)
        okf, okb = ~np.isnan(wf), ~np.isnan(wb)
        rows = np.concatenate([a[okf], b[okb]])
        cols = np.concatenate([b[okf], a[okb]])
        del a, b
        vals = np.concatenate([wf[okf], wb[okb]])
        del wf, wb
        eid = np.concatenate([k[okf], k[okb]])
        rev = np.concatenate([np.zeros(int(okf.sum()), dtype=np.bool_), np.ones(int(okb.sum()), dtype=np.bool_)])
        del k, okf, okb
        size = len(rows)
        positive = vals[vals > 0]
        eps = 1e-9 * (float(positive.min()) if len(positive) else 1.0)
        del positive
        # csgraph treats explicit zeros as missing edges: every edge gets at least eps (the hop tie-break)
        order = np.lexsort((rev, eid, vals, cols, rows))  # equal cost: the first in edge-table order
        rows = rows[order]  # one array at a time: the peak memory holds one copy, not five
        cols = cols[order]
        vals = vals[order]
        eid = eid[order]
        rev = rev[order]
        del order
        keep = np.ones(size, dtype=bool)
        keep[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])  # cheapest of parallel edges
        if not keep.all():
            rows, cols, vals, eid, rev = rows[keep], cols[keep], vals[keep], eid[keep], rev[keep]
        del keep
        self.eid, self.rev = eid, rev
        indptr = np.zeros(n + 1, dtype=itype)
        np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
        del rows
        # rows are sorted and, within a row, columns are sorted: the arrays are CSR already
        vals += eps
        self.matrix = csr_matrix((vals, cols, indptr), shape=(n, n), copy=False)
        self.cols = cols
        self.indptr = indptr

    def edge(self, a: int, b: int) -> tuple[int, bool]:
        lo, hi = self.indptr[a], self.indptr[a + 1]
        j = lo + int(np.searchsorted(self.cols[lo:hi], b))
        return int(self.eid[j]), bool(self.rev[j])


def _sparse(m: TopoMap) -> _Sparse:
    return _cached(m, "sparse", lambda mm: _Sparse(mm, None, frozenset()))


def _plan_large(m: TopoMap, s: int, t: int, start: str, goal: str, weight: WeightFunction | None,
                blocked: frozenset[str]) -> Route:
    from scipy.sparse.csgraph import dijkstra

    sp = _sparse(m) if weight is None and not blocked else _Sparse(m, weight, blocked)
    dist, pred = dijkstra(sp.matrix, directed=True, indices=s, return_predecessors=True)
    if not np.isfinite(dist[t]):
        raise NoRouteError(m.name, start, goal, blocked)
    nodes = [t]
    while nodes[-1] != s:
        nodes.append(int(pred[nodes[-1]]))
    nodes.reverse()
    edges = []
    cost = 0.0
    for a, b in zip(nodes, nodes[1:]):
        k, rev = sp.edge(a, b)
        edges.append(RouteEdge(m.edges[k].id, rev))
        cost += m.edges[k].weight(rev)  # type: ignore[operator]
    return Route(m.name, tuple(m.nodes[i].name for i in nodes), tuple(edges), cost, blocked=tuple(sorted(blocked)))


def shortest_costs(
    m: TopoMap, source: str, *, blocked: Iterable[str] = (), weight: WeightFunction | None = None
) -> dict[str, float]:
    """Least cost from ``source`` to every node it reaches (unreachable nodes are left out)."""
    g = _graph(m)
    dist, _ = _solve(g, _weights(m, weight, _blocked_set(m, blocked)), m.node_index(source), None, "default")
    return {g.names[i]: d for i, d in enumerate(dist) if not math.isinf(d)}


def route_cost(m: TopoMap, edges: Iterable[RouteEdge]) -> float:
    """The cost of driving ``edges`` in their directions; ``math.inf`` if a direction is closed."""
    total = 0.0
    for re_ in edges:
        w = m.edge(re_.id).weight(re_.reversed)
        if w is None:
            return math.inf
        total += w
    return total
