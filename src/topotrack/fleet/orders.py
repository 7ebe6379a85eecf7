"""The fleet's reservations as VDA 5050 orders: what topotrack's traffic control would send real vehicles.

Each trip of a robot (to a job's pickup, its drop, home or aside) is one order. Every stretch the traffic
control grants the robot on that trip becomes the order's base — the nodes and edges reserved for it,
``released: true`` — and the rest of its route to the trip's target the horizon (``released: false``):
the first grant is the order (``orderUpdateId`` 0), each next one an update starting at the last base
node with its ``sequenceId``, as the specification stitches them. A vehicle that follows its orders drives
exactly the stretches the traffic control granted, no further, so a VDA 5050 fleet of real robots (or
``topotrack agv``'s simulated ones) can stand in for the simulator's, and a fleet manager that grants the
same way can stand in for ours.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime, timedelta
from typing import Any

from ..maps.model import TopoMap
from ..vda5050.orders import order_message

__all__ = ["OrderLog", "SHIFT_EPOCH"]

#: The wall-clock time a shift's t = 0 s is written as (a shift is simulated time; orders carry a timestamp).
SHIFT_EPOCH = datetime(2026, 1, 1, tzinfo=UTC)


@dataclass
class _Trip:
    order_id: str
    update_id: int
    last_node: str
    last_seq: int


@dataclass
class OrderLog:
    """Every order and update the traffic control issued, in the order issued (``messages``)."""

    m: TopoMap
    version: str = "2.1"
    manufacturer: str = "topotrack"
    serial_prefix: str = "asuro-"
    #: the wall time of t = 0 s in the messages' timestamps (a simulated shift's: :data:`SHIFT_EPOCH`)
    epoch: datetime = SHIFT_EPOCH
    messages: list[dict[str, Any]] = field(default_factory=list)
    _trips: dict[int, _Trip] = field(default_factory=dict)
    _count: dict[int, int] = field(default_factory=dict)
    _headers: dict[int, int] = field(default_factory=dict)

    def trip_of(self, robot: int) -> str | None:
        """The ``orderId`` of the robot's current trip (``None``: between trips)."""
        trip = self._trips.get(robot)
        return None if trip is None else trip.order_id

    def end_trip(self, robot: int) -> None:
        """The robot reached its trip's target (or was sent elsewhere): its next grant starts a new order."""
        self._trips.pop(robot, None)

    def grant(
        self,
        robot: int,
        t_s: float,
        start: str,
        base: list,
        base_nodes: list[str],
        horizon: list,
        horizon_nodes: list[str],
        purpose: str,
    ) -> dict[str, Any]:
        """Record the grant of ``base`` (RouteEdges, reaching ``base_nodes``) from ``start`` with ``horizon`` (the
        rest of the route, reaching ``horizon_nodes``); returns the message."""
        trip = self._trips.get(robot)
        if trip is None or trip.last_node != start:
            k = self._count.get(robot, 0)
            self._count[robot] = k + 1
            trip = _Trip(f"{self.serial_prefix}{robot + 1}-{k}-{purpose}", 0, start, 0)
            self._trips[robot] = trip
            first_seq = 0
        else:
            trip.update_id += 1
            first_seq = trip.last_seq
        nodes = [start] + list(base_nodes) + list(horizon_nodes)
        edges = list(base) + list(horizon)
        released_nodes = 1 + len(base_nodes)
        msg = self._message(robot, t_s, trip, nodes, edges, released_nodes, first_seq)
        trip.last_node, trip.last_seq = nodes[released_nodes - 1], first_seq + 2 * (released_nodes - 1)
        self.messages.append(msg)
        return msg

    def _message(
        self, robot: int, t_s: float, trip: _Trip, nodes: list[str], edges: list, released: int, first_seq: int
    ) -> dict[str, Any]:
        h = self._headers.get(robot, 0)
        self._headers[robot] = h + 1
        stamp = (self.epoch + timedelta(seconds=t_s)).isoformat(timespec="milliseconds").replace("+00:00", "Z")
        return order_message(
            self.m,
            nodes,
            edges,
            released,
            version=self.version,
            header_id=h,
            timestamp=stamp,
            manufacturer=self.manufacturer,
            serial=f"{self.serial_prefix}{robot + 1}",
            order_id=trip.order_id,
            update_id=trip.update_id,
            first_seq=first_seq,
        )
