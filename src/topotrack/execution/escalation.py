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

A robot of a fleet that bumps into another robot (``ROBOT_AHEAD``) is not blocked as by a box: the
other robot moves on. The plan sequencer first **waits**, up to ``max_wait_s``, for the line
ahead to clear, and only then hands over to the spatial reasoner to back off and re-plan.

The policy is one table (:data:`TABLE`): for each event, rows of (condition, action), the first
row whose condition holds answers.

>>> s = EscalationState(replans=0, max_replans=5, legs_left=1)
>>> escalate(s, Event.OBSTRUCTED)
Action(kind='replan', layer='spatial reasoner', outcome=None)
>>> escalate(s, Event.NO_ROUTE).outcome, escalate(s, Event.ARRIVED).kind
('no_route', 'finish')
>>> escalate(EscalationState(0, 5, 1, waited_s=3.0, max_wait_s=20.0), Event.ROBOT_AHEAD).kind
'wait'
>>> escalate(EscalationState(0, 5, 1, waited_s=20.0, max_wait_s=20.0), Event.ROBOT_AHEAD).kind
'replan'
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

__all__ = ["Event", "EscalationState", "Action", "TABLE", "escalate", "event_of"]


class Event(str, Enum):  # noqa: UP042 -- not StrEnum: str(Event.X) is part of logged and tested text
    """What a driven leg ended with."""

    ARRIVED = "arrived"  # at the leg's goal, on the line
    OBSTRUCTED = "obstructed"  # a bump switch closed
    ROBOT_AHEAD = "robot_ahead"  # a bump switch closed against another robot of the fleet
    LOST = "lost"  # the line out of sight of both sensors too long
    STALLED = "stalled"  # commanded to move, not moving
    TIMEOUT = "timeout"  # out of time
    OFF_GOAL = "off_goal"  # the plan ran out away from the goal
    NO_ROUTE = "no_route"  # the spatial reasoner found no route around the blocked edges


@dataclass(frozen=True)
class EscalationState:
    """What the policy knows of a mission: re-plans used and allowed, legs left (this one included),
    and for a robot stopped by another robot how long it has waited and may wait [s]."""

    replans: int
    max_replans: int
    legs_left: int
    waited_s: float = 0.0
    max_wait_s: float = 0.0


@dataclass(frozen=True)
class Action:
    """What to do next: ``kind`` is ``"next_leg"``, ``"finish"`` (the mission is done),
    ``"replan"`` (back off to the last node, then re-plan around the blocked edges), ``"wait"``
    (stand, the way ahead may clear) or ``"report"`` (the mission ends with ``outcome``); ``layer``
    is the AuRA layer that acts."""

    kind: str
    layer: str
    outcome: str | None = None


_MISSION_PLANNER = "mission planner"
_REPORT_LOST = Action("report", _MISSION_PLANNER, "lost")


def _always(s: EscalationState) -> bool:
    return True


#: event → rows of (condition on the state, action): the first row whose condition holds answers
TABLE: dict[Event, tuple[tuple[Callable[[EscalationState], bool], Action], ...]] = {
    Event.ARRIVED: (
        (lambda s: s.legs_left > 1, Action("next_leg", "plan sequencer")),
        (_always, Action("finish", _MISSION_PLANNER, "done")),
    ),
    Event.OBSTRUCTED: (
        (lambda s: s.replans < s.max_replans, Action("replan", "spatial reasoner")),
        (_always, Action("report", _MISSION_PLANNER, "obstructed")),
    ),
    Event.ROBOT_AHEAD: (
        (lambda s: s.waited_s < s.max_wait_s, Action("wait", "plan sequencer")),
        (lambda s: s.replans < s.max_replans, Action("replan", "spatial reasoner")),
        (_always, Action("report", _MISSION_PLANNER, "obstructed")),
    ),
    Event.LOST: ((_always, _REPORT_LOST),),
    Event.STALLED: ((_always, _REPORT_LOST),),
    Event.TIMEOUT: ((_always, _REPORT_LOST),),
    Event.OFF_GOAL: ((_always, _REPORT_LOST),),
    Event.NO_ROUTE: ((_always, Action("report", _MISSION_PLANNER, "no_route")),),
}


def escalate(state: EscalationState, event: Event) -> Action:
    """The escalation's answer to ``event`` in ``state``: the first row of :data:`TABLE` that holds."""
    return next(action for holds, action in TABLE[event] if holds(state))


def event_of(outcome: str, completed: bool) -> Event:
    """The event of a simulated leg from its outcome (``SimResult.outcome``) and whether it ended at
    the goal (``SimResult.completed``)."""
    if outcome == "done":
        return Event.ARRIVED if completed else Event.OFF_GOAL
    return Event(outcome)
