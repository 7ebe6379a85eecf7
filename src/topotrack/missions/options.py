"""How a mission plans and drives, and what one robot's mission did."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..execution.schemas import TABLE_4_6, SchemaWeights
from ..simulation.params import FaultModel, SimConfig

__all__ = ["BACK_OFFS", "MissionOptions", "MissionResult", "MISSION_SIM", "Progress"]

#: A progress callback: (leg being driven, e.g. "B → K", fraction of it simulated 0…1).
Progress = Callable[[str, float], None]

#: How missions simulate, where it differs from :class:`SimConfig`'s defaults: follow-goal runs the
#: segment the odometry says (as the thesis' robot does), localised at node marks (thesis 3.2),
#: rotations in place ended on the line, the goal approached slowly from its mark, a lost line
#: searched for before the alert, recorded every 20 ms for drawings and animations; an alert ends
#: the leg (the escalation acts).
MISSION_SIM = SimConfig(schedule="odometry", record_every_s=0.02, reanchor_at_marks=True, close_rotations=True,
                        approach_speed_m_s=0.1, recovery=True, stop_on_alert=True)


#: How a robot returns to the last node after an obstruction (``MissionOptions.back_off``).
BACK_OFFS = ("turn", "reverse")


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
        if self.back_off not in BACK_OFFS:
            raise ValueError(f"MissionOptions.back_off must be one of {', '.join(BACK_OFFS)} [got {self.back_off!r}]")

    def sim_config(self) -> SimConfig:
        """The simulation configuration of a leg (``sim``, stopping on an alert)."""
        return self.sim if self.sim.stop_on_alert else replace(self.sim, stop_on_alert=True)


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

    @property
    def rms_error_m(self) -> float:
        """Eq. 4.1 over the whole mission."""
        n = max(self.n_samples, 2)
        return math.sqrt(self.sum_sq_m2 / (n * (n - 1)))

    def to_dict(self) -> dict[str, Any]:
        return {
            "reached": self.reached, "outcome": self.outcome, "route": list(self.route), "replans": self.replans,
            "blocked": list(self.blocked), "time_s": self.time_s, "distance_m": self.distance_m,
            "max_error_m": self.max_error_m, "rms_error_m": self.rms_error_m,
            "turn_errors_deg": [round(math.degrees(v), 3) for v in self.turn_errors_rad],
            "max_turn_error_deg": round(max((abs(math.degrees(v)) for v in self.turn_errors_rad), default=0.0), 3),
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
