"""A run as time-stamped frames: the neutral form the MCAP and rosbag2 writers share.

A mission (:class:`~topotrack.missions.MissionResult`) is a sequence of legs, each with its own
recorded columns starting at 0 s; here they are joined on one clock (the mission's simulated
time, from 0 s) with the plans published when each leg starts, the events and the edges
blocked on the way. Nothing here imports a writer's library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

import numpy as np

from ..maps.model import TopoMap
from ..maps.track import track_network
from ..simulation.params import STATES  # the recorded ``state`` column's values, by index

__all__ = [
    "STATES",
    "epoch_metadata",
    "state_name",
    "joined_columns",
    "PlanUpdate",
    "RunFrames",
    "MapScene",
    "frames_of_mission",
    "frames_of_simulation",
    "map_scene",
    "yaw_quaternion",
]


def epoch_metadata(start_ns: int) -> dict[str, str]:
    """The log time of simulated t = 0 as the files' metadata records it: ``start_time_ns`` [ns since 1970]
    and ``start_time`` (ISO 8601, UTC).

    >>> epoch_metadata(1_766_570_400_000_000_000)["start_time"]
    '2025-12-24T10:00:00+00:00'
    """
    return {"start_time_ns": str(int(start_ns)), "start_time": datetime.fromtimestamp(start_ns / 1e9, UTC).isoformat()}


#: The signals every run carries, beside the poses (recorded column names, SI units in the names).
SIGNALS = (
    "lateral_error_m",
    "v_left_m_s",
    "v_right_m_s",
    "v_cmd_left_m_s",
    "v_cmd_right_m_s",
    "reading_left",
    "reading_right",
    "delta_s_m",
    "duty_left",
    "duty_right",
    "progress_m",
)

#: Spacing of the painted track's points in a scene [m]: smooth at any zoom a viewer is used at.
SCENE_SPACING_M = 0.05

#: Event → log level (Foxglove's and ROS's names agree).
_LEVEL = {
    "obstructed": "WARNING",
    "blocked": "WARNING",
    "replanned": "INFO",
    "no_route": "ERROR",
    "lost": "ERROR",
    "stalled": "ERROR",
    "timeout": "ERROR",
    "done": "INFO",
}


@dataclass(frozen=True)
class PlanUpdate:
    """A plan published at ``t_s`` [s]: the route's nodes, its waypoints and the planned arcs (x, y) [m]."""

    t_s: float
    route: tuple[str, ...]
    waypoints: np.ndarray
    path: np.ndarray


@dataclass
class RunFrames:
    """One robot's run on one clock.

    Attributes:
        name: the robot's namespace ("" for a single robot, else ``robot_<seed>``).
        seed: its seed.
        t_s: sample times [s], increasing.
        columns: recorded column name → values at ``t_s`` (poses, estimate, signals, ``state``).
        plans: plan updates in time order.
        events: (t [s], level, text) in time order.
        blocked: (t [s], edge id) when an edge was found obstructed.
    """

    name: str
    seed: int
    t_s: np.ndarray
    columns: dict[str, np.ndarray]
    plans: list[PlanUpdate] = field(default_factory=list)
    events: list[tuple[float, str, str]] = field(default_factory=list)
    blocked: list[tuple[float, str]] = field(default_factory=list)

    @property
    def end_s(self) -> float:
        return float(self.t_s[-1]) if len(self.t_s) else 0.0


@dataclass(frozen=True)
class MapScene:
    """The map as drawable geometry: painted lines, nodes, and the preferred direction of each edge.

    ``edges``: (id, polyline (n, 2) [m], preferred direction: +1 start→end, -1 end→start, 0 none).
    """

    name: str
    nodes: tuple[tuple[str, float, float], ...]
    edges: tuple[tuple[str, np.ndarray, int], ...]


