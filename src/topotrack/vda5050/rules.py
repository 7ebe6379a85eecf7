"""What the VDA 5050 specification asks of a message beyond its schema, and of an order on a map.

- **sequence numbering**: an order's nodes and edges interleave — node, edge, node, … — with
  ``sequenceId`` counting up by one from an even first node (nodes even, edges odd);
- **a path**: one edge fewer than nodes, edge *k* running from node *k* to node *k* + 1 (3.0's edges name no
  end nodes: they join their neighbours in the sequence; one that names them is held to them);
- **base before horizon**: the released nodes and edges are a prefix of that sequence, ending on a node,
  with at least the first node released;
- **unique action ids** within a message;
- a header's **timestamp** in ISO 8601 (RFC 3339: date, ``T``, time, zone) and a **version**
  ``major.minor.patch`` of the release checked against;
- 2.0's instantActions schema spells an action's type ``actionName`` where the 2.0 text and every other
  schema say ``actionType``: an action with ``actionType`` only is noted, not refused;
- **on a map** (:func:`map_problems`): every node and edge exists, each edge joins its two nodes (in a
  direction the map allows), and a node's position is its map node's within its allowed deviation (3.0:
  the ellipse ``{a, b, theta}``).

Each rule gives ``(level, path, message)`` problems, level ``error`` or ``warning``.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..maps.model import TopoMap

__all__ = ["RFC3339", "protocol_problems", "map_problems", "topic_of"]

#: An RFC 3339 date-time (ISO 8601's profile the specification's examples use).
RFC3339 = re.compile(r"^\d{4}-\d{2}-\d{2}[Tt]\d{2}:\d{2}:\d{2}(\.\d+)?([Zz]|[+-]\d{2}:\d{2})$")


def topic_of(msg: Any) -> str | None:
    """Which message ``msg`` is, by the fields only it has (``None``: none of them)."""
    if not isinstance(msg, dict):
        return None
    if "nodeStates" in msg or "actionStates" in msg or "batteryState" in msg or "powerSupply" in msg:
        return "state"
    if "responses" in msg:
        return "responses"
    if "nodes" in msg or "edges" in msg or "orderUpdateId" in msg and "lastNodeId" not in msg:
        return "order"
    if "connectionState" in msg:
        return "connection"
    if "actions" in msg:
        return "instantActions"
    if "agvPosition" in msg or "mobileRobotPosition" in msg or "velocity" in msg or "referenceStateHeaderId" in msg:
        return "visualization"
    return None


def _header(msg: dict[str, Any], version: str) -> list[tuple[str, str, str]]:
    out = []
    t = msg.get("timestamp")
    if isinstance(t, str) and not RFC3339.match(t):
        out.append(("error", "timestamp", f"{t!r} is not an ISO 8601 date-time (e.g. 2026-12-24T10:00:00.000Z)"))
    ver = msg.get("version")
    if isinstance(ver, str):
        if not re.fullmatch(r"\d+\.\d+\.\d+", ver):
            out.append(("error", "version", f"{ver!r} is not major.minor.patch"))
        elif ver.split(".")[:2] != version.split(".")[:2]:
            out.append(("warning", "version", f"{ver!r} checked against release {version}"))
    return out


def _actions(msg: dict[str, Any]) -> list[dict[str, Any]]:
    found = []
    for key in ("nodes", "edges"):
        for x in msg.get(key) or [] if isinstance(msg.get(key), list) else []:
            if isinstance(x, dict) and isinstance(x.get("actions"), list):
                found += [a for a in x["actions"] if isinstance(a, dict)]
    if isinstance(msg.get("actions"), list):
        found += [a for a in msg["actions"] if isinstance(a, dict)]
    return found


def _order(msg: dict[str, Any], version: str) -> list[tuple[str, str, str]]:
    nodes = [x for x in msg.get("nodes") or [] if isinstance(x, dict)] if isinstance(msg.get("nodes"), list) else []
    edges = [x for x in msg.get("edges") or [] if isinstance(x, dict)] if isinstance(msg.get("edges"), list) else []
    out: list[tuple[str, str, str]] = []
    if not nodes:
        return [("error", "nodes", "an order needs at least one node")]
    if len(edges) != len(nodes) - 1:
        out.append(
            (
                "error",
                "edges",
                f"{len(edges)} edge(s) for {len(nodes)} node(s): an order is a path, one edge fewer than nodes",
            )
        )
    seq = [x for pair in zip(nodes, edges + [None]) for x in pair if x is not None]
    first = nodes[0].get("sequenceId")
    if isinstance(first, int) and first % 2:
        out.append(("error", "nodes[0].sequenceId", f"{first} is odd: nodes take even sequence ids, edges odd"))
    for k, x in enumerate(seq):
        where = f"{'nodes' if k % 2 == 0 else 'edges'}[{k // 2}].sequenceId"
        want = first + k if isinstance(first, int) else None
        if want is not None and x.get("sequenceId") != want:
            out.append(
                (
                    "error",
                    where,
                    f"{x.get('sequenceId')!r} breaks the sequence (node, edge, node, … counting up "
                    f"by one from {first}): expected {want}",
                )
            )
    named = not version.startswith("3.")  # 3.0's edges join their neighbours in the sequence, unnamed
    for k, e in enumerate(edges[: len(nodes) - 1]):
        a, b = nodes[k].get("nodeId"), nodes[k + 1].get("nodeId")
        if (named or "startNodeId" in e or "endNodeId" in e) and (e.get("startNodeId"), e.get("endNodeId")) != (a, b):
            out.append(
                (
                    "error",
                    f"edges[{k}]",
                    f"runs {e.get('startNodeId')!r} → {e.get('endNodeId')!r}, not between its nodes {a!r} → {b!r}",
                )
            )
    released = [x.get("released") for x in seq]
    if released and released[0] is not True:
        out.append(("error", "nodes[0].released", "the first node must be released (the base starts there)"))
    horizon = next((k for k, r in enumerate(released) if r is not True), len(released))
    if any(r is True for r in released[horizon:]):
        k = next(k for k in range(horizon, len(released)) if released[k] is True)
        out.append(
            (
                "error",
                f"{'nodes' if k % 2 == 0 else 'edges'}[{k // 2}].released",
                "released after the horizon began: the base must come first",
            )
        )
    elif 0 < horizon < len(released) and horizon % 2 == 0:
        out.append(
            ("error", f"edges[{(horizon - 1) // 2}].released", "the base ends on an edge: it must end on a node")
        )
    return out


def protocol_problems(msg: Any, topic: str, version: str) -> list[tuple[str, str, str]]:
    """The rules a ``topic`` message of release ``version`` breaks that its schema cannot say."""
    if not isinstance(msg, dict):
        return []
    out = _header(msg, version)
    ids = [a.get("actionId") for a in _actions(msg) if isinstance(a.get("actionId"), str)]
    for a in sorted({x for x in ids if ids.count(x) > 1}):
        out.append(("error", "actions", f"actionId {a!r} is used {ids.count(a)} times: action ids are unique"))
    if topic == "order":
        out += _order(msg, version)
    if topic == "instantActions" and version.startswith("2.0"):
        for k, a in enumerate(msg.get("actions") if isinstance(msg.get("actions"), list) else []):
            if isinstance(a, dict) and "actionType" in a and "actionName" not in a:
                out.append(
                    (
                        "warning",
                        f"actions[{k}]",
                        "2.0's instantActions schema names the field actionName; the "
                        "2.0 text and order schema say actionType (sent as is)",
                    )
                )
    return out


def _beyond(dx: float, dy: float, dev: Any) -> str:
    """How a node's offset (dx, dy) [m] from its map node exceeds its allowed deviation (empty: within): a
    radius (2.x) or 3.0's ellipse ``{a, b, theta}`` (semi-axes [m], turned by theta [rad])."""
    if isinstance(dev, (int, float)) and not isinstance(dev, bool):
        return f"{float(dev):g} m" if math.hypot(dx, dy) > max(float(dev), 1e-6) else ""
    if isinstance(dev, dict) and all(isinstance(dev.get(k), (int, float)) for k in ("a", "b", "theta")):
        c, s_ = math.cos(dev["theta"]), math.sin(dev["theta"])
        u, v = c * dx + s_ * dy, -s_ * dx + c * dy
        a, b = max(float(dev["a"]), 1e-6), max(float(dev["b"]), 1e-6)
        return f"ellipse a {dev['a']:g} m, b {dev['b']:g} m" if (u / a) ** 2 + (v / b) ** 2 > 1.0 + 1e-9 else ""
    return ""


