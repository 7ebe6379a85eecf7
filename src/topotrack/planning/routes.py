"""Route planning on a topological map: Dijkstra over the directed edge weights.

Thesis section 3.3 and annex F.1. An edge used start→end costs its forward weight, used
end→start its backward weight (a reversed edge is written ``-id`` in the thesis and walks its
control points last to first). Zero weights are legal (the office map is full of them).

Tie-break (routes of equal cost are common on these maps), two documented rules
(:mod:`topotrack.planning.dijkstra`):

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

Engines: one Dijkstra (:mod:`~topotrack.planning.dijkstra`), run interpreted or compiled by numba
(the same source). ``engine="auto"`` compiles when numba is loaded already (e.g. by the
simulator): loading numba costs about half a second, which the compiled engine's ~30 µs saved
per query on the office map repays only over thousands of queries, so a single ``topotrack plan``
stays interpreted. Maps over ``LARGE_MAP_NODES`` nodes are planned with scipy.sparse.csgraph
(default rule: least cost, then fewer edges through a 1e-9 per-edge bias).

>>> from topotrack.maps import load_map
>>> r = plan_route(load_map("piping"), "Q", "H")
>>> r.nodes, [str(e) for e in r.edges]
(('Q', 'O', 'M', 'N', 'F', 'H'), ['T20', 'T17', 'T14', 'T13', 'T8'])
>>> plan_route(load_map("piping"), "Q", "H", tie_break="thesis").nodes  # same cost, the thesis' pick
('Q', 'O', 'P', 'N', 'F', 'H')
"""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import NoRouteError
from . import dijkstra, large
from .graph import Graph, WeightFunction, blocked_set, cached_on, edge_weights, graph_of

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = [
    "RouteEdge",
    "Route",
    "plan_route",
    "route_cost",
    "shortest_costs",
    "start_heading",
    "TIE_BREAKS",
    "ENGINES",
    "WeightFunction",
]

TIE_BREAKS = tuple(dijkstra.RULES)
ENGINES = ("auto", "python", "compiled")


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


def _route_edges(m: TopoMap) -> list[RouteEdge]:
    """Every directed edge of the map by its code 2 × edge index + reversed (made once: a frozen
    dataclass costs a microsecond to build, and routes are made of many)."""
    return cached_on(
        m, "route_edges", lambda mm: [RouteEdge(eid, rev) for eid in mm.edges.ids for rev in (False, True)]
    )


def _rule(tie_break: str) -> int:
    try:
        return dijkstra.RULES[tie_break]
    except KeyError:
        raise ValueError(f"unknown tie_break {tie_break!r}; choose one of {', '.join(TIE_BREAKS)}") from None


def _compiled(engine: str) -> bool:
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    return engine == "compiled" or (engine == "auto" and "numba" in sys.modules)


def _weights(m: TopoMap, g: Graph, weight: WeightFunction | None, blocked: frozenset[str]) -> np.ndarray:
    """Per CSR entry, the query's weights: the map's own (built once) unless a weight function or
    blocked edges change them."""
    return g.weight if weight is None and not blocked else g.entry_weights(edge_weights(m, weight, blocked))


@functools.cache
def _compiled_twin() -> Any:
    from . import _compiled  # imports numba: only when the compiled engine is asked for

    return _compiled


def _query(g: Graph, weight: np.ndarray, compiled: bool, fn: str, *args):
    """``dijkstra.<fn>`` over the graph, compiled or interpreted (same source, same answers)."""
    if compiled:
        return getattr(_compiled_twin(), fn)(g.indptr, g.nbr, weight, g.code, *args)
    indptr, nbr, code = g.lists
    return getattr(dijkstra, fn)(indptr, nbr, weight.tolist(), code, *args)


def plan_route(
    m: TopoMap,
    start: str,
    goal: str,
    *,
    blocked: Iterable[str] = (),
    weight: WeightFunction | None = None,
    tie_break: str = "default",
    engine: str = "auto",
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
        engine: ``"auto"``, ``"python"`` or ``"compiled"`` (see the module docstring); every
            engine gives the same route.

    Returns:
        a :class:`Route`; ``start == goal`` gives a route of one node and no edge.

    Raises:
        UnknownNodeError: ``start`` or ``goal`` is not a node (the message suggests close names).
        UnknownEdgeError: a ``blocked`` id is not an edge.
        NoRouteError: the goal cannot be reached; names start, goal and the blocked edges.
    """
    rule = _rule(tie_break)
    compiled = _compiled(engine)
    s, t = m.node_index(start), m.node_index(goal)
    blocked_ids = blocked_set(m, blocked)
    if len(m.nodes) > large.LARGE_MAP_NODES and rule == dijkstra.DEFAULT:
        found = large.path_large(m, s, t, weight, blocked_ids)
        if found is None:
            raise NoRouteError(m.name, start, goal, blocked_ids)
        nodes, codes, cost = found
    else:
        g = graph_of(m)
        cost, path = _query(g, _weights(m, g, weight, blocked_ids), compiled, "route", s, t, rule, dijkstra.REL_TOL)
        if not path.shape[0]:
            raise NoRouteError(m.name, start, goal, blocked_ids)
        k = (path.shape[0] + 1) // 2
        p = path.tolist()
        nodes, codes = p[:k], p[k:]
    names, ids = m.nodes.names, m.edges.ids
    if len(names) > large.LARGE_MAP_NODES:  # a large map's route edges are made for the route only
        edges = tuple([RouteEdge(ids[c >> 1], bool(c & 1)) for c in codes])
    else:
        redges = _route_edges(m)
        edges = tuple([redges[c] for c in codes])
    return Route(m.name, tuple([names[i] for i in nodes]), edges, float(cost), blocked=tuple(sorted(blocked_ids)))


def shortest_costs(
    m: TopoMap,
    source: str,
    *,
    blocked: Iterable[str] = (),
    weight: WeightFunction | None = None,
    engine: str = "auto",
) -> dict[str, float]:
    """Least cost from ``source`` to every node it reaches (unreachable nodes are left out)."""
    compiled = _compiled(engine)
    g = graph_of(m)
    w = _weights(m, g, weight, blocked_set(m, blocked))
    dist = _query(g, w, compiled, "tree", m.node_index(source), dijkstra.DEFAULT, dijkstra.REL_TOL)
    return {g.names[i]: float(d) for i, d in enumerate(dist.tolist()) if not math.isinf(d)}


def route_cost(m: TopoMap, edges: Iterable[RouteEdge]) -> float:
    """The cost of driving ``edges`` in their directions; ``math.inf`` if a direction is closed."""
    total = 0.0
    for re_ in edges:
        w = m.edge(re_.id).weight(re_.reversed)
        if w is None:
            return math.inf
        total += w
    return total


def start_heading(m: TopoMap, route: Route) -> float:
    """The track's heading [rad] where ``route`` leaves its first node: a robot starts on the line,
    facing along it."""
    from ..maps.track import track_network  # the painted track's splines: only when a heading is asked

    e0 = route.edges[0]
    return track_network(m)[e0.id].heading_at(0.0, reversed=e0.reversed)
