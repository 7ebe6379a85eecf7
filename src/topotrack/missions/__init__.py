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
"""

from .inspection import run_inspection, tour_route
from .legs import parse_obstacles
from .options import MISSION_SIM, MissionOptions, MissionResult, Progress
from .transport import run_transport

__all__ = ["MissionOptions", "MissionResult", "MISSION_SIM", "Progress", "run_transport", "run_inspection",
           "parse_obstacles", "tour_route"]
