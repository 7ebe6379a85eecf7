"""Transport: plan START → GOAL (the route memory first) and drive it, escalating failures."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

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
) -> list[MissionResult]:
    """Plan START→GOAL (route memory first, if given), drive it, escalate failures; one result per seed.

    ``progress(leg, fraction)`` is called while each leg is simulated (see
    :func:`~topotrack.simulation.simulate`)."""
    from ..planning.memory import plan as plan_with_memory

    options = options or MissionOptions()
    route = plan_with_memory(m, start, goal, tie_break=options.tie_break, memory=memory)
    results = [MissionResult(seed=s) for s in seeds]
    if start == goal:
        for r in results:
            r.reached, r.outcome, r.route = True, "done", [start]
        return results
    n0 = m.node(start)
    robots = [Robot(s, start, (n0.x, n0.y, 0.0), [route], [], results[k]) for k, s in enumerate(seeds)]
    return run_missions(m, robots, options, profile, obstacles or {}, lambda r: (goal, None), progress)
