"""How a mission plans and drives, and what one robot's mission did."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..execution.weights import TABLE_4_6, SchemaWeights, free_weights_problem
from ..simulation.params import FAULTS, ControllerConfig, FaultModel, SimConfig

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

__all__ = [
    "BACK_OFFS",
    "K_R_MAX",
    "MissionOptions",
    "MissionResult",
    "MISSION_SIM",
    "Progress",
    "option_problem",
    "one_of",
    "number_in",
]

#: A progress callback: (leg being driven, e.g. "B → K", fraction of it simulated 0…1).
Progress = Callable[[str, float], None]

#: How missions simulate, where it differs from :class:`SimConfig`'s defaults: follow-goal runs the
#: segment the odometry says (as the thesis' robot does), localised at node marks (thesis 3.2),
#: rotations in place ended on the line, the goal approached slowly from its mark, a lost line
#: searched for before the alert, recorded every 20 ms for drawings and animations; an alert ends
#: the leg (the escalation acts).
MISSION_SIM = SimConfig(
    schedule="odometry",
    record_every_s=0.02,
    controller=ControllerConfig(
        reanchor_at_marks=True, close_rotations=True, approach_speed_m_s=0.1, recovery=True, stop_on_alert=True
    ),
)


#: How a robot returns to the last node after an obstruction (``MissionOptions.back_off``).
BACK_OFFS = ("turn", "reverse")

#: The largest follow-line gain K_R accepted (the thesis sweeps 1 to 20; K_R = 0 would switch the
#: follow-line correction of eq. 3.15-3.16 off, which the weights do by P_line = 0).
K_R_MAX = 100.0


def one_of(choices: tuple[str, ...]) -> Callable[[Any], str | None]:
    """A check: is the value one of ``choices``? (its problem, or None)"""

    def check(v: Any) -> str | None:
        return None if isinstance(v, str) and v in choices else f"expected one of {', '.join(choices)}"

    return check


def number_in(lo: float, hi: float, lo_open: bool = False) -> Callable[[Any], str | None]:
    """A check: is the value a finite number in [lo, hi] (``lo_open``: (lo, hi])? (its problem, or None)"""

    def check(v: Any) -> str | None:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or (isinstance(v, float) and not math.isfinite(v)):
            return "expected a finite number"
        if v < lo or v > hi or (lo_open and v == lo):  # an int is compared exactly: a 400-digit one is out of range
            return f"expected a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
        return None

    return check


@functools.cache  # built once: MissionOptions checks every field with it
def _rules() -> dict[str, Callable[[Any], str | None]]:
    from ..planning.waypoints import CORNER_MODES, PRECISIONS

    return {
        "k_r": number_in(0.0, K_R_MAX, lo_open=True),
        "faults": one_of(tuple(FAULTS)),
        "weights": free_weights_problem,
        "precision": one_of(PRECISIONS),
        "corners": one_of(CORNER_MODES),
        "tau_m": number_in(0.0, 10.0, lo_open=True),
        "spacing_m": number_in(0.001, 10.0),
        "max_turn_deg": number_in(0.0, 180.0, lo_open=True),
        "back_off": one_of(BACK_OFFS),
    }


def option_problem(name: str, value: Any) -> str | None:
    """Why ``value`` is not a value of the mission option ``name`` (``k_r``, ``faults`` by name,
    ``weights`` as [P_goal, P_line], ``precision``, ``corners``, ``tau_m`` [m], ``spacing_m`` [m],
    ``max_turn_deg``, ``back_off``), or None: the one rule set of the command line, the web API, the
    campaign files and :class:`MissionOptions` itself; each door adds only its own name for the option.

    >>> option_problem("k_r", 0), option_problem("k_r", 10), option_problem("faults", "medium")
    ('expected a number in (0, 100]', None, 'expected one of none, light, severe')
    """
    return _rules()[name](value)


@dataclass(frozen=True)
class MissionOptions:
    """How the robot plans and drives (defaults: dense points, rotation in place at kinks over 5°, Table 4.6).

    The defaults are the best configuration measured (``examples/missions_on_track.py``): aid
    points cut a 90° corner by ~3 cm by construction, and sensors 3 cm ahead of the axle see the
    outgoing line early, so line following and the aid-point arc turn twice; rotating in place at
    the node, localised by its mark, keeps every thesis transport within 1 cm (dynamic mode,
    light faults: 800 of 800 runs, largest error 8.1 mm).

    Attributes:
        precision, corners, tau_m, spacing_m, max_turn_deg: waypoints (see
            :func:`~topotrack.planning.waypoints.route_waypoints`); 5° treats every kink of the
            painted track as a corner at high and dense precision.
        sim: how each leg is simulated (:class:`~topotrack.simulation.params.SimConfig`; default
            :data:`MISSION_SIM`). Missions always stop a leg on an alert, and back-offs ignore the
            line (they drive by the plan).
        faults, k_r, weights: fault model, follow-line gain, weight table.
        tie_break: route planner tie-break.
        max_replans: re-plans after obstructions before the mission gives up (``obstructed``).
        rotation_speed_m_s: wheel speed of rotations in place (eq. 3.11 at R = 0 gives 0.05 m/s,
            the motors' dead-band edge).
    """

    precision: str = "dense"
    corners: str = "rotate"
    tau_m: float | None = None
    spacing_m: float = 0.05
    max_turn_deg: float = 5.0
    sim: SimConfig = MISSION_SIM
    faults: str | FaultModel = "none"
    k_r: float = 10.0
    weights: SchemaWeights = TABLE_4_6
    tie_break: str = "default"
    max_replans: int = 5
    rotation_speed_m_s: float = 0.05
    back_off: str = "turn"

    def __post_init__(self) -> None:
        given = {
            "k_r": self.k_r,
            "precision": self.precision,
            "corners": self.corners,
            "spacing_m": self.spacing_m,
            "max_turn_deg": self.max_turn_deg,
            "back_off": self.back_off,
            "weights": [self.weights.free.goal, self.weights.free.line],
        }
        if isinstance(self.faults, str):
            given["faults"] = self.faults
        if self.tau_m is not None:
            given["tau_m"] = self.tau_m
        problems = [f"{k}: {p} [got {v!r}]" for k, v in given.items() if (p := option_problem(k, v))]
        if problems:
            raise ValueError("MissionOptions: " + "; ".join(problems))

    def sim_config(self) -> SimConfig:
        """The simulation configuration of a leg (``sim``, stopping on an alert)."""
        return self.sim if self.sim.controller.stop_on_alert else self.sim.with_controller(stop_on_alert=True)


@dataclass
class MissionResult:
    """One robot's mission. ``to_dict()`` is the ``topotrack run --json`` object."""

    seed: int
    reached: bool = False
    outcome: str = "lost"
    route: list[str] = field(default_factory=list)
    replans: int = 0
    blocked: list[str] = field(default_factory=list)
    time_s: float = 0.0
    distance_m: float = 0.0
    max_error_m: float = 0.0
    sum_sq_m2: float = 0.0
    n_samples: int = 0
    events: list[dict[str, Any]] = field(default_factory=list)
    legs: list[dict[str, Any]] = field(default_factory=list)
    turn_errors_rad: list[float] = field(default_factory=list)
    #: the edges between consecutive nodes of ``route``, each ``{"id", "reversed"}`` (reversed: end → start)
    edges: list[dict[str, Any]] = field(default_factory=list)

    @property
    def eq41_error_m(self) -> float:
        """Eq. 4.1 over the whole mission, Δx = sqrt(Σe²/(n(n−1))) [m]: the thesis' "quadratic error", a
        standard error of the mean offset (it shrinks as the run grows), not a root mean square."""
        n = max(self.n_samples, 2)
        return math.sqrt(self.sum_sq_m2 / (n * (n - 1)))

    @property
    def rms_error_m(self) -> float:
        """The name ``eq41_error_m`` had first (kept for the JSON and tables that read it): eq. 4.1."""
        return self.eq41_error_m

    @property
    def lateral_rms_m(self) -> float:
        """The root mean square of the lateral error over every step, sqrt(Σe²/n) [m]."""
        return math.sqrt(self.sum_sq_m2 / max(self.n_samples, 1))

    def to_dict(self) -> dict[str, Any]:
        return {
            "reached": self.reached,
            "outcome": self.outcome,
            "route": list(self.route),
            "replans": self.replans,
            "blocked": list(self.blocked),
            "time_s": self.time_s,
            "distance_m": self.distance_m,
            "max_error_m": self.max_error_m,
            "rms_error_m": self.rms_error_m,
            "turn_errors_deg": [round(math.degrees(v), 3) for v in self.turn_errors_rad],
            "max_turn_error_deg": round(max((abs(math.degrees(v)) for v in self.turn_errors_rad), default=0.0), 3),
            "eq41_error_m": self.eq41_error_m,
            "lateral_rms_m": self.lateral_rms_m,  # added after: the order holds
            "edges": [dict(e) for e in self.edges],
        }

    def to_mcap(self, path: Any, m: Any, metadata: dict[str, Any] | None = None) -> Any:
        """Write this mission on map ``m`` as an MCAP file for Foxglove (``pip install 'topotrack[mcap]'``);
        see :mod:`topotrack.export.mcap` for its topics. Returns the path written."""
        from ..export import write_missions

        return write_missions(m, [self], mcap=path, metadata=metadata)[0]

    def trace(self) -> np.ndarray:
        """The recorded (t, x, y, θ) of every leg, concatenated, time running on, shape (n, 4)."""
        parts = []
        t0 = 0.0
        for leg in self.legs:
            c = leg["columns"]
            if len(c["t_s"]):
                parts.append(np.column_stack([c["t_s"] + t0, c["x_m"], c["y_m"], c["theta_rad"]]))
                t0 += float(leg["time_s"])
        return np.concatenate(parts) if parts else np.zeros((0, 4))
