"""Breaking waits: deadlocks (cycles of waits), parked robots in the way, and waits that last too long.

Run by the fleet's runner every window, after the standing robots have asked for their stretches:

- **parked robots give way** (every policy that waits): a robot with no job standing on a node
  another robot waits for drives to the nearest free node off that robot's route;
- **cycles of waits** (the wait-for graph, :meth:`~.traffic.Traffic.wait_cycles`) are counted when they
  form; a cycle that comes apart within ``max_wait_s`` is *resolved*, one that stands longer
  *unresolved* (one that formed less than ``max_wait_s`` before the shift ends is *open at the
  end*). Under ``reservations`` every cycle is broken when found: of the robots in it (or, when
  none of them can move, of those stuck behind it) the one with the cheapest way out takes it — a
  route to its target around the node it waits for (the first edge blocked), or a way back over
  free nodes to the nearest free node (off the junctions where there is one) that is neither
  another's target nor a node one of them waits for, and from there on;
- **bounded waits** (``reservations``): a robot that has waited ``max_wait_s`` for one node (a robot
  out of service holds it, a queue does not move) re-plans around it, if a route around exists.
"""

from __future__ import annotations

import math
from typing import Any

# the runner's Fleet and FleetRobot, not imported: the runner calls this module
Fleet = FleetRobot = Any

__all__ = ["cycles"]


def cycles(fleet: Fleet, t: float) -> None:
    """Give way, count and break the cycles of waits, and re-plan the long waits (see the module docstring)."""
    tr = fleet.traffic
    if tr.policy == "none":
        return
    _give_way(fleet)
    found = tr.wait_cycles()
    active = fleet.active_cycles
    res = fleet.result
    for c in list(active):
        if c not in found:  # it came apart: somebody moved
            since = active.pop(c)
            if t - since <= fleet.o.max_wait_s:
                res.deadlocks_resolved += 1
            else:
                res.deadlocks_unresolved += 1
            res.events.append((t, "INFO", f"cycle of waits {_robots(c)} resolved after {t - since:.1f} s"))
    for c in found:
        if c not in active:
            active[c] = t
            res.deadlocks_detected += 1
            res.events.append(
                (t, "WARNING", f"cycle of waits {_robots(c)} ({', '.join(str(tr.waits.get(i)) for i in c)} wanted)")
            )
    if tr.policy != "reservations":
        return
    for c in found:
        _break(fleet, c, t)
    for r in fleet.robots:
        if (
            r.stopped
            and r.wait_start_s is not None
            and t - r.wait_start_s >= fleet.o.max_wait_s
            and r.index in tr.waits
        ):
            way = _around(fleet, r)
            if way is not None:
                _take(fleet, r, way, t)


def _robots(cycle: tuple[int, ...]) -> str:
    return " → ".join(f"robot {i}" for i in (*cycle, cycle[0]))


def _give_way(fleet: Fleet) -> None:
    tr = fleet.traffic
    for w in fleet.robots:
        b = tr.blocker(w.index)
        if b is None or b == w.index:
            continue
        rb = fleet.robots[b]
        if not (rb.stopped and rb.job is None and not rb.route and rb.halt is None):
            continue
        costs = []
        for node in fleet.m.nodes.names:
            if node == rb.node or node in w.route_nodes or node == w.node or not tr.free(node, b):
                continue
            c = fleet.driver.cost(rb.node, node)
            if c < float("inf"):
                costs.append((c, node))
        if costs:
            fleet.go(rb, "yield", min(costs)[1])


def _around(fleet: Fleet, r: FleetRobot) -> tuple[float, list, list] | None:
    """A route from where ``r`` stands to its target that does not take the edge it waits at the start of."""
    found = fleet.driver.route(r.node, r.target, blocked=[r.route[0].id])
    if found is None or not found[0] or fleet.traffic.grantable(r.index, *found)[0] == 0:
        return None
    return fleet.driver.edges_cost(found[0]), found[0], found[1]


def _back(fleet: Fleet, r: FleetRobot, others: set[str] = frozenset()) -> tuple[float, list, list] | None:
    """A way out: over free nodes only, to the nearest free node (not the one ``r`` waits for, none of
    ``others`` — where the robots it is stuck with are going, and what they wait for) from which its target can be
    reached; a node off the junctions if there is one, else a junction (the robot stands there only
    until its way on is free). The robot's route on is planned when it is there."""
    tr, m = fleet.traffic, fleet.m
    waited = tr.waits.get(r.index)
    held = {n for n, who in tr.holder.items() if who != r.index}
    closed = sorted({e.id for n in held | {waited} for e in m.edges_at(n)})
    best = None
    for nb in m.nodes.names:
        if nb in held or nb == waited or nb == r.node or nb in others:
            continue
        out = fleet.driver.route(r.node, nb, blocked=closed)
        if out is None or not out[0] or math.isinf(fleet.driver.cost(nb, r.target)):
            continue
        key = (tr.junction[nb], fleet.driver.edges_cost(out[0]) + fleet.driver.cost(nb, r.target))
        if best is None or key < best[0]:
            best = (key, out[0], out[1])
    return None if best is None else (best[0][1], best[1], best[2])


def _break(fleet: Fleet, cycle: tuple[int, ...], t: float) -> None:
    """The cheapest way out of the robots of ``cycle``; if none has one, of the robots stuck behind it
    (waiting, their waits leading into the cycle): one of those moving away frees what a robot of
    the cycle needs. A robot standing out a delay does not move."""
    tr = fleet.traffic
    stuck = []
    for r in fleet.robots:
        seen, b = set(), r.index
        while b is not None and b not in seen and b not in cycle:
            seen.add(b)
            b = tr.blocker(b)
        if b in cycle and r.index not in cycle:
            stuck.append(r.index)
    # a way out should not end on a node another robot of the cycle has still to pass (the two would
    # only swap the deadlock, back and forth); when no robot has such a way, one that ends neither
    # where another is going nor on a node one of them waits for
    for strict in (True, False):
        for group in (cycle, stuck):
            ways = []
            for i in group:
                r = fleet.robots[i]
                if not (r.stopped and r.route) or t < r.delay_until_s:
                    continue
                if strict:
                    others = {n for j in cycle if j != i for n in fleet.robots[j].route_nodes}
                else:
                    others = {fleet.robots[j].target for j in cycle if j != i} | {tr.waits.get(j) for j in cycle}
                for way in (_around(fleet, r), _back(fleet, r, others)):
                    if way is not None:
                        ways.append((way[0], i, way))
            if ways:
                _, i, way = min(ways, key=lambda w: (w[0], w[1]))
                _take(fleet, fleet.robots[i], way, t)
                return


def _take(fleet: Fleet, r: FleetRobot, way: tuple[float, list, list], t: float) -> None:
    """``r`` drives ``way`` instead of its route, and asks for it at once."""
    _, edges, nodes = way
    r.route, r.route_nodes = list(edges), list(nodes)
    r.record.replans += 1
    fleet.traffic.cancel_wait(r.index)
    fleet.ask(r, t)
