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
from ..missions import MISSION_SIM
from ..planning.routes import plan_route, start_heading
from ..planning.trajectory import TrajectoryPlan, plan_trajectory
from ..planning.waypoints import route_waypoints
from ..robot import load_profile
from ..simulation.params import FAULTS, ControllerConfig, FaultModel, SimConfig
from .verdicts import ON_LINE_M, Verdict

__all__ = [
    "LEFT_TRACK_M",
    "FACTORY_TOUR",
    "ReproduceConfig",
    "idealised_config",
    "realistic_config",
    "MODES_TEXT",
    "BEHAVIOURS",
    "behaviours",
    "both_modes_behaviours",
    "modes_behaviours",
    "missions_sim",
    "thesis_controller",
    "behaviours_text",
    "trace",
    "track_xy",
    "start_heading",
    "test_track",
    "finding",
    "config_dict",
    "sensor_lead_text",
]


def sensor_lead_text() -> str:
    """The built-in robot's sensor lead ahead of the axle, as prose quotes it ("3 cm")."""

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
            raise ValueError(
                f"the fault noise hold time must be a positive number of seconds [got {self.noise_hold_s!r}]"
            )
        FaultModel(noise_hold_s=self.noise_hold_s)  # its own bounds, before anything runs

    def fault(self, name: str):
        return replace(FAULTS[name], noise_hold_s=self.noise_hold_s)


def idealised_config(record_every_s: float | None = None) -> SimConfig:
    """The thesis' Simulink setup: kinematic, time schedule, true offset at the axle, never stops."""
    return SimConfig(
        mode="kinematic",
        schedule="time",
        offset_source="cdrt-axle",
        record_every_s=record_every_s,
        controller=ControllerConfig(stop_on_alert=False, lost_after_s=1e6, stall_after_s=None),
    )


def realistic_config(record_every_s: float | None = None) -> SimConfig:
    """Our robot: dynamic motors, odometry schedule, line sensors; stops and alerts when lost."""
    return SimConfig(
        mode="dynamic",
        schedule="odometry",
        offset_source="sensors",
        record_every_s=record_every_s,
        controller=ControllerConfig(reanchor_at_marks=True),
    )


#: Our behaviours beyond the thesis' controller, by the name ``results.json`` lists them under
#: ``experiments[NAME]["behaviours"]``: rotations in place ended on the line (``close_rotations``), the
#: goal-mark stop — the last centimetres slowed once the goal's mark is matched, so the run-down ends
#: on it (``approach``, ``ControllerConfig.approach_speed_m_s``) —, the lost-line search (``recovery``), and a
#: follow-line law other than eq. 3.15–3.16 (``line_law:NAME``). Node-mark localisation (thesis 3.2)
#: is the thesis' own and not listed.
BEHAVIOURS = {
    "close_rotations": "rotations ended on the line",
    "approach": "the goal-mark stop (slow approach)",
    "recovery": "the lost-line search",
    "line_law": "a follow-line law other than P",
}


def behaviours(sim: SimConfig) -> list[str]:
    """The behaviours of ours that ``sim`` switches on (:data:`BEHAVIOURS`); empty for the thesis' controller.

    >>> behaviours(thesis_controller(realistic_config()))
    []
    """
    on = [
        k
        for k, flag in (
            ("close_rotations", sim.controller.close_rotations),
            ("approach", bool(sim.controller.approach_speed_m_s)),
            ("recovery", sim.controller.recovery),
        )
        if flag
    ]
    return on + ([f"line_law:{sim.controller.line_law}"] if sim.controller.line_law != "p" else [])


def behaviours_text(sim: SimConfig) -> str:
    """The behaviours in words, for a mode's description: "none of ours" for the thesis' controller."""
    on = behaviours(sim)
    return (
        "the thesis' controller (open rotations, no goal-mark stop, no lost-line search, P line law)"
        if not on
        else "topotrack's missions: "
        + ", ".join(BEHAVIOURS[b.split(":")[0]] + (f" ({b.split(':')[1]})" if ":" in b else "") for b in on)
    )


def modes_behaviours(**modes: SimConfig) -> dict[str, list[str]]:
    """``results.json``'s ``behaviours`` of an experiment: mode name → :func:`behaviours` of its configuration."""
    return {name: behaviours(sim) for name, sim in modes.items()}


def missions_sim(record_every_s: float | None = None) -> SimConfig:
    """topotrack's missions' controller as the experiments run it: dynamic, recorded every
    ``record_every_s`` [s] (``None``: metrics only)."""

    return replace(MISSION_SIM, mode="dynamic", record_every_s=record_every_s)


def both_modes_behaviours() -> dict[str, list[str]]:
    """``behaviours`` of an experiment run in the two simulation modes only: none of ours in either."""
    return modes_behaviours(idealised=idealised_config(), realistic=realistic_config())


def thesis_controller(sim: SimConfig) -> SimConfig:
    """``sim`` with our behaviours switched off: the thesis' controller (open rotations by the encoders,
    no goal-mark stop, no lost-line search, eq. 3.15–3.16) — what every experiment reproducing a thesis
    result runs; node-mark localisation (thesis 3.2) stays as ``sim`` has it."""
    return sim.with_controller(close_rotations=False, approach_speed_m_s=None, recovery=False, line_law="p")


MODES_TEXT = {
    "idealised": "idealised (thesis): kinematic robot, plan by time, follow-line fed the true offset at the axle",
    "realistic": "realistic (ours): PMDC motors + PI speed loop + dead band, plan by odometry re-anchored at "
    "node marks, follow-line fed by the two line sensors, stop and alert when the line is lost for 2 s; "
    "the thesis' controller (open rotations, no goal-mark stop, no lost-line search, P line law)",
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
    plan = plan_trajectory(
        route_waypoints(m, route, precision="high", corners="none"), start_heading=start_heading(m, route)
    )
    return m, path, plan


def finding(thesis: str, measured: str, v: Verdict, why: str = "") -> dict[str, str]:
    """A row of the report: the claim, the measurement, and the verdict with the rule that decided it."""
    assert v.agree in ("yes", "partly", "no", "n/a")
    return {
        "thesis": thesis,
        "measured": measured,
        "agree": v.agree,
        "rule": v.rule,
        "rule_summary": v.summary,
        "why": why,
        "rules": list(v.kinds),
        "panels": list(v.panels),
    }


def config_dict(cfg: ReproduceConfig) -> dict[str, Any]:
    d = asdict(cfg)
    d["seeds"] = list(cfg.seeds)
    return d
