"""AuRA's failure escalation (thesis annex A.4) as a pure policy: (state, event) → action.

Once the reactive part runs, the deliberative part is woken only when the reactive part fails,
"starting from the lowest layer, one layer at a time until the problem is solved":

1. the schema controller stops and signals (the obstructed and lost states' weights);
2. the plan sequencer tries a new configuration of behaviours from local knowledge — here, it
   backs the robot off along the track to the last node it passed;
3. if the route is blocked, the spatial reasoner re-plans around the blocked stretch;
4. if no route remains (or re-planning keeps failing), the mission planner reports to the user.

A line lost, a stall or a time-out cannot be mended by another route (the robot does not know
where it is), so the mission planner reports it at once.

>>> s = EscalationState(replans=0, max_replans=5, legs_left=1)
>>> escalate(s, Event.OBSTRUCTED)
Action(kind='replan', layer='spatial reasoner', outcome=None)
>>> escalate(s, Event.NO_ROUTE).outcome, escalate(s, Event.ARRIVED).kind
('no_route', 'finish')
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

__all__ = ["Event", "EscalationState", "Action", "escalate", "event_of"]


class Event(str, Enum):  # noqa: UP042 -- not StrEnum: str(Event.X) is part of logged and tested text
    """What a driven leg ended with."""

    ARRIVED = "arrived"  # at the leg's goal, on the line
    OBSTRUCTED = "obstructed"  # a bump switch closed
    LOST = "lost"  # the line out of sight of both sensors too long
    STALLED = "stalled"  # commanded to move, not moving
    TIMEOUT = "timeout"  # out of time
    OFF_GOAL = "off_goal"  # the plan ran out away from the goal
    NO_ROUTE = "no_route"  # the spatial reasoner found no route around the blocked edges


@dataclass(frozen=True)
class EscalationState:
    """What the policy knows of a mission: re-plans used and allowed, legs left (this one included)."""

    replans: int
    max_replans: int
    legs_left: int


@dataclass(frozen=True)
class Action:
    """What to do next: ``kind`` is ``"next_leg"``, ``"finish"`` (the mission is done),
    ``"replan"`` (back off to the last node, then re-plan around the blocked edges) or ``"report"``
    (the mission ends with ``outcome``); ``layer`` is the AuRA layer that acts."""

    kind: str
    layer: str
    outcome: str | None = None


_MISSION_PLANNER = "mission planner"
_FAILED = {Event.LOST: "lost", Event.STALLED: "lost", Event.TIMEOUT: "lost", Event.OFF_GOAL: "lost",
           Event.NO_ROUTE: "no_route"}


def escalate(state: EscalationState, event: Event) -> Action:
    """The escalation's answer to ``event`` in ``state`` (see the module docstring)."""
    if event is Event.ARRIVED:
        if state.legs_left > 1:
            return Action("next_leg", "plan sequencer")
        return Action("finish", _MISSION_PLANNER, "done")
    if event is Event.OBSTRUCTED:
        if state.replans >= state.max_replans:
            return Action("report", _MISSION_PLANNER, "obstructed")
        return Action("replan", "spatial reasoner")
    return Action("report", _MISSION_PLANNER, _FAILED[event])


def event_of(outcome: str, completed: bool) -> Event:
    """The event of a simulated leg from its outcome (``SimResult.outcome``) and whether it ended at
    the goal (``SimResult.completed``)."""
    if outcome == "done":
        return Event.ARRIVED if completed else Event.OFF_GOAL
    return Event(outcome)
