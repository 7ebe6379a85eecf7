"""Driving a fleet robot's granted stretch: the stretch's track and trajectory (kept: a fleet drives the
same stretches many times), its World, and the robot's route planning with or without ν.

A stretch starts at rest at a node and ends at rest at a node (the mission planner's legs, cut
where the traffic control stops the robot). Its plan starts at the heading the robot arrived with
(the track's heading at the end of the edge it came by), so the plan depends only on the stretch's
edges and that edge, not on the few millimetres by which a robot stops beside the node.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import FleetError, NoRouteError
from ..kinematics import wrap_angle
from ..maps.track import TrackPath, track_network
from ..missions.legs import leg_plan
from ..planning.routes import Route, RouteEdge, plan_route, start_heading
from ..planning.trajectory import TrajectoryParams, plan_trajectory
from ..planning.waypoints import Waypoints
from ..simulation.engine import World

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..missions.options import MissionOptions
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile
    from ..simulation.params import FaultModel, SimConfig

__all__ = ["StretchPlan", "Driver"]


@dataclass(frozen=True)
class StretchPlan:
    """A stretch's track, its trajectory, each node's arc length along the track [m] and each edge's length [m]."""

    path: TrackPath
    plan: TrajectoryPlan | None
    node_s: tuple[float, ...]
    edge_lengths_m: tuple[float, ...]


class Driver:
    """Plans routes and stretches on ``m`` and starts the Worlds that drive them.

    ``nu``: routes use the map's two-way weights (the thesis' preferred directions, ν = 0.5 against
    them, eq. 3.1–3.3) or, off, the plain length of each edge both ways."""

    def __init__(self, m: TopoMap, options: MissionOptions, profile: RobotProfile, config: SimConfig, nu: bool) -> None:
        self.m, self.options, self.profile, self.config = m, options, profile, config
        self._net = track_network(m)
        self._weight = None if nu else (lambda e, rev: self._net[e.id].length_m)
        self._plans: dict[tuple, StretchPlan] = {}
        self._routes: dict[tuple, tuple[list[RouteEdge], list[str]] | None] = {}

    def route(self, start: str, goal: str, blocked: Sequence[str] = ()) -> tuple[list[RouteEdge], list[str]] | None:
        """The edges from ``start`` to ``goal`` and the node at the end of each (``None``: no route)."""
        key = (start, goal, tuple(sorted(blocked)))
        if key not in self._routes:
            try:
                r = plan_route(self.m, start, goal, blocked=blocked, weight=self._weight)
                self._routes[key] = (list(r.edges), list(r.nodes[1:]))
            except NoRouteError:
                self._routes[key] = None
        found = self._routes[key]
        return None if found is None else (list(found[0]), list(found[1]))

    def cost(self, start: str, goal: str) -> float:
        """The route cost from ``start`` to ``goal`` as the robots plan it (``inf`` if none)."""
        found = self.route(start, goal)
        return float("inf") if found is None else self.edges_cost(found[0])

    def edges_cost(self, edges: Sequence[RouteEdge]) -> float:
        """The cost of driving ``edges`` as the robots plan (the map's weights, or lengths without ν)."""
        return sum(self._edge_cost(e) for e in edges)

    def _edge_cost(self, e: RouteEdge) -> float:
        if self._weight is not None:
            return self._net[e.id].length_m
        return float(self.m.edge(e.id).weight(e.reversed) or 0.0)

    def stretch(self, start: str, edges: Sequence[RouteEdge], arrival: RouteEdge | None) -> StretchPlan:
        """The plan of driving ``edges`` from ``start``, having arrived by ``arrival`` (``None``: placed
        on the line facing along the first edge)."""
        key = (start, tuple(edges), arrival)
        if key not in self._plans:
            nodes = [start]
            for e in edges:
                nodes.append(self.m.edge(e.id).other(nodes[-1]))
            route = Route(self.m.name, tuple(nodes), tuple(edges), 0.0)
            heading = start_heading(self.m, route) if arrival is None else self.arrival_heading(arrival)
            path, plan = leg_plan(self.m, route, self.options, self.profile, heading, turn_first=True)
            lengths = tuple(self._net[e.id].length_m for e in edges)
            self._plans[key] = StretchPlan(path, plan, tuple(float(v) for v in path.node_s), lengths)
        return self._plans[key]

    def partial(self, start: str, edge: RouteEdge, s_from_m: float, pose: tuple[float, float, float]) -> StretchPlan:
        """The rest of ``edge`` (driven from node ``start``) from ``s_from_m`` [m] along it, for a robot
        standing there at ``pose``: the track to the edge's end node (its junction lines kept) and a
        plan that turns on the spot to face along the line if it does not, then follows it there
        (a robot that a bump switch stopped on the edge goes on, or, the edge driven the other way
        from where it stands, backs off)."""
        key = ("edge", start, edge)
        if key not in self._plans:
            full = TrackPath.along(self.m, start, [edge])
            self._plans[key] = StretchPlan(
                full,
                None,
                tuple(float(v) for v in full.node_s),  # type: ignore[arg-type]
                (self._net[edge.id].length_m,),
            )
        full = self._plans[key].path
        s0 = float(np.clip(s_from_m, 0.0, max(full.length_m - 0.01, 0.0)))
        k = int(np.searchsorted(full.s, s0, side="right"))
        xy = np.vstack([full.point_at(s0), full.xy[k:]])
        chords, first = full.junctions
        junctions = (chords[first[1] : first[2]], np.array([0, 0, first[2] - first[1]], dtype=np.int64))
        rest = float(np.hypot(*np.diff(xy, axis=0).T).sum())
        path = TrackPath(
            xy,
            np.array([0.0, rest]),
            ("on the edge", full.nodes[-1]),
            ((edge.id, edge.reversed, 0.0, rest),),
            junctions,
        )
        n = max(2, int(math.ceil(rest / self.options.spacing_m)) + 1)
        pts = np.array([path.point_at(v) for v in np.linspace(0.0, rest, n)])
        off = abs(wrap_angle(path.heading_at(0.0) - pose[2]))
        w = Waypoints(
            pts,
            ("dense",) * (n - 1) + ("node",),
            (None,) * (n - 1) + (full.nodes[-1],),
            (edge.id,) * n,
            (math.degrees(off) > self.options.max_turn_deg,) + (False,) * (n - 1),
            (0.0,) * n,
        )
        plan = plan_trajectory(
            w,
            start_heading=pose[2],
            profile=self.profile,
            params=TrajectoryParams(rotation_speed_m_s=self.options.rotation_speed_m_s),
        )
        return StretchPlan(path, plan, (0.0, rest), (rest,))

    def edge_length(self, edge_id: str) -> float:
        """The length of ``edge_id``'s painted track [m]."""
        return self._net[edge_id].length_m

    def arrival_heading(self, arrival: RouteEdge) -> float:
        """The track's heading [rad] where ``arrival`` (driven in its direction) reaches its end node."""
        tr = self._net[arrival.id]
        return tr.heading_at(tr.length_m, reversed=arrival.reversed)

    def world(self, sp: StretchPlan, seed: int, pose: tuple[float, float, float], faults: str | FaultModel) -> World:
        """A World of one robot driving ``sp`` from ``pose``."""
        o = self.options
        return World(
            sp.plan,
            sp.path,
            seeds=[seed],
            k_r=o.k_r,
            weights=o.weights,
            faults=faults,
            config=self.config,
            profile=self.profile,
            start_pose=pose,
        )


