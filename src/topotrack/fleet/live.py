"""The fleet's traffic control driving VDA 5050 vehicles: the live loop (no network here; :mod:`.broker`).

Where :mod:`.runner` simulates its robots, :class:`LiveFleet` reads what real or simulated vehicles report
(their ``state`` messages) and answers with orders: it hands each released job to the idle vehicle
nearest its pickup, plans the trip as the simulated fleet plans it, asks the :class:`~.traffic.Traffic`
for a stretch, and sends the stretch as the order's base with the rest of the trip as its horizon
(:class:`~.orders.OrderLog`, as ``fleet --vda5050-orders`` writes them). A vehicle drives only its base, so
it never enters a node it was not granted. As a vehicle reports its progress (``lastNodeId`` and
``distanceSinceLastNode``), what it has left behind is freed (the junction zones of ``reservations``,
halfway along an edge for ``node-locks``); when it stands at its base's end, it gets the next stretch
(an order update) or, at the trip's target, its next trip. A vehicle that reports a FATAL error is out
of the fleet (it keeps the node it stands on). A parked vehicle in another's way is sent aside, as the
simulated fleet's robots give way (to the nearest free node off the other's route, by a way that does not
pass it, a node off the junctions first), and stays there. Cycles of waits are counted, not broken.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from ..maps.model import TopoMap
from ..maps.track import track_network
from ..planning.routes import RouteEdge
from .jobs import Job
from .orders import OrderLog
from .traffic import Stretch, Traffic, junction_zones

__all__ = ["LiveFleet", "LiveRobot"]

#: the errors a vehicle reports when it refuses an order (VDA 5050's names)
_REFUSED = ("validationError", "orderError", "orderUpdateError")
#: the clearance added to two bodies' radii when the junction zones are found [m] (as the simulated fleet)
_CLEARANCE_MARGIN_M = 0.02


@dataclass
class LiveRobot:
    """One vehicle as the traffic control knows it (from its last state)."""

    index: int
    serial: str
    node: str | None = None  # lastNodeId; None until its first state
    driving: bool = False
    distance_m: float = 0.0
    failed: bool = False
    job: Job | None = None
    stage: str | None = None  # pickup, drop, home or None
    target: str | None = None
    route: list[RouteEdge] = field(default_factory=list)  # still to be granted, from the base's end
    route_nodes: list[str] = field(default_factory=list)
    stretch: Stretch | None = None  # the base being driven
    lengths: list[float] = field(default_factory=list)
    home: str | None = None
    jobs_done: int = 0
    orders: int = 0


class LiveFleet:
    """K vehicles ``serials`` on ``m`` under ``policy``; ``jobs`` released at their ``release_s`` [s since
    the start]; ``driver`` plans routes (:class:`~.driving.Driver`: with or without ν)."""

    def __init__(
        self,
        m: TopoMap,
        serials: Sequence[str],
        jobs: Sequence[Job],
        driver,
        *,
        policy: str = "reservations",
        body_radius_m: float = 0.08,
        version: str = "2.1",
        manufacturer: str = "topotrack",
        serial_prefix: str = "asuro-",
        epoch: datetime | None = None,
    ) -> None:
        self.m, self.driver = m, driver
        zones = junction_zones(m, 2 * body_radius_m + _CLEARANCE_MARGIN_M) if policy == "reservations" else None
        self.traffic = Traffic(m, policy, zones)
        self.robots = [LiveRobot(k, s) for k, s in enumerate(serials)]
        self._by_serial = {r.serial: r for r in self.robots}
        self.jobs = sorted(jobs, key=lambda j: j.release_s)
        self.pending: list[Job] = []
        self.released = self.undeliverable = 0
        self.cycles_seen: set[tuple[int, ...]] = set()
        self.log = OrderLog(
            m, version=version, manufacturer=manufacturer, serial_prefix=serial_prefix, epoch=epoch or datetime.now(UTC)
        )
        self._net = track_network(m)

    # -- what the vehicles say -----------------------------------------------------------------------
    def on_state(self, serial: str, msg: dict[str, Any], t_s: float) -> list[tuple[str, dict[str, Any]]]:
        """A vehicle's state at ``t_s``: its progress frees nodes; standing at its base's end it is sent on.
        Returns the orders to publish, ``(serial, order)``."""
        r = self._by_serial.get(serial)
        if r is None or not isinstance(msg, dict) or not isinstance(msg.get("lastNodeId"), str):
            return []
        first = r.node is None
        r.node, r.driving = msg["lastNodeId"], bool(msg.get("driving"))
        r.distance_m = float(msg.get("distanceSinceLastNode") or 0.0)
        if first:
            r.home = r.node
            self.traffic.occupy(r.index, r.node)
        errors = [e for e in msg.get("errors") or [] if isinstance(e, dict)]
        if any(e.get("errorLevel") == "FATAL" for e in errors) or (
            r.stretch is not None and any(e.get("errorType") in _REFUSED and self._about_trip(r, e) for e in errors)
        ):
            # out of the fleet: a vehicle that failed, or refused its order, keeps only the node it is at
            r.failed, r.stretch, r.route, r.route_nodes = True, None, [], []
            self.traffic.release_all(r.index, keep=[r.node])
            return self.step(t_s)
        if r.stretch is not None and r.node in r.stretch.nodes:
            i = r.stretch.nodes.index(r.node)
            self.traffic.driven(r.index, r.stretch, r.stretch.node_s[i] + r.distance_m, r.lengths)
            if r.node == r.stretch.nodes[-1] and not r.driving:
                r.stretch = None  # the base is driven: it stands at its end
        return self.step(t_s)

    def _about_trip(self, r: LiveRobot, error: dict[str, Any]) -> bool:
        """Does ``error`` name the order of ``r``'s current trip?"""
        trip = self.log.trip_of(r.index)
        return trip is not None and any(
            ref.get("referenceKey") == "orderId" and ref.get("referenceValue") == trip
            for ref in error.get("errorReferences") or []
            if isinstance(ref, dict)
        )

    # -- the control ---------------------------------------------------------------------------------
    def step(self, t_s: float) -> list[tuple[str, dict[str, Any]]]:
        """Release the jobs due, dispatch them, and grant what can be granted; returns the orders."""
        while self.jobs and self.jobs[0].release_s <= t_s:
            self.pending.append(self.jobs.pop(0))
            self.released += 1
        self._dispatch()
        self._give_way()
        out = []
        for r in self.robots:
            if r.node is None or r.failed or r.stretch is not None:
                continue
            if r.target == r.node:
                self._arrived(r)
            if r.route:
                msg = self._grant(r, t_s)
                if msg is not None:
                    out.append((r.serial, msg))
        self.cycles_seen.update(self.traffic.wait_cycles())
        return out

    def _dispatch(self) -> None:
        while self.pending:
            idle = [
                r for r in self.robots if r.node is not None and not r.failed and r.job is None and r.stretch is None
            ]
            if not idle:
                return
            job = self.pending.pop(0)
            best = min(idle, key=lambda r: (self.driver.cost(r.node, job.pickup), r.index))
            if math.isinf(self.driver.cost(best.node, job.pickup)) or math.isinf(
                self.driver.cost(job.pickup, job.drop)
            ):
                self.undeliverable += 1
                continue
            best.job = job
            self._go(best, "pickup", job.pickup)

    def _give_way(self) -> None:
        """A parked vehicle (no job, no route) that holds the node another waits for is sent aside."""
        tr = self.traffic
        for w in self.robots:
            b = tr.blocker(w.index)
            if b is None or b == w.index:
                continue
            rb = self.robots[b]
            if rb.failed or rb.job is not None or rb.route or rb.stretch is not None:
                continue
            closed = sorted({e.id for e in self.m.edges_at(w.node)})  # never by way of the one it makes room for
            best = None
            for node in self.m.nodes.names:
                if node == rb.node or node == w.node or node in w.route_nodes or not tr.free(node, b):
                    continue
                found = self.driver.route(rb.node, node, blocked=closed)
                if found is None or not found[0]:
                    continue
                key = (tr.junction[node], self.driver.edges_cost(found[0]), node)
                if best is None or key < best[0]:
                    best = (key, found)
            if best is not None:
                self.log.end_trip(rb.index)
                rb.stage, rb.target = "aside", best[0][2]
                rb.route, rb.route_nodes = best[1]

    def _go(self, r: LiveRobot, stage: str | None, target: str | None) -> None:
        r.stage, r.target, r.route, r.route_nodes = stage, target, [], []
        self.log.end_trip(r.index)
        if target is not None and target != r.node:
            found = self.driver.route(r.node, target)
            if found is not None:
                r.route, r.route_nodes = found

    def _arrived(self, r: LiveRobot) -> None:
        if r.stage == "pickup":
            self._go(r, "drop", r.job.drop)
        elif r.stage == "drop":
            r.jobs_done += 1
            r.job = None
            self._go(r, "home", r.home)
        else:
            self._go(r, None, None)

    def _grant(self, r: LiveRobot, t_s: float) -> dict[str, Any] | None:
        k = self.traffic.request(r.index, r.route, r.route_nodes)
        if k == 0:
            return None
        base, base_nodes = r.route[:k], r.route_nodes[:k]
        msg = self.log.grant(r.index, t_s, r.node, base, base_nodes, r.route[k:], r.route_nodes[k:], r.stage or "aside")
        lengths = [self._net[e.id].length_m for e in base]
        node_s = [0.0]
        for length in lengths:
            node_s.append(node_s[-1] + length)
        r.stretch = Stretch((r.node, *base_nodes), tuple(e.id for e in base), tuple(node_s))
        r.lengths = lengths
        r.route, r.route_nodes = r.route[k:], r.route_nodes[k:]
        r.orders += 1
        return msg

    # -- the account ----------------------------------------------------------------------------------
    def summary(self, wall_s: float) -> dict[str, Any]:
        """The live shift's figures (``topotrack fleet --broker --json``)."""
        done = sum(r.jobs_done for r in self.robots)
        return {
            "mode": "live",
            "robots": len(self.robots),
            "traffic": self.traffic.policy,
            "jobs_released": self.released,
            "jobs_done": done,
            "jobs_undeliverable": self.undeliverable,
            "jobs_per_hour": round(done / (wall_s / 3600.0), 3) if wall_s > 0 else 0.0,
            "orders_sent": len(self.log.messages),
            "deadlocks_detected": len(self.cycles_seen),
            "wall_s": round(wall_s, 3),
            "per_robot": [
                {
                    "robot": r.index,
                    "serial": r.serial,
                    "home": r.home,
                    "node": r.node,
                    "jobs_done": r.jobs_done,
                    "orders": r.orders,
                    "failed": r.failed,
                }
                for r in self.robots
            ],
        }
