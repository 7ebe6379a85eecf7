"""Transport: plan START → GOAL (the route memory first) and drive it, escalating failures."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..planning.memory import plan as plan_with_memory
from ..planning.routes import plan_route
from .legs import Robot
from .options import MissionOptions, MissionResult, Progress
from .runner import run_missions

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..planning.memory import RouteMemory
    from ..robot import RobotProfile

__all__ = ["run_transport"]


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
    avoid: Sequence[str] = (),
) -> list[MissionResult]:
    """Plan START→GOAL (route memory first, if given), drive it, escalate failures; one result per seed.

    ``avoid``: edges closed from the start (as ``plan --avoid``): the route and every re-plan go
    around them, and the route memory is not asked. ``progress(leg, fraction)`` is called while
    each leg is simulated (see :func:`~topotrack.simulation.simulate`)."""

    options = options or MissionOptions()
    avoid = list(dict.fromkeys(avoid))
    if avoid:
        route = plan_route(m, start, goal, blocked=avoid, tie_break=options.tie_break)
    else:
        route = plan_with_memory(m, start, goal, tie_break=options.tie_break, memory=memory)
    results = [MissionResult(seed=s) for s in seeds]
    if start == goal:
        for r in results:
            r.reached, r.outcome, r.route = True, "done", [start]
        return results
    n0 = m.node(start)
    robots = [Robot(s, start, (n0.x, n0.y, 0.0), [route], list(avoid), results[k]) for k, s in enumerate(seeds)]
    return run_missions(m, robots, options, profile, obstacles or {}, lambda r: (goal, None), progress)