def check_homes(m: TopoMap, homes: Sequence[str], robots: int) -> list[str]:
    """``homes`` checked: one node of ``m`` per robot, no node twice."""
    if len(homes) != robots:
        raise FleetError(f"--homes names {len(homes)} nodes for {robots} robots: give one home per robot")
    for h in homes:
        if not m.has_node(h):
            raise FleetError(f"home {h!r} is not a node of map {m.name!r}")
    if len(set(homes)) < len(homes):
        raise FleetError(f"two robots cannot share a home [got {', '.join(homes)}]")
    return list(homes)


def spread_homes(m: TopoMap, robots: int) -> list[str]:
    """Homes for ``robots`` robots spread over ``m``: dead ends first, then the nodes with fewest lines
    (a robot parked on a junction blocks every line through it), each next one the farthest (straight
    line) from those taken; the hub last.

    >>> from topotrack.maps import load_map
    >>> spread_homes(load_map("factory"), 3)
    ['A', 'H', 'E']
    """
    names = list(m.nodes.names)
    if robots > len(names):
        raise FleetError(f"{robots} robots do not fit on map {m.name!r}: it has {len(names)} nodes to park at")
    degree = {n: len(m.edges_at(n)) for n in names}
    xy = {n.name: (n.x, n.y) for n in m.nodes}
    chosen: list[str] = []
    while len(chosen) < robots:
        left = [n for n in names if n not in chosen]
        low = min(degree[n] for n in left)
        pool = [n for n in left if degree[n] == low]
        if not chosen:
            pick = pool[0]
        else:
            pick = max(pool, key=lambda n: min((xy[n][0] - xy[c][0]) ** 2 + (xy[n][1] - xy[c][1]) ** 2 for c in chosen))
        chosen.append(pick)
    return chosen
