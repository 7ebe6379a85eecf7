"""A VDA 5050 order for a planned route: what a fleet manager sends a vehicle.

The route's nodes become the order's nodes (``sequenceId`` 0, 2, 4, …, each with its position on the map)
and its edges the edges between them (1, 3, 5, …, named by our edge, with the track's length; in 2.x with
their end nodes, which 3.0 leaves to the sequence); the first
``released`` nodes and the edges between them are the base (``released: true``), the rest the horizon.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from ..maps.model import TopoMap
from ..planning.routes import Route

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

__all__ = ["route_order", "order_message", "iso_now", "PROTOCOL_VERSIONS"]

#: The protocol version written in a message's ``version`` for each release.
PROTOCOL_VERSIONS = {"2.0": "2.0.0", "2.1": "2.1.0", "3.0": "3.0.0"}


def iso_now() -> str:
    """Now, UTC, as the ISO 8601 timestamp a VDA 5050 header carries (milliseconds, ``Z``)."""
    return datetime.now(UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def route_order(
    m: TopoMap,
    route: Route,
    *,
    version: str = "2.1",
    manufacturer: str = "topotrack",
    serial: str = "asuro-1",
    order_id: str | None = None,
    update_id: int = 0,
    released: int | None = None,
    header_id: int = 0,
    map_id: str | None = None,
    deviation_m: float = 0.1,
    timestamp: str | None = None,
) -> dict[str, Any]:
    """The order that drives ``route`` on ``m``.

    ``released``: how many nodes form the base (default all; at least 1); ``deviation_m``: each node's
    allowed deviation [m]; ``map_id``: the nodes' ``mapId`` (default the map's name)."""
    nodes = list(route.nodes)
    base = len(nodes) if released is None else released
    if not 1 <= base <= len(nodes):
        raise ValueError(f"released must be 1 to {len(nodes)} (the route's nodes) [got {released}]")
    return order_message(
        m,
        nodes,
        list(route.edges),
        base,
        version=version,
        header_id=header_id,
        timestamp=timestamp or iso_now(),
        manufacturer=manufacturer,
        serial=serial,
        order_id=order_id or f"{m.name}:{nodes[0]}-{nodes[-1]}",
        update_id=update_id,
        map_id=map_id,
        deviation_m=deviation_m,
    )


def order_message(
    m: TopoMap,
    nodes: list[str],
    edges: list,
    released: int,
    *,
    version: str,
    header_id: int,
    timestamp: str,
    manufacturer: str,
    serial: str,
    order_id: str,
    update_id: int,
    first_seq: int = 0,
    map_id: str | None = None,
    deviation_m: float = 0.1,
) -> dict[str, Any]:
    """An order (or an update) over ``nodes`` and the ``edges`` (RouteEdges) between them, the first
    ``released`` nodes and the edges between them the base; sequence ids from ``first_seq`` (even)."""
    from ..maps.track import track_network

    if version not in PROTOCOL_VERSIONS:
        raise ValueError(f"VDA 5050 version {version!r}: choose from {', '.join(PROTOCOL_VERSIONS)}")
    deviation: dict[str, Any] = (
        {"allowedDeviationXy": deviation_m}
        if version == "2.0"
        else (
            {"allowedDeviationXY": deviation_m}
            if version == "2.1"
            else {"allowedDeviationXY": {"a": deviation_m, "b": deviation_m, "theta": 0.0}}
        )
    )  # 3.0: an ellipse
    mid = map_id or m.name
    out_nodes = []
    for k, name in enumerate(nodes):
        node = m.node(name)
        out_nodes.append(
            {
                "nodeId": name,
                "sequenceId": first_seq + 2 * k,
                "released": k < released,
                "nodePosition": {"x": node.x, "y": node.y, "mapId": mid, **deviation},
                "actions": [],
            }
        )
    net = track_network(m)
    out_edges = []
    for k, e in enumerate(edges):
        ends = {} if version == "3.0" else {"startNodeId": nodes[k], "endNodeId": nodes[k + 1]}
        out_edges.append(
            {
                "edgeId": e.id,
                "sequenceId": first_seq + 2 * k + 1,
                "released": k + 1 < released,
                **ends,
                "length": round(net[e.id].length_m, 6),
                "actions": [],
            }
        )
    return {
        "headerId": header_id,
        "timestamp": timestamp,
        "version": PROTOCOL_VERSIONS[version],
        "manufacturer": manufacturer,
        "serialNumber": serial,
        "orderId": order_id,
        "orderUpdateId": update_id,
        "nodes": out_nodes,
        "edges": out_edges,
    }
