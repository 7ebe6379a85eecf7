"""The motor-schema controller's parameters (thesis 3.5, 4.6, Table 4.6).

Behaviours, each giving wheel speeds (V_L, V_R):

- follow-goal: the planned speeds of the current segment (deliberative);
- follow-line: V_R = V_M + K_R·ΔS·V_M·2/w, V_L = V_M − K_R·ΔS·V_M·2/w (eq. 3.15–3.16), with V_M
  each wheel's planned speed (as the thesis' reactive-speed block does, annex F.3), ΔS the
  line's offset from the robot (left positive) and w the width in the law (the line width,
  0.02 m, per the text; the printed code divides by 0.2), clamped to the maximum speed;
- avoid-obstacle: stop; alert: signal the user.

The controller outputs the weighted sum of follow-goal and follow-line with the weights of the
current state — path free, path obstructed (a bump switch closed), robot lost (the line out of
sight of both sensors for longer than a set time); in the last two the thesis stops (weights 0,
avoid and alert 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "StateWeights",
    "SchemaWeights",
    "TABLE_4_6",
    "OPEN_LOOP",
    "REACTIVE_ONLY",
    "MIN_WEIGHT",
    "free_weights_problem",
]

#: the smallest non-zero free-path weight accepted (the thesis' weights are shares in steps of 0.1;
#: a share like 1e-320, a subnormal, is a typing slip, not a design)
MIN_WEIGHT = 1e-3


def free_weights_problem(w: object) -> str | None:
    """Why ``w`` is not a free-path pair [P_goal, P_line] (each 0 or in [MIN_WEIGHT, 1], not both 0),
    or None. The one rule for the command line, the campaign files and the web API.

    >>> free_weights_problem([0.8, 0.2]) is None, free_weights_problem([1e-320, 0])
    (True, 'P_goal and P_line must each be 0 or from 0.001 to 1, and not both 0')
    """
    bad = "P_goal and P_line must each be 0 or from 0.001 to 1, and not both 0"
    if not isinstance(w, (list, tuple)) or len(w) != 2:
        return "expected two numbers [P_goal, P_line]"
    if any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in w):
        return "expected two numbers [P_goal, P_line]"
    if any(not (x == 0 or MIN_WEIGHT <= x <= 1) for x in w) or w[0] + w[1] == 0:
        return bad
    return None


@dataclass(frozen=True)
class StateWeights:
    """Weights of follow-goal and follow-line in one state."""

    goal: float
    line: float

    def __post_init__(self) -> None:
        for name in ("goal", "line"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"weight {name} must be a non-negative number [got {v!r}]")


@dataclass(frozen=True)
class SchemaWeights:
    """The weight table of the schema controller: one pair per state."""

    free: StateWeights = StateWeights(0.8, 0.2)
    obstructed: StateWeights = StateWeights(0.0, 0.0)
    lost: StateWeights = StateWeights(0.0, 0.0)

    @classmethod
    def free_path(cls, goal: float, line: float) -> SchemaWeights:
        """Table 4.6 with another (P_goal, P_line) pair on the free path."""
        return cls(free=StateWeights(goal, line))


#: Table 4.6, the thesis' final weights.
TABLE_4_6 = SchemaWeights()
#: Follow the plan whatever happens (open loop: the thesis' purely deliberative case).
OPEN_LOOP = SchemaWeights(StateWeights(1.0, 0.0), StateWeights(1.0, 0.0), StateWeights(1.0, 0.0))
#: Follow the line only (the K_R sweeps of section 4.6).
REACTIVE_ONLY = SchemaWeights.free_path(0.0, 1.0)
