"""Driving one leg of a mission for a group of robots: plan the leg's trajectory, simulate it, account.

A leg is one batched simulation of the robots that are in the same situation (same route from
the same node with the same blocked edges); robots whose missions diverge are driven in
separate groups.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import MapError
from ..execution.weights import OPEN_LOOP
from ..kinematics import wrap_angle
from ..maps.track import TrackPath
from ..planning.routes import Route
from ..planning.trajectory import TrajectoryParams, TrajectoryPlan, plan_trajectory
from ..planning.waypoints import route_waypoints
from ..simulation.engine import simulate
from .options import MissionOptions, MissionResult, Progress

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..robot import RobotProfile
    from ..simulation.result import SimResult

__all__ = ["Robot", "parse_obstacles", "leg_plan", "leg_seed", "obstacles_on", "drive", "back_off", "account"]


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


@dataclass
class Robot:
    """One robot's mission while it runs."""

    seed: int
    node: str
    pose: tuple[float, float, float]
    targets: list[Route]  # what is left to drive: the planned route(s), consumed in order
    blocked: list[str]
    result: MissionResult
    done: bool = False
    leg: int = 0


def leg_seed(seed: int, leg: int) -> int:
    """The random stream's seed of a mission's leg ``leg`` (0 first) for the mission's ``seed``: 64 bits
    (a 32-bit word, as ``generate_state(1)`` gives, makes about 116 pairs of equal runs among 10⁶ seeds).

    >>> leg_seed(14375, 0) != leg_seed(53572, 0)
    True
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"a seed is a whole number from 0 to 2**64 - 1 [got {seed!r}]")
    return int(np.random.SeedSequence([int(seed), leg]).generate_state(1, dtype=np.uint64)[0])


def obstacles_on(path: TrackPath, obstacles: dict[str, list[float]]) -> list[tuple[float, str]]:
    """The obstacles (``parse_obstacles``) on ``path``: (arc length along it [m], edge), sorted."""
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


def leg_plan(
    m: TopoMap,
    route: Route,
    options: MissionOptions,
    profile: RobotProfile | None,
    heading: float,
    turn_first: bool = False,
) -> tuple[TrackPath, TrajectoryPlan]:
    """The track of ``route`` and the trajectory a leg plans on it, starting at ``heading`` [rad].

    ``turn_first``: with rotations at corners (``corners="rotate"``), a start ``heading`` more than
    ``max_turn_deg`` off the line is a corner too: the robot turns in place to face along the line
    before it drives (a robot that stopped at a node facing the line it came by). Without it the
    one-arc planner meets a heading off the line with arcs that swing either side of it.
    """
    path = TrackPath.from_route(m, route)
    w = route_waypoints(
        m,
        route,
        precision=options.precision,
        corners=options.corners,
        tau_m=options.tau_m,
        spacing_m=options.spacing_m,
        max_turn_deg=options.max_turn_deg,
        profile=profile,
    )
    if turn_first and options.corners == "rotate" and len(w) > 1:
        off = abs(wrap_angle(path.heading_at(0.0) - heading))
        if math.degrees(off) > options.max_turn_deg:
            w = replace(w, rotate=(True, *w.rotate[1:]))
    plan = plan_trajectory(
        w,
        start_heading=heading,
        profile=profile,
        params=TrajectoryParams(rotation_speed_m_s=options.rotation_speed_m_s),
    )
    return path, plan


def drive(
    m: TopoMap,
    robots: list[Robot],
    route: Route,
    options: MissionOptions,
    profile: RobotProfile | None,
    obstacles: dict[str, list[float]],
    first_heading: float | None,
    progress: Progress | None = None,
) -> tuple[SimResult, TrackPath, list[tuple[float, str]], TrajectoryPlan]:
    """Drive ``route`` with every robot of the group; returns the batch's result, the leg's path, its
    obstacles (arc length along the path, edge) and the plan driven."""
    heading = robots[0].pose[2] if first_heading is None else first_heading
    path, plan = leg_plan(m, route, options, profile, heading)
    obs = obstacles_on(path, obstacles)
    res = simulate(
        plan,
        path,
        seeds=[leg_seed(r.seed, r.leg) for r in robots],
        k_r=options.k_r,
        weights=options.weights,
        faults=options.faults,
        config=options.sim_config(),
        profile=profile,
        start_pose=[r.pose for r in robots],
        obstacles_s=[s for s, _ in obs],
        progress=None if progress is None else (lambda f: progress(f"{route.nodes[0]} → {route.nodes[-1]}", f)),
    )
    return res, path, obs, plan


def back_off(
    robots: list[Robot],
    path: TrackPath,
    stop_s: float,
    node_s: float,
    options: MissionOptions,
    profile: RobotProfile | None,
) -> SimResult | None:
    """Drive backwards along the stretch from ``stop_s`` to the node at ``node_s`` [m along ``path``],
    by the plan alone (the plan sequencer's new configuration, annex A.4)."""
    if stop_s - node_s < 0.01:
        return None
    n = max(2, int(math.ceil((stop_s - node_s) / options.spacing_m)) + 1)
    s = np.linspace(stop_s, node_s, n)
    pts = np.array([path.point_at(v) for v in s])
    back = TrackPath(pts, np.array([0.0, float(np.hypot(*np.diff(pts, axis=0).T).sum())]), ("stop", "node"), ())
    heading = robots[0].pose[2]
    seeds, poses = [leg_seed(r.seed, r.leg) for r in robots], [r.pose for r in robots]
    if options.back_off == "turn":
        # turn round on the spot and follow the line back to the node: a reverse drive is blind (the
        # sensors lead the axle) and under the severe fault's bias drifts off the line within metres.
        # (The sensors see floor on the way round: the kernel does not count that as lost.)
        params = TrajectoryParams(rotation_speed_m_s=options.rotation_speed_m_s)
        plan = plan_trajectory(pts, start_heading=heading, profile=profile, params=params)
        return simulate(
            plan,
            back,
            seeds=seeds,
            k_r=options.k_r,
            weights=options.weights,
            faults=options.faults,
            config=options.sim_config(),
            profile=profile,
            start_pose=poses,
        )
    plan = _flip(plan_trajectory(pts, start_heading=heading + math.pi, profile=profile))
    cfg = options.sim_config().with_controller(lost_after_s=1e9)
    return simulate(
        plan, back, seeds=seeds, weights=OPEN_LOOP, faults=options.faults, config=cfg, profile=profile, start_pose=poses
    )


def account(
    r: Robot, res: SimResult, k: int, kind: str, route: Route | None, plan: TrajectoryPlan | None = None
) -> None:
    """Add robot ``k`` of a leg's batch result to robot ``r``'s mission (``plan``: what the leg drove)."""
    mr = r.result
    mr.time_s += float(res.time_s[k])
    mr.distance_m += float(res.distance_m[k])
    if kind == "drive":
        mr.turn_errors_rad += [float(v) for v in res.turn_error_rad[k]]
        mr.max_error_m = max(mr.max_error_m, float(res.max_error_m[k]))
        mr.sum_sq_m2 += float(res.sum_sq_error_m2[k])
        mr.n_samples += int(res.n_samples[k])
    mr.legs.append(
        {
            "kind": kind,
            "route": list(route.nodes) if route else [],
            "time_s": float(res.time_s[k]),
            "outcome": str(res.outcome[k]),
            "columns": res.columns(k) if res.series.shape[1] else {"t_s": np.zeros(0)},
            "plan": plan,
        }
    )
    r.pose = tuple(float(v) for v in res.final_pose[k])  # type: ignore[assignment]
    r.leg += 1
