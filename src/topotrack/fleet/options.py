"""A fleet run's options and its result (the ``topotrack fleet --json`` object)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import FleetError
from ..missions.options import MissionOptions
from ..simulation.params import FAULTS, MODES
from .traffic import POLICIES

__all__ = ["FleetOptions", "FleetResult", "RobotRecord", "JOBS_PER_ROBOT_HOUR", "ROBOT_STATES"]

#: what a robot is doing in a window (``FleetResult.states``): standing with nothing to do (parked,
#: or between stretches), driving, waiting for a node, standing out a delay, out of service, stopped
#: on an edge by a bump switch against another robot
ROBOT_STATES = ("idle", "driving", "waiting", "delayed", "failed", "bumped")

#: jobs released per robot and hour when no rate is given: more than a robot on the built-in maps
#: carries (a job there takes one to two minutes), so the fleet is never idle for want of work and
#: its throughput is what the traffic lets through
JOBS_PER_ROBOT_HOUR = 60.0


@dataclass(frozen=True)
class FleetOptions:
    """How a fleet runs.

    Attributes:
        robots: how many robots share the map (K).
        hours: the shift's length [h].
        seed: the run's seed (jobs drawn, each robot's random stream, delays).
        traffic: the traffic policy (``none``, ``node-locks``, ``reservations``; see :mod:`.traffic`).
        nu: routes planned with the map's two-way weights (the preferred directions) or, off, with
            each edge's length both ways.
        mode, faults: the simulation mode and every robot's fault level.
        faulty_robot: one robot (0…K-1) given the severe fault, or ``None``.
        delays_per_h: random stops per robot and hour: at its next stop at a node the robot stands
            for ``delay_s`` (uniform between the two bounds [s]) before it goes on.
        homes: each robot's home node (``None``: spread, :func:`~.driving.spread_homes`).
        window_s: the traffic control's period [s]: the World is advanced this far, then every
            robot's progress frees what it left behind and waiting robots ask again.
        max_wait_s: ``reservations``: a robot that has waited this long for one node re-plans around it.
        bump_wait_s: a robot whose bump switch closed against another robot waits this long [s] for the
            line to clear before it backs off to the node behind and re-plans (:mod:`.bodies`).
        driving: how each robot plans and drives its stretches (the mission options).
    """

    robots: int = 4
    hours: float = 1.0
    seed: int = 0
    traffic: str = "reservations"
    nu: bool = True
    mode: str = "kinematic"
    faults: str = "light"
    faulty_robot: int | None = None
    delays_per_h: float = 0.0
    delay_s: tuple[float, float] = (5.0, 30.0)
    homes: tuple[str, ...] | None = None
    window_s: float = 0.25
    max_wait_s: float = 60.0
    bump_wait_s: float = 20.0
    driving: MissionOptions = field(default_factory=MissionOptions)

    def __post_init__(self) -> None:
        problems = []
        if isinstance(self.robots, bool) or not isinstance(self.robots, int) or not 1 <= self.robots <= 64:
            problems.append(f"robots must be a whole number from 1 to 64 [got {self.robots!r}]")
        if not (isinstance(self.hours, (int, float)) and math.isfinite(self.hours) and 0 < self.hours <= 24 * 7):
            problems.append(f"hours must be a length of shift in (0, 168] h [got {self.hours!r}]")
        if self.traffic not in POLICIES:
            problems.append(f"traffic must be one of {', '.join(POLICIES)} [got {self.traffic!r}]")
        if self.mode not in MODES:
            problems.append(f"mode must be one of {', '.join(MODES)} [got {self.mode!r}]")
        if self.faults not in FAULTS:
            problems.append(f"faults must be one of {', '.join(FAULTS)} [got {self.faults!r}]")
        if self.faulty_robot is not None and not (
            isinstance(self.faulty_robot, int) and 0 <= self.faulty_robot < self.robots
        ):
            problems.append(f"faulty robot must be a robot 0…{self.robots - 1} [got {self.faulty_robot!r}]")
        if not (math.isfinite(self.delays_per_h) and self.delays_per_h >= 0):
            problems.append(f"delays must be a rate ≥ 0 per robot and hour [got {self.delays_per_h!r}]")
        lo, hi = self.delay_s
        if not (0 <= lo <= hi and math.isfinite(hi)):
            problems.append(f"delay_s must be two times 0 ≤ lo ≤ hi [s] [got {self.delay_s!r}]")
        if not (0.001 <= self.window_s <= 5.0):
            problems.append(f"window_s must be in [0.001, 5] s [got {self.window_s!r}]")
        if not (self.bump_wait_s >= 0):
            problems.append(f"bump_wait_s must be a time ≥ 0 [s] [got {self.bump_wait_s!r}]")
        if not (self.max_wait_s > 0):
            problems.append(f"max_wait_s must be a positive time [s] [got {self.max_wait_s!r}]")
        if problems:
            raise FleetError("fleet options: " + "; ".join(problems))

    def faults_of(self, robot: int) -> str:
        return "severe" if robot == self.faulty_robot else self.faults


@dataclass
class RobotRecord:
    """One robot's shift."""

    robot: int
    home: str
    jobs_done: int = 0
    distance_m: float = 0.0
    wait_s: float = 0.0
    delays: int = 0
    replans: int = 0
    bumps: int = 0
    outcome: str = "ok"

    def to_dict(self) -> dict[str, Any]:
        return {
            "robot": self.robot,
            "home": self.home,
            "jobs_done": self.jobs_done,
            "distance_m": round(self.distance_m, 4),
            "wait_s": round(self.wait_s, 3),
            "delays": self.delays,
            "replans": self.replans,
            "bumps": self.bumps,
            "outcome": self.outcome,
        }


