"""Waypoints for a route: the points the trajectory planner joins with arcs (thesis 3.3, 4.3).

Precision:

``"low"``
    the node coordinates in order;
``"high"``
    every control point of each edge in the direction of travel, the shared node once;
``"dense"``
    points every ``spacing_m`` along the smooth track (the thesis' inspection runs).

Corners: at a node where the route turns by more than ``max_turn_deg``, either

``"aid-points"``
    the node is replaced by two aid points *on the track*, at arc length ``tau_m`` before
    and after it (``tau_m`` defaults to the robot's wheel base l); control or dense points
    that fall inside those stretches are dropped;
``"rotate"``
    the node stays and is marked ``rotate``: stop there and turn in place;
``"none"``
    nothing is done.

The turn at a node is measured between the chords node→node at low precision (that is
what the robot will drive) and between the smooth track's tangents otherwise (a node
where the track runs on smoothly has no corner, whatever the control-point spacing).

``max_turn_deg`` is 45° by default — the thesis' rule, the one-arc planner's admissible
limit. At high and dense precision a smaller value (the missions use 5°) treats every kink of
the painted track as a corner: closely spaced arcs take a kink badly, because the one-arc
planner mirrors a heading error from waypoint to waypoint instead of damping it — after the
27.5° kink at the factory's M the arcs shrink to R ≈ l/2 at the lowest speed for the rest of
the edge, which a robot with a motor dead band cannot drive. Aid points there cost accuracy
(they cut the kink: 12.6 mm instead of 6 mm on the open-loop factory tour).

>>> from topotrack.maps import load_map
>>> from topotrack.planning.routes import plan_route
>>> m = load_map("factory")
>>> w = route_waypoints(m, plan_route(m, "C", "J"), precision="low")
>>> w.kind, w.node
(('node', 'aid', 'aid', 'node'), ('C', 'M', 'M', 'J'))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import WaypointError
from ..kinematics import wrap_angle
from ..maps.track import track_network
from ..robot import load_profile

#: the most waypoints a route may have at dense precision (every point becomes an arc to plan and drive)
MAX_WAYPOINTS = 1_000_000

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..robot import RobotProfile
    from .routes import Route

__all__ = ["Waypoints", "route_waypoints", "PRECISIONS", "CORNER_MODES", "MAX_WAYPOINTS"]

PRECISIONS = ("low", "high", "dense")
CORNER_MODES = ("aid-points", "rotate", "none")


@dataclass(frozen=True)
class Waypoints:
    """Waypoints with what each one is.

    Attributes:
        xy: positions [m], shape (n, 2), read-only.
        kind: per point ``"node"``, ``"control"``, ``"dense"`` or ``"aid"``.
        node: the node a point stands for (nodes and their aid points), else ``None``.
        edge: the edge a point lies on (control, dense and aid points), else ``None``.
        rotate: per point, turn in place there before heading for the next point.
        turn_deg: per point, the route's turn at that node [deg] (0 elsewhere).
    """

    xy: np.ndarray
    kind: tuple[str, ...]
    node: tuple[str | None, ...]
    edge: tuple[str | None, ...]
    rotate: tuple[bool, ...]
    turn_deg: tuple[float, ...]

    def __len__(self) -> int:
        return len(self.kind)

    def to_list(self) -> list[list[float]]:
        return self.xy.tolist()


def _wrap_deg(a: float) -> float:
    return wrap_angle(a, 180.0)


def _checked_options(
    precision: str,
    corners: str,
    tau_m: float | None,
    max_turn_deg: float,
    spacing_m: float,
    profile: RobotProfile | None,
) -> float:
    """Check route_waypoints' options; returns τ [m] (default: the robot's wheel base)."""
    if precision not in PRECISIONS:
        raise ValueError(f"unknown precision {precision!r}; choose one of {', '.join(PRECISIONS)}")
    if corners not in CORNER_MODES:
        raise ValueError(f"unknown corners mode {corners!r}; choose one of {', '.join(CORNER_MODES)}")
    if tau_m is None:
        if profile is None:
            profile = load_profile()
        tau_m = profile.wheel_base_m
    for name, v in (("tau_m", tau_m), ("spacing_m", spacing_m), ("max_turn_deg", max_turn_deg)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive distance [m] [got {v!r}]")
    return tau_m


def _check_dense_count(map_name: str, length_m: float, spacing_m: float) -> None:
    if length_m / spacing_m > MAX_WAYPOINTS:
        raise WaypointError(
            f"map {map_name!r}: dense waypoints every {spacing_m:g} m along {length_m:.6g} m of track "
            f"would be {length_m / spacing_m:.3g} points (at most {MAX_WAYPOINTS:,}); use a larger "
            "spacing"
        )


def route_waypoints(
    m: TopoMap,
    route: Route,
    *,
    precision: str = "low",
    corners: str = "aid-points",
    tau_m: float | None = None,
    max_turn_deg: float = 45.0,
    spacing_m: float = 0.05,
    profile: RobotProfile | None = None,
) -> Waypoints:
    """Waypoints for driving ``route`` on ``m`` (see the module docstring for the options).

    Raises:
        ValueError: an unknown ``precision`` or ``corners`` value, or a non-positive distance.
        WaypointError: an edge is too short to hold the aid points asked for.
    """
    tau_m = _checked_options(precision, corners, tau_m, max_turn_deg, spacing_m, profile)

    tracks = track_network(m)
    nodes = route.nodes
    legs = [(e, tracks[e.id]) for e in route.edges]
    if precision == "dense":
        _check_dense_count(m.name, sum(tr.length_m for _, tr in legs), spacing_m)

    # the turn at every interior node of the route
    turns = [0.0] * len(nodes)
    for i in range(1, len(nodes) - 1):
        if precision == "low":
            a, b, c = (m.node(nodes[k]).xy for k in (i - 1, i, i + 1))
            h_in = math.atan2(b[1] - a[1], b[0] - a[0])
            h_out = math.atan2(c[1] - b[1], c[0] - b[0])
        else:
            (e0, t0), (e1, t1) = legs[i - 1], legs[i]
            h_in = t0.heading_at(t0.length_m, reversed=e0.reversed)
            h_out = t1.heading_at(0.0, reversed=e1.reversed)
        turns[i] = _wrap_deg(math.degrees(h_out - h_in))
    corner = [abs(t) > max_turn_deg for t in turns]
    aid = corners == "aid-points"

    xy: list[tuple[float, float]] = []
    kind: list[str] = []
    node_of: list[str | None] = []
    edge_of: list[str | None] = []
    rotate: list[bool] = []
    turn_of: list[float] = []

    def add(p: tuple[float, float], k: str, n: str | None, e: str | None, rot: bool = False, t: float = 0.0) -> None:
        xy.append((float(p[0]), float(p[1])))
        kind.append(k)
        node_of.append(n)
        edge_of.append(e)
        rotate.append(rot)
        turn_of.append(t)

    def add_node(i: int) -> None:
        add(m.node(nodes[i]).xy, "node", nodes[i], None, corner[i] and corners == "rotate", turns[i])

    add_node(0)
    for i, (re_, tr) in enumerate(legs):
        length = tr.length_m
        lo = tau_m if (aid and corner[i]) else 0.0  # arc length kept clear after the start node
        hi = length - tau_m if (aid and corner[i + 1]) else length
        if hi <= lo:
            raise WaypointError(
                f"map {m.name!r}: edge {re_.id} is {length:.3f} m long, too short for aid points "
                f"{tau_m:g} m from {'both its nodes' if lo and hi < length else 'its node'}; use a smaller "
                "tau or rotate in place"
            )
        if lo:
            add(tr.point_at(lo, reversed=re_.reversed), "aid", nodes[i], re_.id, t=turns[i])
        if precision == "high":
            arc = tr.knot_arc_m if not re_.reversed else (length - tr.knot_arc_m)[::-1]
            pts = m.edge(re_.id).directed_points(re_.reversed)
            for s, p in zip(arc[1:-1], pts[1:-1]):
                if lo < s < hi:
                    add(p, "control", None, re_.id)
        elif precision == "dense":
            n = max(1, int(math.ceil(length / spacing_m)))
            for s in np.linspace(0.0, length, n + 1)[1:-1]:
                if lo < s < hi:
                    add(tr.point_at(float(s), reversed=re_.reversed), "dense", None, re_.id)
        if hi < length:
            add(tr.point_at(hi, reversed=re_.reversed), "aid", nodes[i + 1], re_.id, t=turns[i + 1])
        else:
            add_node(i + 1)

    arr = np.array(xy, dtype=float).reshape(-1, 2)
    arr.setflags(write=False)
    return Waypoints(arr, tuple(kind), tuple(node_of), tuple(edge_of), tuple(rotate), tuple(turn_of))