def yaw_quaternion(theta_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by θ about z."""
    return 0.0, 0.0, math.sin(theta_rad / 2.0), math.cos(theta_rad / 2.0)


def map_scene(m: TopoMap) -> MapScene:
    """The painted track of every edge, and which way it is cheaper (or the only way) to drive it."""
    tracks = track_network(m)
    edges = []
    for e in m.edges:
        f, b = e.forward_weight, e.backward_weight
        pref = 0 if f == b else (1 if b is None or (f is not None and f < b) else -1)
        edges.append((e.id, tracks[e.id].sample(SCENE_SPACING_M), pref))
    return MapScene(m.name, tuple((n.name, float(n.xy[0]), float(n.xy[1])) for n in m.nodes), tuple(edges))


def _event_text(ev: dict[str, Any]) -> str:
    kind = ev["event"]
    if kind == "obstructed":
        return f"obstructed on {ev.get('edge') or 'an unknown edge'} at {ev['progress_m']:.2f} m along the leg"
    if kind == "replanned":
        return "re-planned: " + " - ".join(ev["route"])
    if kind == "no_route":
        return f"no route from {ev['from']} to {ev['to']} avoiding {', '.join(ev['blocked']) or 'nothing'}"
    if kind == "done":
        return "reached the goal"
    return f"{kind} near {ev.get('near_node', '?')} at ({ev.get('x_m', 0.0):.3f}, {ev.get('y_m', 0.0):.3f}) m"


def joined_columns(legs: list[dict[str, Any]]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A mission's legs' recorded columns on one clock (the mission's time from 0 s): ``(t [s], columns)``,
    time strictly increasing."""
    parts: dict[str, list[np.ndarray]] = {}
    t0 = 0.0
    for leg in legs:
        c = leg["columns"]
        if len(c["t_s"]):
            for k, v in c.items():
                parts.setdefault(k, []).append(v + t0 if k == "t_s" else v)
        t0 += float(leg["time_s"])
    cols = {k: np.concatenate(v) for k, v in parts.items()}
    t = cols.pop("t_s", np.zeros(0))
    if len(t) > 1:  # a leg's first sample repeats the previous leg's last time: keep time strictly increasing
        keep = np.concatenate([[True], np.diff(t) > 0])
        t, cols = t[keep], {k: v[keep] for k, v in cols.items()}
    return t, cols


def state_name(code: int) -> str:
    """The recorded ``state`` column's value as a word (:data:`STATES`)."""
    return STATES[code] if 0 <= code < len(STATES) else "unknown"


def frames_of_mission(result: Any, name: str = "") -> RunFrames:
    """Join a mission's legs on one clock; plans at each leg's start; events with their levels."""
    t0, plans = 0.0, []
    for leg in result.legs:
        if leg.get("plan") is not None:
            p = leg["plan"]
            plans.append(
                PlanUpdate(t0, tuple(leg["route"]), np.asarray(p.waypoints, dtype=float), p.sample(0.2)[:, :2])
            )
        t0 += float(leg["time_s"])
    t, cols = joined_columns(result.legs)
    run = RunFrames(name, int(result.seed), t, cols, plans)
    for ev in result.events:
        ts = float(ev.get("t_s", run.end_s))
        run.events.append((ts, _LEVEL.get(ev["event"], "INFO"), _event_text(ev)))
        if ev["event"] == "obstructed" and ev.get("edge"):
            run.blocked.append((ts, str(ev["edge"])))
            run.events.append((ts, "WARNING", f"edge {ev['edge']} blocked"))
    if result.reached and not any(e[2] == "reached the goal" for e in run.events):
        run.events.append((run.end_s, "INFO", "reached the goal"))
    run.events.sort(key=lambda e: e[0])
    return run


def frames_of_simulation(res: Any, k: int, name: str = "", plan: Any = None) -> RunFrames:
    """Robot ``k`` of a :class:`~topotrack.simulation.SimResult` (one leg, its outcome as the last event);
    ``plan``: the :class:`~topotrack.planning.trajectory.TrajectoryPlan` it drove, for ``/plan``."""
    c = dict(res.columns(k))
    t = c.pop("t_s")
    outcome = str(res.outcome[k])
    seed = int(res.params["seed"][k]) if "seed" in res.params else k
    plans = (
        [] if plan is None else [PlanUpdate(0.0, (), np.asarray(plan.waypoints, dtype=float), plan.sample(0.2)[:, :2])]
    )
    run = RunFrames(name, seed, t, c, plans)
    run.events.append((run.end_s, _LEVEL.get(outcome, "INFO"), "reached the goal" if outcome == "done" else outcome))
    return run
