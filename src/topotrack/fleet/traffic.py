"""Traffic control on the topological map: who may drive which stretch of track, and who waits on whom.

Pure Python over the map (no kernel): the fleet's runner asks, the :class:`Traffic` answers, the
World executes. A robot standing at a node asks to drive the next edges of its route; the answer
is how many it may drive now (0: it waits there). While it drives, the runner reports how far it
has come along the stretch, and the traffic control frees what it has left behind.

Policies (``POLICIES``):

``none``
    every request is granted whole: robots plan and drive alone (they collide; the baseline).
``node-locks``
    L-CAS topological_simpy's rule: a node admits one robot; a robot takes its next node before it
    enters the edge (one edge at a time: it stops at every node whose successor it does not hold)
    and frees the node behind it halfway along the edge. No deadlock resolution.
``reservations``
    ours: a robot reserves as far along its route as is free (every edge's end node, up to its
    target) but never so as to stop on a junction (a node of three lines or more) short of its
    target — a robot standing on a junction blocks every line through it. It drives through
    without stopping, and frees each node as soon as its body has left the node's **junction
    zone** (:func:`junction_zones`: the disc around the node outside which robots on two of its
    lines cannot touch, from the map's geometry and the robot's outline). A robot holds a node
    from the moment it is granted until it has left its zone, so two robots are never in one
    zone, never meet head-on on an edge (each would hold the other's end node), and one robot at
    most is on an edge between two zones. Waits form a wait-for graph (:meth:`Traffic.wait_cycles`);
    the runner breaks every cycle found (:mod:`.resolve`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import FleetError

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..planning.routes import RouteEdge

__all__ = ["POLICIES", "Stretch", "Traffic", "junction_zones"]

POLICIES = ("none", "node-locks", "reservations")

#: how far out along each line the junction zones are looked for [m]
_ZONE_SEARCH_M = 2.0
_ZONE_STEP_M = 0.01


@dataclass
class Stretch:
    """What a robot was granted: the ``nodes`` it passes (its start first, the node it stops at last),
    the ``edges`` between them, and the arc length of each node along the stretch's track [m]."""

    nodes: tuple[str, ...]
    edges: tuple[str, ...]
    node_s: tuple[float, ...]
    freed: int = 0  # the nodes freed so far, from the first


def junction_zones(m: TopoMap, clearance_m: float) -> dict[str, float]:
    """Each node's junction zone radius [m], measured along its lines: outside it, a robot on one of
    the node's lines is at least ``clearance_m`` from the node and from any robot on another of its
    lines (also outside the zone). ``clearance_m`` is what two robots' outlines need between their
    axles (the sum of their radii and a margin).

    >>> from topotrack.maps import load_map
    >>> z = junction_zones(load_map("factory"), 0.18)
    >>> z["A"] >= 0.18, z["M"] > z["A"]   # the hub's eight lines meet at narrow angles
    (True, True)
    """
    from ..maps.track import track_network

    net = track_network(m)
    out: dict[str, float] = {}
    for node in m.nodes:
        lines = []
        for e in m.edges_at(node.name):
            tr = net[e.id]
            ends = [False] if e.start == node.name else []
            ends += [True] if e.end == node.name else []
            for rev in ends:  # a loop edge leaves its node both ways
                s = np.arange(0.0, min(tr.length_m, _ZONE_SEARCH_M) + 1e-9, _ZONE_STEP_M)
                pts = np.array([tr.point_at(v, reversed=rev) for v in s])
                lines.append((s, pts))
        zone = clearance_m
        for k, (s_a, p_a) in enumerate(lines):
            far = np.hypot(*(p_a - (node.x, node.y)).T) < clearance_m  # still within reach of a robot at the node
            if far.any():
                zone = max(zone, float(s_a[far].max()) + _ZONE_STEP_M)
            for s_b, p_b in lines[k + 1 :]:
                d = np.hypot(p_a[:, None, 0] - p_b[None, :, 0], p_a[:, None, 1] - p_b[None, :, 1])
                i, j = np.nonzero(d < clearance_m)
                if len(i):
                    zone = max(zone, float(np.minimum(s_a[i], s_b[j]).max()) + _ZONE_STEP_M)
        out[node.name] = zone
    return out


