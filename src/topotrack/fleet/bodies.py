"""Robots' bodies: what each robot's bump switches can touch of the others, and a robot stopped by one.

Every window, before the Worlds advance, each driving robot's obstacles are set to the other robots
standing on its line ahead (within :data:`REACH_M`): each as the kernel's obstacle where that robot's
outline (the profile's ``[body]`` disc) begins along the line. A bump switch closing against one
stops the robot (the kernel's obstructed state, its alert); the escalation's table
(:mod:`~topotrack.execution.escalation`, event ``ROBOT_AHEAD``) then has it **wait** where it stands,
on the edge, up to ``FleetOptions.bump_wait_s``, going on as soon as the line ahead is clear — a
robot moves away, a box does not — and, past that, **back off** to the node behind it and re-plan
with that edge blocked. The contact itself is counted by :mod:`.contacts` like any other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..execution.escalation import EscalationState, Event, escalate
from ..planning.routes import RouteEdge
from .traffic import Stretch

__all__ = ["REACH_M", "Halt", "set_obstacles", "halted", "on_halt"]

#: how far from a driving robot the others are looked for on its line [m]: a window's travel and more
REACH_M = 1.0
#: a halted robot goes on when nobody stands within this much past its bump switches' reach [m]
_CLEAR_M = 0.05

# the runner's Fleet and FleetRobot, not imported: the runner calls this module
Fleet = FleetRobot = Any


@dataclass
class Halt:
    """A robot a bump switch stopped on an edge: the edge (as driven), the node it came from, how far
    along the edge it stands [m], since when [s], and the rest of its stretch (held, not driven)."""

    edge: RouteEdge
    behind: str
    ahead: str
    s_on_edge_m: float
    since_s: float
    rest_edges: list
    rest_nodes: list
    backing: bool = False


def _positions(fleet: Fleet) -> np.ndarray:
    out = np.empty((len(fleet.robots), 2))
    for k, r in enumerate(fleet.robots):
        if r.world is not None:
            out[k] = (float(r.world.column("x_m")[0]), float(r.world.column("y_m")[0]))
        else:
            out[k] = r.pose[:2]
    return out


def _ahead(fleet: Fleet, r: FleetRobot, path, s_now: float, xy: np.ndarray) -> list[float]:
    """Where the outlines of the robots on ``r``'s line ahead begin, as arc lengths along ``path`` [m]."""
    half = fleet.profile.require("bumpers").width_m / 2
    near = np.hypot(*(xy - xy[r.index]).T) <= REACH_M
    near[r.index] = False
    out = []
    for k in np.flatnonzero(near).tolist():
        s, lat = path.locate(float(xy[k, 0]), float(xy[k, 1]), hint_s=s_now, window_m=REACH_M)
        if s > s_now and abs(lat) < fleet.radius_m + half:
            out.append(s - fleet.radius_m)
    return sorted(out)


def set_obstacles(fleet: Fleet) -> None:
    """Each driving robot's obstacles: the other robots on its line ahead, from where they are now."""
    driving = [r for r in fleet.robots if r.world is not None]
    if not driving or len(fleet.robots) < 2:
        return
    xy = _positions(fleet)
    radius = fleet.driver.config.obstacle_radius_m
    for r in driving:
        s_now = float(r.world.column("progress_m")[0])
        obs = [s + radius for s in _ahead(fleet, r, r.plan.path, s_now, xy)]
        if obs != r.obstacles:
            r.world.set_obstacles(obs)
            r.obstacles = obs


def halted(fleet: Fleet, r: FleetRobot, s_stop_m: float, t: float) -> None:
    """``r``'s World ended with a bump switch closed at ``s_stop_m`` [m] along its stretch: it stands on an edge."""
    st = r.stretch
    if r.partial is not None:  # stopped again on the rest of an edge: where it stands on that edge
        behind, offset_m = r.partial
        r.halt = Halt(r.edges[0], behind, st.nodes[-1], offset_m + s_stop_m, t, [], [])
    else:
        i = int(np.clip(np.searchsorted(np.asarray(st.node_s), s_stop_m, side="right") - 1, 0, len(r.edges) - 1))
        r.halt = Halt(
            r.edges[i],
            st.nodes[i],
            st.nodes[i + 1],
            s_stop_m - st.node_s[i],
            t,
            list(r.edges[i + 1 :]),
            list(st.nodes[i + 2 :]),
        )
    r.record.bumps += 1
    r.node = r.halt.behind
    r.partial = None
    fleet.result.events.append(
        (
            t,
            "WARNING",
            f"robot {r.index} stopped by a bump switch on {r.halt.edge} "
            f"{r.halt.s_on_edge_m:.2f} m from {r.halt.behind}",
        )
    )


def on_halt(fleet: Fleet, r: FleetRobot, t: float) -> None:
    """A robot standing on an edge after a bump: the escalation's table decides — wait, go on, back off."""
    h = r.halt
    state = EscalationState(r.record.replans, 10**9, 1, waited_s=t - h.since_s, max_wait_s=fleet.o.bump_wait_s)
    action = escalate(state, Event.ROBOT_AHEAD)
    length = fleet.driver.edge_length(h.edge.id)
    if action.kind == "wait":
        sp = fleet.driver.partial(h.behind, h.edge, h.s_on_edge_m, r.pose)
        near = _ahead(fleet, r, sp.path, 0.0, _positions(fleet))
        if near and near[0] < fleet.profile.require("bumpers").lead_m + _CLEAR_M:
            return  # still somebody there
        _drive_partial(fleet, r, sp, (h.behind, h.s_on_edge_m), h.ahead, h.edge, t)
        r.route, r.route_nodes = h.rest_edges + r.route, h.rest_nodes + r.route_nodes
        r.halt = None
        return
    # waited long enough: back to the node behind (if the traffic control lets it), then around
    if not fleet.traffic.free(h.behind, r.index):
        return
    if fleet.traffic.policy != "none":
        fleet.traffic.holder[h.behind] = r.index
    back = RouteEdge(h.edge.id, not h.edge.reversed)
    sp = fleet.driver.partial(h.ahead, back, length - h.s_on_edge_m, r.pose)
    _drive_partial(fleet, r, sp, (h.ahead, length - h.s_on_edge_m), h.behind, back, t)
    r.record.replans += 1
    h.backing = True
    r.halt, r.after_back = None, h


def _drive_partial(
    fleet: Fleet, r: FleetRobot, sp, start: tuple[str, float], to: str, edge: RouteEdge, t: float
) -> None:
    """``r`` drives the rest of ``edge`` to ``to``: ``start`` is the node the edge is driven from and how
    far along it [m] the robot stands."""
    r.plan, r.edges, r.partial = sp, [edge], start
    r.stretch = Stretch(("on the edge", to), (edge.id,), sp.node_s)
    r.world = fleet.driver.world(sp, fleet.leg_seed(r), r.pose, fleet.o.faults_of(r.index))
    r.obstacles = []
    r.t0_s = t
    r.legs += 1