def map_problems(order: dict[str, Any], m: TopoMap) -> list[tuple[str, str, str]]:
    """Where an order does not fit the map ``m``: unknown nodes or edges, an edge not joining its nodes (or
    driven against a one-way edge), a node away from its map node by more than its allowed deviation."""
    out: list[tuple[str, str, str]] = []
    names = {n.name for n in m.nodes}
    for k, x in enumerate(order.get("nodes") or []):
        if not isinstance(x, dict):
            continue
        nid = x.get("nodeId")
        if nid not in names:
            out.append(("error", f"nodes[{k}].nodeId", f"{nid!r} is not a node of the map {m.name!r}"))
            continue
        pos = x.get("nodePosition")
        if isinstance(pos, dict) and all(isinstance(pos.get(c), (int, float)) for c in ("x", "y")):
            node = m.node(nid)
            dev = pos.get("allowedDeviationXY", pos.get("allowedDeviationXy", 0.0))
            dx, dy = float(pos["x"]) - node.x, float(pos["y"]) - node.y
            beyond = _beyond(dx, dy, dev)
            if beyond:
                out.append(
                    (
                        "error",
                        f"nodes[{k}].nodePosition",
                        f"{math.hypot(dx, dy):.3f} m from the map's {nid!r}, beyond the allowed {beyond}",
                    )
                )
    ids = {e.id for e in m.edges}
    seq = [x.get("nodeId") if isinstance(x, dict) else None for x in order.get("nodes") or []]
    for k, e in enumerate(order.get("edges") or []):
        if not isinstance(e, dict):
            continue
        # an edge that names no end nodes (3.0) joins its neighbours in the order's sequence
        a = e.get("startNodeId", seq[k] if k < len(seq) else None)
        b = e.get("endNodeId", seq[k + 1] if k + 1 < len(seq) else None)
        eid = e.get("edgeId")
        if eid not in ids:
            out.append(("error", f"edges[{k}].edgeId", f"{eid!r} is not an edge of the map {m.name!r}"))
            continue
        edge = m.edge(eid)
        if (a, b) == (edge.start, edge.end):
            continue
        if (a, b) == (edge.end, edge.start):
            if edge.backward_weight is None:
                out.append(("error", f"edges[{k}]", f"drives the one-way edge {eid!r} backwards ({a!r} → {b!r})"))
            continue
        out.append(("error", f"edges[{k}]", f"{eid!r} joins {edge.start!r} and {edge.end!r}, not {a!r} → {b!r}"))
    return out