class Traffic:
    """The reservations of one fleet run under ``policy`` (``POLICIES``) on ``m``; robots are numbered
    0…K-1. ``zones``: each node's junction zone [m] (:func:`junction_zones`; ``reservations``)."""

    def __init__(self, m: TopoMap, policy: str, zones: dict[str, float] | None = None) -> None:
        if policy not in POLICIES:
            raise FleetError(f"unknown traffic policy {policy!r}; choose one of {', '.join(POLICIES)}")
        self.m = m
        self.policy = policy
        self.zones = zones or {}
        self.junction = {n: len(m.edges_at(n)) > 2 for n in m.nodes.names}
        self.holder: dict[str, int] = {}  # node → the robot holding it
        self.waits: dict[int, str] = {}  # waiting robot → the node it waits for

    def occupy(self, robot: int, node: str) -> None:
        """``robot`` stands at ``node`` (the start of a shift): it holds it (no check: placing is the caller's)."""
        if self.policy != "none":
            self.holder[node] = robot

    def holds(self, robot: int) -> list[str]:
        return [n for n, r in self.holder.items() if r == robot]

    def free(self, node: str, robot: int) -> bool:
        """``node`` is free for ``robot`` (nobody holds it, or ``robot`` does)."""
        return self.holder.get(node, robot) == robot

    def request(self, robot: int, edges: Sequence[RouteEdge], nodes: Sequence[str]) -> int:
        """``robot``, standing still at the start of ``edges`` (``nodes[i]`` the node at the end of
        ``edges[i]``), asks to drive them; returns how many it may drive now and holds their nodes.
        0: it waits, and :attr:`waits` names the node it waits for."""
        k, blocked_at = self.grantable(robot, edges, nodes)
        if self.policy == "none":
            return k
        if k == 0:
            self.waits[robot] = blocked_at if blocked_at is not None else nodes[0]
            return 0
        self.waits.pop(robot, None)
        for n in nodes[:k]:
            self.holder[n] = robot
        return k

    def grantable(self, robot: int, edges: Sequence[RouteEdge], nodes: Sequence[str]) -> tuple[int, str | None]:
        """What :meth:`request` would grant, changing nothing: how many edges, and the node that
        stops the stretch short (``None``: nothing does)."""
        if not edges:
            return 0, None
        if self.policy == "none":
            return len(edges), None
        limit = 1 if self.policy == "node-locks" else len(edges)
        k = 0
        while k < limit and self.free(nodes[k], robot):
            k += 1
        blocked_at = nodes[k] if k < len(nodes) else None
        if self.policy == "reservations":  # never stop on a junction short of the target: keep it clear
            while 0 < k < len(nodes) and self.junction[nodes[k - 1]]:
                k -= 1
        return k, blocked_at

    def cancel_wait(self, robot: int) -> None:
        self.waits.pop(robot, None)

    def driven(self, robot: int, stretch: Stretch, s_m: float, edge_lengths_m: Sequence[float]) -> list[str]:
        """``robot`` has come ``s_m`` [m] along ``stretch``: free what it has left behind; returns the
        nodes freed. The node it stops at stays held."""
        if self.policy == "none":
            return []
        freed = []
        last = len(stretch.nodes) - 1
        while stretch.freed < last:
            i = stretch.freed
            if self.policy == "node-locks":
                passed = s_m >= stretch.node_s[i] + 0.5 * edge_lengths_m[i]
            else:
                passed = s_m >= stretch.node_s[i] + self.zones.get(stretch.nodes[i], 0.0)
            if not passed:
                break
            n = stretch.nodes[i]
            if self.holder.get(n) == robot and n not in stretch.nodes[i + 1 :]:
                del self.holder[n]
                freed.append(n)
            stretch.freed += 1
        return freed

    def release_all(self, robot: int, keep: Iterable[str] = ()) -> None:
        """``robot`` frees every node it holds but ``keep`` (it stopped short, or it left the fleet)."""
        keep = set(keep)
        for n in self.holds(robot):
            if n not in keep:
                del self.holder[n]

    def blocker(self, robot: int) -> int | None:
        """The robot that holds the node ``robot`` waits for (``None``: it does not wait, or nobody holds it)."""
        node = self.waits.get(robot)
        return None if node is None else self.holder.get(node)

    def wait_cycles(self) -> list[tuple[int, ...]]:
        """The cycles of the wait-for graph (robot → the robot holding the node it waits for): sets of
        robots none of which can move until another does. Each cycle once, its least robot first.

        >>> from topotrack.maps import load_map
        >>> t = Traffic(load_map("factory"), "reservations")
        >>> for r, n in enumerate("ABC"): t.occupy(r, n)
        >>> t.waits.update({0: "B", 1: "C", 2: "A"})
        >>> t.wait_cycles()
        [(0, 1, 2)]
        """
        cycles: set[tuple[int, ...]] = set()
        for start in self.waits:
            seen: list[int] = []
            r: int | None = start
            while r is not None and r not in seen:
                seen.append(r)
                r = self.blocker(r)
            if r is not None:
                cyc = seen[seen.index(r) :]
                k = cyc.index(min(cyc))
                cycles.add(tuple(cyc[k:] + cyc[:k]))
        return sorted(cycles)


def stretch_of(nodes: Sequence[str], edges: Sequence[str], node_s: Sequence[float]) -> Stretch:
    """A :class:`Stretch` (checked: one more node than edges, arc lengths rising)."""
    if (
        len(nodes) != len(edges) + 1
        or len(node_s) != len(nodes)
        or any(not math.isfinite(a) or b < a for a, b in zip(node_s, node_s[1:]))
    ):
        raise FleetError(
            f"a stretch needs one more node than edges and rising arc lengths [got {nodes!r}, {edges!r}, {node_s!r}]"
        )
    return Stretch(tuple(nodes), tuple(edges), tuple(float(v) for v in node_s))
