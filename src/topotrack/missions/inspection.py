"""Inspection: drive a given tour of nodes (dense points); an obstructed stretch is detoured to the
tour's next node, then the tour goes on."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..errors import MapError
from ..planning.routes import Route, RouteEdge, route_cost
from .legs import Robot
from .options import MissionOptions, MissionResult, Progress
from .runner import run_missions

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..robot import RobotProfile

__all__ = ["run_inspection", "tour_route"]


def tour_route(m: TopoMap, nodes: Sequence[str]) -> Route:
    """The route through ``nodes`` in order, each consecutive pair joined by an edge of the map."""
    if len(nodes) < 2:
        raise MapError(f"map {m.name!r}: a tour needs at least two nodes [got {list(nodes)}]")
    edges = []
    for a, b in zip(nodes, nodes[1:]):
        m.node(a), m.node(b)
        e = next((e for e in m.edges if (e.start, e.end) == (a, b) and e.forward_weight is not None), None)
        rev = False
        if e is None:
            e = next((e for e in m.edges if (e.end, e.start) == (a, b) and e.backward_weight is not None), None)
            rev = True
        if e is None:
            raise MapError(f"map {m.name!r}: the tour goes {a}→{b} but no edge joins them in that direction")
        edges.append(RouteEdge(e.id, rev))
    return Route(m.name, tuple(nodes), tuple(edges), route_cost(m, edges))


def run_inspection(
    m: TopoMap,
    tour: Sequence[str] | Route,
    *,
    seeds: Sequence[int] = (0,),
    obstacles: dict[str, list[float]] | None = None,
    options: MissionOptions | None = None,
    profile: RobotProfile | None = None,
    progress: Progress | None = None,
) -> list[MissionResult]:
    """Drive the tour (node list, each pair joined by an edge, or a planned :class:`Route`, e.g. through
    via nodes) on dense points; an obstructed edge is detoured to the tour's next node.

    ``progress(leg, fraction)`` is called while each leg is simulated."""
    options = options or MissionOptions()
    route = tour if isinstance(tour, Route) else tour_route(m, tour)
    tour = route.nodes
    results = [MissionResult(seed=s) for s in seeds]
    n0 = m.node(tour[0])

    def goal_of(r: Robot) -> tuple[str, Route | None]:
        # re-plan to the node where the obstructed stretch of the tour ends, then follow the rest of the tour
        rest = r.targets[0]
        nodes = list(rest.nodes)
        i = nodes.index(r.node) if r.node in nodes else 0
        nxt = nodes[min(i + 1, len(nodes) - 1)]
        tail = Route(m.name, tuple(nodes[i + 1 :]), tuple(rest.edges[i + 1 :]), 0.0)
        return nxt, tail if len(tail.nodes) > 1 else None

    robots = [Robot(s, tour[0], (n0.x, n0.y, 0.0), [route], [], results[k]) for k, s in enumerate(seeds)]
    return run_missions(m, robots, options, profile, obstacles or {}, goal_of, progress)
