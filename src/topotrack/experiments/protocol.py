"""The protocol shared by the experiments: what is run (seeds, the two simulation modes), the
thesis' rules (left the track above 1 cm), and the helpers every experiment uses to build a
run and a finding.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

from ..maps.io import load_map
from ..maps.model import TopoMap
from ..maps.track import TrackPath
from ..planning.routes import plan_route, start_heading
from ..planning.trajectory import TrajectoryPlan, plan_trajectory
from ..planning.waypoints import route_waypoints
from ..simulation.params import FAULTS, FaultModel, SimConfig
from .verdicts import ON_LINE_M, Verdict

__all__ = ["LEFT_TRACK_M", "FACTORY_TOUR", "ReproduceConfig", "idealised_config", "realistic_config", "MODES_TEXT",
           "trace", "track_xy", "start_heading", "test_track", "finding", "config_dict", "sensor_lead_text"]


def sensor_lead_text() -> str:
    """The built-in robot's sensor lead ahead of the axle, as prose quotes it ("3 cm")."""
    from ..robot import load_profile

    return f"{load_profile('asuro').require('line_sensors').forward_m * 100:g} cm"


#: The thesis' rule: a maximum error above this means the robot left the track [m].
LEFT_TRACK_M = ON_LINE_M


#: The thesis' factory tour (Fig. 4.12d), which is also annex G's rose A→F→E→D→A.
FACTORY_TOUR = tuple("B C M J K L M G H I M D E F M A B".split())


@dataclass(frozen=True)
class ReproduceConfig:
    """What to run.

    Attributes:
        seeds: the seed of every trial (one simulated robot each).
        quick: coarser sweeps and fewer cases (the test suite's run).
        noise_hold_s: how long a fault's noise value is held [s] (the thesis does not say).
    """

    seeds: tuple[int, ...] = tuple(range(1, 21))
    quick: bool = False
    noise_hold_s: float = FAULTS["light"].noise_hold_s

    def __post_init__(self) -> None:
        if not self.seeds:
            raise ValueError("reproduce needs at least one seed")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct [got {list(self.seeds)}]")
        if not (math.isfinite(self.noise_hold_s) and self.noise_hold_s > 0):
            raise ValueError(f"the fault noise hold time must be a positive number of seconds [got {self.noise_hold_s!r}]")
        FaultModel(noise_hold_s=self.noise_hold_s)  # its own bounds, before anything runs

    def fault(self, name: str):
        return replace(FAULTS[name], noise_hold_s=self.noise_hold_s)


def idealised_config(record_every_s: float | None = None) -> SimConfig:
    """The thesis' Simulink setup: kinematic, time schedule, true offset at the axle, never stops."""
    return SimConfig(mode="kinematic", schedule="time", offset_source="cdrt-axle", record_every_s=record_every_s,
                     stop_on_alert=False, lost_after_s=1e6, stall_after_s=None)


def realistic_config(record_every_s: float | None = None) -> SimConfig:
    """Our robot: dynamic motors, odometry schedule, line sensors; stops and alerts when lost."""
    return SimConfig(mode="dynamic", schedule="odometry", offset_source="sensors", record_every_s=record_every_s,
                     reanchor_at_marks=True)


MODES_TEXT = {
    "idealised": "idealised (thesis): kinematic robot, plan by time, follow-line fed the true offset at the axle",
    "realistic": "realistic (ours): PMDC motors + PI speed loop + dead band, plan by odometry re-anchored at "
                 "node marks, follow-line fed by the two line sensors, stop and alert when the line is lost for 2 s",
}


def trace(res, i: int = 0, every: int = 1) -> dict[str, list[float]]:
    c = res.columns(i)
    return {"x": c["x_m"][::every].tolist(), "y": c["y_m"][::every].tolist()}


def track_xy(path: TrackPath, step: int = 5) -> dict[str, list[float]]:
    return {"x": path.xy[::step, 0].tolist(), "y": path.xy[::step, 1].tolist()}




def test_track(name: str) -> tuple[TopoMap, TrackPath, TrajectoryPlan]:
    """A built-in test track driven end to end on its control points (one arc each)."""
    m = load_map(name)
    route = plan_route(m, m.nodes[0].name, m.nodes[-1].name)
    path = TrackPath.from_route(m, route)
    plan = plan_trajectory(route_waypoints(m, route, precision="high", corners="none"),
                           start_heading=start_heading(m, route))
    return m, path, plan


def finding(thesis: str, measured: str, v: Verdict, why: str = "") -> dict[str, str]:
    """A row of the report: the claim, the measurement, and the verdict with the rule that decided it."""
    assert v.agree in ("yes", "partly", "no", "n/a")
    return {"thesis": thesis, "measured": measured, "agree": v.agree, "rule": v.rule, "rule_summary": v.summary,
            "why": why}


def config_dict(cfg: ReproduceConfig) -> dict[str, Any]:
    d = asdict(cfg)
    d["seeds"] = list(cfg.seeds)
    return d
