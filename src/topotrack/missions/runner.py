"""The mission loop: drive each robot's next leg, then let the AuRA escalation decide what follows.

Robots in the same situation (same node, same blocked edges, same route ahead) are driven as one
batch; after each leg every robot's event goes through :func:`~topotrack.execution.escalation.escalate`
and the action is carried out here: go on to the next leg, finish, back off and re-plan around the
blocked edges (skipping the route memory), or end the mission with the reported outcome.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..errors import NoRouteError
from ..execution.escalation import EscalationState, Event, escalate, event_of
from ..planning.routes import Route, plan_route, start_heading
from .legs import Robot, account, back_off, drive
from .options import MissionOptions, MissionResult, Progress

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..maps.track import TrackPath
    from ..planning.trajectory import TrajectoryPlan
    from ..robot import RobotProfile
    from ..simulation.result import SimResult

__all__ = ["run_missions", "after_leg", "GoalOf"]

#: Where a re-plan after an obstruction must lead for a robot, and what is left to drive after it
#: (the rest of a tour; None: nothing): a pure function of the robot's state.
GoalOf = Callable[[Robot], tuple[str, Route | None]]


def run_missions(
    m: TopoMap,
    robots: list[Robot],
    options: MissionOptions,
    profile: RobotProfile | None,
    obstacles: dict[str, list[float]],
    goal_of: GoalOf,
    progress: Progress | None = None,
) -> list[MissionResult]:
    """Run every robot's mission to its end; ``goal_of(robot)``: where a re-plan must lead, and the route
    left after it."""
    first = True
    while True:
        active = [r for r in robots if not r.done]
        if not active:
            break
        groups: dict[tuple, list[Robot]] = {}
        for r in active:
            key = (r.node, tuple(r.blocked), tuple(str(e) for e in r.targets[0].edges))
            groups.setdefault(key, []).append(r)
        for group in groups.values():
            route = group[0].targets[0]
            heading = None
            if first and route.edges:
                heading = start_heading(m, route)
                for r in group:
                    r.pose = (r.pose[0], r.pose[1], heading)
            res, path, obs, plan = drive(m, group, route, options, profile, obstacles, heading, progress)
            for k, r in enumerate(group):
                after_leg(m, r, (res, k, plan), route, path, obs, options, profile, goal_of)
        first = False
    return [r.result for r in robots]


def after_leg(
    m: TopoMap,
    r: Robot,
    leg: tuple[SimResult, int, TrajectoryPlan],
    route: Route,
    path: TrackPath,
    obs: list[tuple[float, str]],
    options: MissionOptions,
    profile: RobotProfile | None,
    goal_of: GoalOf,
) -> None:
    """Robot ``r`` is robot ``k`` of the leg's batch ``res``, which drove ``plan``."""
    res, k, plan = leg
    account(r, res, k, "drive", route, plan)
    s_stop = float(res.stop_progress_m[k])
    event = event_of(str(res.outcome[k]), bool(res.completed[k]))
    passed = [j for j, ns in enumerate(path.node_s) if ns <= s_stop + 1e-9]
    last = len(route.nodes) - 1 if event is Event.ARRIVED else (passed[-1] if passed else 0)
    driven = list(route.nodes[: last + 1])
    r.result.route += driven if not r.result.route else driven[1:]
    r.result.edges += [{"id": e.id, "reversed": e.reversed} for e in route.edges[:last]]
    if event is Event.OBSTRUCTED:
        hit = next((eid for s, eid in obs if s >= s_stop - 0.2), None)
        r.result.events.append(
            {
                "event": "obstructed",
                "t_s": r.result.time_s,
                "x_m": r.pose[0],
                "y_m": r.pose[1],
                "edge": hit,
                "progress_m": s_stop,
            }
        )
        if hit and hit not in r.blocked:
            r.blocked.append(hit)
            r.result.blocked.append(hit)
    action = escalate(EscalationState(r.result.replans, options.max_replans, len(r.targets)), event)
    if action.kind in ("next_leg", "finish"):
        r.targets.pop(0)
        r.node = route.goal
        if action.kind == "finish":
            r.done, r.result.reached, r.result.outcome = True, True, "done"
    elif action.kind == "replan":
        _replan(m, r, path, s_stop, float(path.node_s[last]), route.nodes[last], options, profile, goal_of)
    else:
        r.done, r.result.outcome = True, action.outcome or "lost"
        if event is not Event.OBSTRUCTED:
            r.result.events.append(
                {
                    "event": event.value,
                    "t_s": r.result.time_s,
                    "x_m": r.pose[0],
                    "y_m": r.pose[1],
                    "progress_m": s_stop,
                    "near_node": route.nodes[last],
                }
            )


def _replan(
    m: TopoMap,
    r: Robot,
    path: TrackPath,
    s_stop: float,
    node_s: float,
    node: str,
    options: MissionOptions,
    profile: RobotProfile | None,
    goal_of: GoalOf,
) -> None:
    """Back off to the last node passed, then re-plan from it around every blocked edge."""
    back = back_off([r], path, s_stop, node_s, options, profile)
    if back is not None:
        account(r, back, 0, "back-off", None)
    r.node = node
    r.result.replans += 1
    goal, rest = goal_of(r)
    if rest is not None:
        r.targets.insert(1, rest)  # as before the plan: the escalation counts the targets left
    try:
        new = plan_route(m, r.node, goal, blocked=r.blocked, tie_break=options.tie_break)
    except NoRouteError:
        action = escalate(EscalationState(r.result.replans, options.max_replans, len(r.targets)), Event.NO_ROUTE)
        r.done, r.result.outcome = True, action.outcome or "no_route"
        r.result.events.append(
            {"event": "no_route", "t_s": r.result.time_s, "from": r.node, "to": goal, "blocked": list(r.blocked)}
        )
        return
    r.targets[0] = new
    r.result.events.append({"event": "replanned", "t_s": r.result.time_s, "from": r.node, "route": list(new.nodes)})
