"""Missions: transport (plan START→GOAL and drive) and inspection (drive a given tour), with the
AuRA failure escalation of the thesis' annex A.4.

- The reactive layer stops and signals (the robot's weights in the obstructed and lost states).
- Obstructed: the edge is marked blocked; the robot backs off along the track to the last node
  it passed (driving backwards along the stretch, plan only); the spatial reasoner re-plans from
  there around every blocked edge (skipping the route memory for that trip) and the robot goes
  on. No route left: the mission ends ``no_route``, naming the blocked edges.
- Lost (line out of sight for longer than ``lost_after_s``), stalled or timed out: the mission
  ends ``lost`` with where it happened.

A batch of robots (one per seed) runs together: every leg is one batched simulation of the
robots that are in the same situation (same route from the same node with the same blocked
edges); only robots whose missions diverge are simulated in separate groups.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import MapError, NoRouteError
from ..execution.schemas import OPEN_LOOP, TABLE_4_6, SchemaWeights
from ..maps.track import TrackPath, track_network
from ..planning.routes import Route, RouteEdge, plan_route
from ..planning.trajectory import TrajectoryParams, TrajectoryPlan, plan_trajectory
from ..planning.waypoints import route_waypoints
from .engine import simulate
from .params import FaultModel, SimConfig

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..planning.memory import RouteMemory
    from ..robot import RobotProfile
    from .result import SimResult

#: A progress callback: (leg being driven, e.g. "B → K", fraction of it simulated 0…1).
Progress = Callable[[str, float], None]

__all__ = ["MissionOptions", "MissionResult", "run_transport", "run_inspection", "parse_obstacles", "tour_route"]

@dataclass(frozen=True)
class MissionOptions:
    """How the robot plans and drives (defaults: dense points, rotation in place at kinks over 5°, Table 4.6).

    The defaults are the best configuration measured (``examples/missions_on_track.py``): aid
    points cut a 90° corner by ~3 cm by construction, and sensors 3 cm ahead of the axle see the
    outgoing line early, so line following and the aid-point arc turn twice; rotating in place at
    the node, localised by its mark, keeps every thesis transport within 1 cm (dynamic mode,
    light faults: 800 of 800 runs, largest error 8.1 mm).

    Attributes:
        precision, corners, tau_m, spacing_m, max_turn_deg: waypoints (see
            :func:`~topotrack.planning.waypoints.route_waypoints`); 5° treats every kink of the
            painted track as a corner at high and dense precision.
        mode, schedule, offset_source, dt_s, lost_after_s, gain_width_m: simulation (see
            :class:`~topotrack.simulation.params.SimConfig`).
        faults, k_r, weights: fault model, follow-line gain, weight table.
        tie_break: route planner tie-break.
        max_replans: re-plans after obstructions before the mission gives up (``obstructed``).
        rotation_speed_m_s: wheel speed of rotations in place (eq. 3.11 at R = 0 gives 0.05 m/s,
            the motors' dead-band edge).
        reanchor_at_marks: localise at node marks (thesis section 3.2; see :class:`SimConfig`).
        record_every_s: recording period of the time series (for drawings and animations).
    """

    precision: str = "dense"
    corners: str = "rotate"
    tau_m: float | None = None
    spacing_m: float = 0.05
    max_turn_deg: float = 5.0
    mode: str = "kinematic"
    schedule: str = "odometry"
    offset_source: str = "sensors"
    dt_s: float = 0.001
    lost_after_s: float = 2.0
    gain_width_m: float | None = None
    faults: str | FaultModel = "none"
    k_r: float = 10.0
    weights: SchemaWeights = TABLE_4_6
    tie_break: str = "default"
    max_replans: int = 5
    record_every_s: float | None = 0.02
    rotation_speed_m_s: float = 0.05
    reanchor_at_marks: bool = True

    def sim_config(self) -> SimConfig:
        return SimConfig(dt_s=self.dt_s, mode=self.mode, schedule=self.schedule, offset_source=self.offset_source,
                         record_every_s=self.record_every_s, lost_after_s=self.lost_after_s,
                         gain_width_m=self.gain_width_m, stop_on_alert=True,
                         reanchor_at_marks=self.reanchor_at_marks)


@dataclass
class MissionResult:
    """One robot's mission. ``to_dict()`` is the ``topotrack run --json`` object."""

    seed: int
    reached: bool = False
    outcome: str = "lost"
    route: list[str] = field(default_factory=list)
    replans: int = 0
    blocked: list[str] = field(default_factory=list)
    time_s: float = 0.0
    distance_m: float = 0.0
    max_error_m: float = 0.0
    sum_sq_m2: float = 0.0
    n_samples: int = 0
    events: list[dict[str, Any]] = field(default_factory=list)
    legs: list[dict[str, Any]] = field(default_factory=list)

    @property
    def rms_error_m(self) -> float:
        """Eq. 4.1 over the whole mission."""
        n = max(self.n_samples, 2)
        return math.sqrt(self.sum_sq_m2 / (n * (n - 1)))

    def to_dict(self) -> dict[str, Any]:
        return {
            "reached": self.reached, "outcome": self.outcome, "route": list(self.route), "replans": self.replans,
            "blocked": list(self.blocked), "time_s": self.time_s, "distance_m": self.distance_m,
            "max_error_m": self.max_error_m, "rms_error_m": self.rms_error_m,
        }

    def trace(self) -> np.ndarray:
        """The recorded (t, x, y, θ) of every leg, concatenated, time running on, shape (n, 4)."""
        parts = []
        t0 = 0.0
        for leg in self.legs:
            c = leg["columns"]
            if len(c["t_s"]):
                parts.append(np.column_stack([c["t_s"] + t0, c["x_m"], c["y_m"], c["theta_rad"]]))
                t0 += float(leg["time_s"])
        return np.concatenate(parts) if parts else np.zeros((0, 4))


def parse_obstacles(m: TopoMap, specs: Sequence[str]) -> dict[str, list[float]]:
    """``["T5@0.5", ...]`` → ``{"T5": [0.5]}``: fraction of the edge from its start node (0…1).

    Raises ``MapError`` naming the spec when the edge is unknown or the fraction is not in [0, 1].
    """
    out: dict[str, list[float]] = {}
    for spec in specs:
        eid, sep, frac = spec.partition("@")
        try:
            f = float(frac) if sep else 0.5
        except ValueError:
            raise MapError(f"obstacle {spec!r}: the position after '@' must be a fraction 0…1 of the edge") from None
        if not 0.0 <= f <= 1.0 or not math.isfinite(f):
            raise MapError(f"obstacle {spec!r}: position {f:g} is not a fraction 0…1 of the edge")
        m.edge(eid)  # UnknownEdgeError with close names
        out.setdefault(eid, []).append(f)
    return out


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
    from ..planning.routes import route_cost

    return Route(m.name, tuple(nodes), tuple(edges), route_cost(m, edges))


def _obstacles_on(path: TrackPath, obstacles: dict[str, list[float]]) -> list[tuple[float, str]]:
    out = []
    for eid, rev, s0, s1 in path.stretches:
        for f in obstacles.get(eid, []):
            out.append((s0 + ((1.0 - f) if rev else f) * (s1 - s0), eid))
    return sorted(out)


def _flip(plan: TrajectoryPlan) -> TrajectoryPlan:
    """A plan for a robot facing the other way, driven backwards: same motion, wheels swapped and negated."""
    segs = tuple(replace(s, v_left=-s.v_right, v_right=-s.v_left) for s in plan.segments)
    x, y, th = plan.start_pose
    return TrajectoryPlan(segs, plan.waypoints, (x, y, th - math.pi), plan.wheel_base_m, plan.params)


@dataclass
class _Robot:
    seed: int
    node: str
    pose: tuple[float, float, float]
    targets: list[Route]  # what is left to drive: the planned route(s), consumed in order
    blocked: list[str]
    result: MissionResult
    done: bool = False
    leg: int = 0


def _leg_seed(seed: int, leg: int) -> int:
    return int(np.random.SeedSequence([seed, leg]).generate_state(1)[0])


def _drive(m: TopoMap, robots: list[_Robot], route: Route, options: MissionOptions, profile: RobotProfile | None,
           obstacles: dict[str, list[float]], first_heading: float | None, progress: Progress | None = None
           ) -> tuple[SimResult, TrackPath, list[tuple[float, str]]]:
    path = TrackPath.from_route(m, route)
    w = route_waypoints(m, route, precision=options.precision, corners=options.corners, tau_m=options.tau_m,
                        spacing_m=options.spacing_m, max_turn_deg=options.max_turn_deg, profile=profile)
    heading = robots[0].pose[2] if first_heading is None else first_heading
    plan = plan_trajectory(w, start_heading=heading, profile=profile,
                           params=TrajectoryParams(rotation_speed_m_s=options.rotation_speed_m_s))
    obs = _obstacles_on(path, obstacles)
    res = simulate(plan, path, seeds=[_leg_seed(r.seed, r.leg) for r in robots], k_r=options.k_r,
                   weights=options.weights, faults=options.faults, config=options.sim_config(), profile=profile,
                   start_pose=[r.pose for r in robots], obstacles_s=[s for s, _ in obs],
                   progress=None if progress is None else
                   (lambda f: progress(f"{route.nodes[0]} → {route.nodes[-1]}", f)))
    return res, path, obs


def _back_off(m: TopoMap, robots: list[_Robot], path: TrackPath, stop_s: float, node_s: float,
              options: MissionOptions, profile: RobotProfile | None) -> SimResult | None:
    """Drive backwards along the stretch from ``stop_s`` to the node at ``node_s``."""
    if stop_s - node_s < 0.01:
        return None
    n = max(2, int(math.ceil((stop_s - node_s) / options.spacing_m)) + 1)
    s = np.linspace(stop_s, node_s, n)
    pts = np.array([path.point_at(v) for v in s])
    back = TrackPath(pts, np.array([0.0, float(np.hypot(*np.diff(pts, axis=0).T).sum())]), ("stop", "node"),
                     ())
    heading = robots[0].pose[2]
    plan = _flip(plan_trajectory(pts, start_heading=heading + math.pi, profile=profile))
    cfg = replace(options.sim_config(), lost_after_s=1e9)
    return simulate(plan, back, seeds=[_leg_seed(r.seed, r.leg) for r in robots], weights=OPEN_LOOP,
                    faults=options.faults, config=cfg, profile=profile, start_pose=[r.pose for r in robots])


def _account(r: _Robot, res: SimResult, k: int, kind: str, route: Route | None) -> None:
    mr = r.result
    mr.time_s += float(res.time_s[k])
    mr.distance_m += float(res.distance_m[k])
    if kind == "drive":
        mr.max_error_m = max(mr.max_error_m, float(res.max_error_m[k]))
        mr.sum_sq_m2 += float(res.sum_sq_error_m2[k])
        mr.n_samples += int(res.n_samples[k])
    mr.legs.append({"kind": kind, "route": list(route.nodes) if route else [], "time_s": float(res.time_s[k]),
                    "outcome": str(res.outcome[k]), "columns": res.columns(k) if res.series.shape[1] else
                    {"t_s": np.zeros(0)}})
    r.pose = tuple(float(v) for v in res.final_pose[k])  # type: ignore[assignment]
    r.leg += 1


def _run(m: TopoMap, robots: list[_Robot], options: MissionOptions, profile: RobotProfile | None,
         obstacles: dict[str, list[float]], goal_of: Any, progress: Progress | None = None) -> list[MissionResult]:
    first = True
    while True:
        active = [r for r in robots if not r.done]
        if not active:
            break
        groups: dict[tuple, list[_Robot]] = {}
        for r in active:
            key = (r.node, tuple(r.blocked), tuple(str(e) for e in r.targets[0].edges))
            groups.setdefault(key, []).append(r)
        for group in groups.values():
            route = group[0].targets[0]
            heading = None
            if first and route.edges:
                e0 = route.edges[0]
                heading = track_network(m)[e0.id].heading_at(0.0, reversed=e0.reversed)  # starts on the line
                for r in group:
                    r.pose = (r.pose[0], r.pose[1], heading)
            res, path, obs = _drive(m, group, route, options, profile, obstacles, heading, progress)
            for k, r in enumerate(group):
                _account(r, res, k, "drive", route)
                out = str(res.outcome[k])
                s_stop = float(res.stop_progress_m[k])
                arrived = out == "done" and bool(res.completed[k])
                passed = [j for j, ns in enumerate(path.node_s) if ns <= s_stop + 1e-9]
                last = len(route.nodes) - 1 if arrived else (passed[-1] if passed else 0)
                driven = list(route.nodes[: last + 1])
                r.result.route += driven if not r.result.route else driven[1:]
                if arrived:
                    r.targets.pop(0)
                    r.node = route.goal
                    if not r.targets:
                        r.done, r.result.reached, r.result.outcome = True, True, "done"
                    continue
                if out == "obstructed":
                    hit = next((eid for s, eid in obs if s >= s_stop - 0.2), None)
                    where = {"t_s": r.result.time_s, "x_m": r.pose[0], "y_m": r.pose[1], "edge": hit,
                             "progress_m": s_stop}
                    r.result.events.append({"event": "obstructed", **where})
                    if hit and hit not in r.blocked:
                        r.blocked.append(hit)
                        r.result.blocked.append(hit)
                    if r.result.replans >= options.max_replans:
                        r.done, r.result.outcome = True, "obstructed"
                        continue
                    back = _back_off(m, [r], path, s_stop, float(path.node_s[last]), options, profile)
                    if back is not None:
                        _account(r, back, 0, "back-off", None)
                    r.node = route.nodes[last]
                    r.result.replans += 1
                    try:
                        new = plan_route(m, r.node, goal_of(r), blocked=r.blocked, tie_break=options.tie_break)
                    except NoRouteError:
                        r.done, r.result.outcome = True, "no_route"
                        r.result.events.append({"event": "no_route", "from": r.node, "to": goal_of(r),
                                                "blocked": list(r.blocked)})
                        continue
                    r.targets[0] = new
                    r.result.events.append({"event": "replanned", "from": r.node, "route": list(new.nodes)})
                    continue
                r.done, r.result.outcome = True, "lost"
                r.result.events.append({"event": out if out != "done" else "off_goal", "t_s": r.result.time_s,
                                        "x_m": r.pose[0], "y_m": r.pose[1], "progress_m": s_stop,
                                        "near_node": route.nodes[last]})
        first = False
    return [r.result for r in robots]


def run_transport(
    m: TopoMap,
    start: str,
    goal: str,
    *,
    seeds: Sequence[int] = (0,),
    obstacles: dict[str, list[float]] | None = None,
    options: MissionOptions | None = None,
    profile: RobotProfile | None = None,
    memory: RouteMemory | None = None,
    progress: Progress | None = None,
) -> list[MissionResult]:
    """Plan START→GOAL (route memory first, if given), drive it, escalate failures; one result per seed.

    ``progress(leg, fraction)`` is called while each leg is simulated (see :func:`simulate`)."""
    from ..planning.memory import plan as plan_with_memory

    options = options or MissionOptions()
    obstacles = obstacles or {}
    route = plan_with_memory(m, start, goal, tie_break=options.tie_break, memory=memory)
    results = [MissionResult(seed=s) for s in seeds]
    if start == goal:
        for r in results:
            r.reached, r.outcome, r.route = True, "done", [start]
        return results
    n0 = m.node(start)
    robots = [_Robot(s, start, (n0.x, n0.y, 0.0), [route], [], results[k]) for k, s in enumerate(seeds)]
    return _run(m, robots, options, profile, obstacles, lambda r: goal, progress)


def run_inspection(
    m: TopoMap,
    tour: Sequence[str],
    *,
    seeds: Sequence[int] = (0,),
    obstacles: dict[str, list[float]] | None = None,
    options: MissionOptions | None = None,
    profile: RobotProfile | None = None,
    progress: Progress | None = None,
) -> list[MissionResult]:
    """Drive the tour (node list) on dense points; an obstructed edge is detoured to the tour's next node.

    ``progress(leg, fraction)`` is called while each leg is simulated."""
    options = options or MissionOptions()
    obstacles = obstacles or {}
    route = tour_route(m, tour)
    results = [MissionResult(seed=s) for s in seeds]
    n0 = m.node(tour[0])

    def goal_of(r: _Robot) -> str:
        # re-plan to the node where the obstructed stretch of the tour ends, then follow the rest of the tour
        rest = r.targets[0]
        nodes = list(rest.nodes)
        i = nodes.index(r.node) if r.node in nodes else 0
        nxt = nodes[min(i + 1, len(nodes) - 1)]
        tail = Route(m.name, tuple(nodes[i + 1:]), tuple(rest.edges[i + 1:]), 0.0)
        if len(tail.nodes) > 1:
            r.targets.insert(1, tail)
        return nxt

    robots = [_Robot(s, tour[0], (n0.x, n0.y, 0.0), [route], [], results[k]) for k, s in enumerate(seeds)]
    return _run(m, robots, options, profile, obstacles, goal_of, progress)