@dataclass
class FleetResult:
    """A fleet run; :meth:`to_dict` is the ``topotrack fleet --json`` object."""

    map: str
    options: FleetOptions
    jobs_released: int
    jobs_done: int
    collisions: list = field(default_factory=list)  # fleet.contacts.Contact
    deadlocks_detected: int = 0
    deadlocks_resolved: int = 0
    deadlocks_unresolved: int = 0
    deadlocks_open_at_end: int = 0
    waits: list = field(default_factory=list)  # (robot, at node, for node, start [s], duration [s]) per wait
    per_robot: list[RobotRecord] = field(default_factory=list)
    tracks: list = field(default_factory=list)  # per robot (n, 4): t [s], x, y [m], θ [rad]
    holds: list = field(default_factory=list)  # (t [s], {node: robot}) whenever the reservations change
    events: list = field(default_factory=list)  # (t [s], level, text): collisions, cycles of waits, bumps
    states: np.ndarray | None = None  # (windows, robots) int8: ROBOT_STATES index, window k from k·window_s
    wall_s: float = 0.0
    kernel_s: float = 0.0
    traffic_s: float = 0.0
    setup_s: float = 0.0
    contacts_s: float = 0.0
    jobs_undeliverable: int = 0

    def replay(self, every_s: float = 0.5) -> dict[str, Any]:
        """Every robot's pose and state every ``every_s`` [s]: ``{"t": [...], "robots": [{"x", "y",
        "state"}, ...], "states": ROBOT_STATES}`` (a page's or a log's replay of the shift)."""
        end = self.options.hours * 3600.0
        t = np.arange(0.0, end + every_s / 2, every_s)
        k = np.minimum((t / self.options.window_s).astype(int), len(self.states) - 1)
        robots = [
            {
                "x": np.interp(t, tr[:, 0], tr[:, 1]).round(4).tolist(),
                "y": np.interp(t, tr[:, 0], tr[:, 2]).round(4).tolist(),
                "state": self.states[k, i].astype(int).tolist(),
            }
            for i, tr in enumerate(self.tracks)
        ]
        return {"t": t.round(3).tolist(), "robots": robots, "states": list(ROBOT_STATES)}

    def to_dict(self) -> dict[str, Any]:
        o = self.options
        w = np.array([d for *_, d in self.waits], dtype=float)
        return {
            "map": self.map,
            "robots": o.robots,
            "hours": o.hours,
            "traffic": o.traffic,
            "nu": "on" if o.nu else "off",
            "seed": o.seed,
            "mode": o.mode,
            "faults": o.faults,
            "faulty_robot": o.faulty_robot,
            "delays_per_h": o.delays_per_h,
            "jobs_released": self.jobs_released,
            "jobs_done": self.jobs_done,
            "jobs_per_hour": round(self.jobs_done / o.hours, 4),
            "jobs_undeliverable": self.jobs_undeliverable,
            "collisions": len(self.collisions),
            "deadlocks_detected": self.deadlocks_detected,
            "deadlocks_resolved": self.deadlocks_resolved,
            "deadlocks_unresolved": self.deadlocks_unresolved,
            "deadlocks_open_at_end": self.deadlocks_open_at_end,
            "waits": len(w),
            "wait_s_mean": round(float(w.mean()), 3) if len(w) else 0.0,
            "wait_s_p95": round(float(np.percentile(w, 95)), 3) if len(w) else 0.0,
            "wait_s_max": round(float(w.max()), 3) if len(w) else 0.0,
            "distance_m": round(sum(r.distance_m for r in self.per_robot), 4),
            "per_robot": [r.to_dict() for r in self.per_robot],
            "collision_events": [c.to_dict() for c in self.collisions[:100]],
            "wall_s": round(self.wall_s, 3),
            "kernel_s": round(self.kernel_s, 3),
            "setup_s": round(self.setup_s, 3),
            "contacts_s": round(self.contacts_s, 3),
            "traffic_share": round(self.traffic_s / self.wall_s, 4) if self.wall_s > 0 else 0.0,
        }
