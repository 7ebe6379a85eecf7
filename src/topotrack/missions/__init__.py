"""Missions: transport (plan START → GOAL and drive) and inspection (drive a given tour), with the
AuRA failure escalation of the thesis' annex A.4 (:mod:`topotrack.execution.escalation`).

- The reactive layer stops and signals (the robot's weights in the obstructed and lost states).
- Obstructed: the edge is marked blocked; the robot backs off along the track to the last node
  it passed (driving backwards along the stretch, plan only); the spatial reasoner re-plans from
  there around every blocked edge (skipping the route memory for that trip) and the robot goes
  on. No route left: the mission ends ``no_route``, naming the blocked edges.
- Lost (line out of sight for longer than ``lost_after_s``), stalled or timed out: the mission
  ends ``lost`` with where it happened.

A batch of robots (one per seed) runs together: every leg is one batched simulation of the
robots that are in the same situation; only robots whose missions diverge are simulated in
separate groups.

The options load without the simulator; the mission functions load it on first use.
"""

import importlib

from .options import MISSION_SIM, MissionOptions, MissionResult, Progress

__all__ = [
    "MissionOptions",
    "MissionResult",
    "MISSION_SIM",
    "Progress",
    "run_transport",
    "run_inspection",
    "parse_obstacles",
    "tour_route",
]


_LAZY = {
    "run_transport": "transport",
    "run_inspection": "inspection",
    "tour_route": "inspection",
    "parse_obstacles": "legs",
}


def __getattr__(name: str):
    # the mission functions pull in the simulator (numba); the options alone do not
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
