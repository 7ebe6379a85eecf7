"""AuRA's escalation (annex A.4) as a table: every event in every kind of state, and the action."""

import pytest

from topotrack.execution.escalation import Action, EscalationState, Event, escalate, event_of

MID = EscalationState(replans=0, max_replans=5, legs_left=2)  # re-plans left, another leg after this one
LAST = EscalationState(replans=2, max_replans=5, legs_left=1)  # the last leg
SPENT = EscalationState(replans=5, max_replans=5, legs_left=1)  # no re-plan left
# a fleet's robot stopped by another: just stopped, waited its time out, and out of re-plans too
BUMPED = EscalationState(replans=0, max_replans=5, legs_left=1, waited_s=0.0, max_wait_s=20.0)
WAITED = EscalationState(replans=0, max_replans=5, legs_left=1, waited_s=20.0, max_wait_s=20.0)
WAITED_SPENT = EscalationState(replans=5, max_replans=5, legs_left=1, waited_s=25.0, max_wait_s=20.0)

TABLE = [
    (MID, Event.ARRIVED, Action("next_leg", "plan sequencer")),
    (LAST, Event.ARRIVED, Action("finish", "mission planner", "done")),
    (SPENT, Event.ARRIVED, Action("finish", "mission planner", "done")),
    (MID, Event.OBSTRUCTED, Action("replan", "spatial reasoner")),
    (LAST, Event.OBSTRUCTED, Action("replan", "spatial reasoner")),
    (SPENT, Event.OBSTRUCTED, Action("report", "mission planner", "obstructed")),
    (MID, Event.NO_ROUTE, Action("report", "mission planner", "no_route")),
    (SPENT, Event.NO_ROUTE, Action("report", "mission planner", "no_route")),
    (BUMPED, Event.ROBOT_AHEAD, Action("wait", "plan sequencer")),
    (WAITED, Event.ROBOT_AHEAD, Action("replan", "spatial reasoner")),
    (WAITED_SPENT, Event.ROBOT_AHEAD, Action("report", "mission planner", "obstructed")),
    (MID, Event.ROBOT_AHEAD, Action("replan", "spatial reasoner")),  # a mission's robot does not wait
]
TABLE += [
    (s, e, Action("report", "mission planner", "lost"))
    for s in (MID, LAST, SPENT)
    for e in (Event.LOST, Event.STALLED, Event.TIMEOUT, Event.OFF_GOAL)
]


@pytest.mark.parametrize(("state", "event", "action"), TABLE)
def test_escalation_table(state, event, action):
    assert escalate(state, event) == action


def test_the_table_covers_every_event():
    from topotrack.execution.escalation import TABLE as POLICY

    assert {e for _, e, _ in TABLE} == set(Event) == set(POLICY)


@pytest.mark.parametrize(
    ("outcome", "completed", "event"),
    [
        ("done", True, Event.ARRIVED),
        ("done", False, Event.OFF_GOAL),
        ("obstructed", False, Event.OBSTRUCTED),
        ("lost", False, Event.LOST),
        ("stalled", False, Event.STALLED),
        ("timeout", False, Event.TIMEOUT),
    ],
)
def test_a_simulated_leg_gives_its_event(outcome, completed, event):
    assert event_of(outcome, completed) is event
