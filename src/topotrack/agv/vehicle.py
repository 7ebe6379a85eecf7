"""One simulated VDA 5050 vehicle: it takes orders and instant actions, drives the base of its order on the
simulator (a World advanced in windows) and keeps the state it reports — no network here (:mod:`.link`).

- **An order** is checked against the protocol and the map (:func:`~topotrack.vda5050.lint.lint`); a new
  order must start where the vehicle stands (its last node) and is refused while it drives another; an
  update (same ``orderId``, higher ``orderUpdateId``) must start at the current base's last node and is
  driven from there once the vehicle reaches it; a repeated update is ignored, an older one refused.
  A refused message changes nothing but the ``errors`` it adds (``validationError``, ``orderError``,
  ``orderUpdateError``, with the message's references) — the vehicle never drives something else.
- **Driving**: the released nodes and edges (the base) as one stretch from the last node; each node passed
  (the track's arc length of the node reached, within :data:`PASS_M`) leaves ``nodeStates`` with the
  edge before it and becomes ``lastNodeId``; at the base's end the vehicle stops and asks for more
  (``newBaseRequest``) if a horizon is left. A run that ends otherwise (lost line, stall, bump) is a
  FATAL ``navigationError``.
- **Instant actions**: ``startPause`` / ``stopPause`` hold and release the simulation, ``cancelOrder``
  stops the vehicle at the next node and clears the order's node and edge states, ``stateRequest``
  asks for a state now; any other instant action, and every action of an order's nodes and edges, is
  reported FAILED (the simulated robot carries nothing out).

Releases 2.0, 2.1 and 3.0 (``version``): an edge is driven from the node before it in the order's
sequence (2.x also names it, and the check holds the two equal); 3.0 reports instant actions apart
(``instantActionStates``) and calls an action's result ``actionResult``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

from ..maps.model import TopoMap
from ..planning.routes import RouteEdge
from ..vda5050.lint import lint

__all__ = ["Vehicle", "PASS_M", "INSTANT_ACTIONS"]

#: The instant actions the vehicle carries out (others are refused with a FAILED action state).
INSTANT_ACTIONS = ("cancelOrder", "startPause", "stopPause", "stateRequest")

#: A node is passed when the robot's progress along the track is within this of the node's [m].
PASS_M = 0.02


@dataclass
class _Drive:
    """A base being driven: its World, the track's arc length of each node after the first, and the
    order's node and edge dicts still ahead."""

    world: Any
    node_s: list[float]
    nodes: list[dict[str, Any]]
    edges: list[dict[str, Any]]
    stop_after: int | None = None  # cancelOrder: stop once this many nodes are passed


class Vehicle:
    """A VDA 5050 vehicle on map ``m`` standing at node ``home`` (see the module's doc)."""

    def __init__(
        self, m: TopoMap, driver, home: str, *, serial: str, manufacturer: str, version: str, seed: int, faults: str
    ) -> None:
        self.map, self.driver, self.serial, self.manufacturer, self.version = m, driver, serial, manufacturer, version
        self.seed, self.faults = seed, faults
        node = m.node(home)
        self.pose = (node.x, node.y, 0.0)  # on the line: its heading is the first stretch's own
        self.node, self.node_seq, self.arrival = home, 0, None
        self.order_id, self.update_id = "", 0
        self.node_states: list[dict[str, Any]] = []
        self.edge_states: list[dict[str, Any]] = []
        self.action_states: list[dict[str, Any]] = []  # the order's nodes' and edges' actions
        self.instant_states: list[dict[str, Any]] = []  # the instant actions received
        self.errors: list[dict[str, Any]] = []
        self.header_ids: dict[str, int] = {}
        self.paused = self.new_base_request = False
        self.velocity = (0.0, 0.0)
        self.distance_since_node_m = 0.0
        self._drive: _Drive | None = None
        self._pending: list[tuple[list[dict[str, Any]], list[dict[str, Any]]]] = []
        self.started_at: float | None = None  # wall time of the first window of the last base driven

    @property
    def driving(self) -> bool:
        return self._drive is not None and not self.paused

    @property
    def result_key(self) -> str:
        """Where an action state says why it ended: 2.x ``resultDescription``, 3.0 ``actionResult``."""
        return "actionResult" if self.version.startswith("3.") else "resultDescription"

    def _reversed(self, edge_id: str, from_node: str) -> bool:
        """Is the map's edge ``edge_id`` driven end → start when entered from ``from_node``?"""
        return self.map.edge(edge_id).start != from_node

    # -- messages in --------------------------------------------------------------------------------
    def _error(self, kind: str, text: str, msg: dict[str, Any], level: str = "WARNING") -> None:
        refs = [
            {"referenceKey": k, "referenceValue": str(msg[k])}
            for k in ("headerId", "orderId", "orderUpdateId")
            if isinstance(msg, dict) and k in msg
        ]
        self.errors.append(
            {"errorType": kind, "errorLevel": level, "errorDescription": text[:500], "errorReferences": refs}
        )

    def on_order(self, msg: Any) -> bool:
        """Take an order (or an update); returns whether it was accepted."""
        _, _, found = lint(msg, topic="order", version=self.version, m=self.map)
        bad = [f for f in found if f.level == "error"]
        if bad:
            self._error("validationError", "; ".join(f"{f.path}: {f.message}" for f in bad[:5]), msg)
            return False
        nodes, edges = msg["nodes"], msg["edges"]
        if msg["orderId"] == self.order_id:
            return self._update(msg, nodes, edges)
        if self._drive is not None or self._pending:
            self._error("orderError", f"order {msg['orderId']!r} while driving order {self.order_id!r}", msg)
            return False
        if nodes[0]["nodeId"] != self.node:
            self._error(
                "orderError", f"the order starts at {nodes[0]['nodeId']!r}; the vehicle is at {self.node!r}", msg
            )
            return False
        self.order_id, self.update_id = msg["orderId"], msg["orderUpdateId"]
        self.errors = [e for e in self.errors if e["errorLevel"] == "FATAL"]
        self.node_seq = nodes[0]["sequenceId"]
        self.node_states = [self._node_state(n) for n in nodes[1:]]
        self.edge_states = [self._edge_state(e) for e in edges]
        self.action_states = [
            {"actionId": a["actionId"], "actionType": a["actionType"], "actionStatus": "WAITING"}
            for x in nodes + edges
            for a in x.get("actions", [])
        ]
        self._queue_base(nodes, edges)
        return True

    def _update(self, msg: dict[str, Any], nodes: list, edges: list) -> bool:
        if msg["orderUpdateId"] == self.update_id:
            return True  # a repeat: nothing to do
        if msg["orderUpdateId"] < self.update_id:
            self._error("orderUpdateError", f"update {msg['orderUpdateId']} is older than {self.update_id}", msg)
            return False
        base_end = self._base_end()
        if (nodes[0]["nodeId"], nodes[0]["sequenceId"]) != base_end:
            self._error(
                "orderUpdateError",
                f"the update starts at {nodes[0]['nodeId']!r} (sequence "
                f"{nodes[0]['sequenceId']}); the base ends at {base_end[0]!r} "
                f"(sequence {base_end[1]})",
                msg,
            )
            return False
        self.update_id = msg["orderUpdateId"]
        # the base still ahead stays; the horizon is replaced by the update's nodes and edges
        self.node_states = [n for n in self.node_states if n["released"]] + [self._node_state(n) for n in nodes[1:]]
        self.edge_states = [e for e in self.edge_states if e["released"]] + [self._edge_state(e) for e in edges]
        self.new_base_request = False
        self._queue_base(nodes, edges)
        return True

    def _base_end(self) -> tuple[str, int]:
        """The last released node of the order (where an update must start)."""
        released = [n for n in self.node_states if n["released"]]
        if released:
            return released[-1]["nodeId"], released[-1]["sequenceId"]
        return self.node, self.node_seq

    @staticmethod
    def _node_state(n: dict[str, Any]) -> dict[str, Any]:
        out = {"nodeId": n["nodeId"], "sequenceId": n["sequenceId"], "released": n["released"]}
        if "nodePosition" in n:
            p = n["nodePosition"]
            out["nodePosition"] = {"x": p["x"], "y": p["y"], "mapId": p["mapId"], "theta": p.get("theta", 0.0)}
        return out

    @staticmethod
    def _edge_state(e: dict[str, Any]) -> dict[str, Any]:
        return {"edgeId": e["edgeId"], "sequenceId": e["sequenceId"], "released": e["released"]}

    def _queue_base(self, nodes: list, edges: list) -> None:
        k = next((i for i, n in enumerate(nodes) if not n["released"]), len(nodes))
        if k > 1:
            self._pending.append((nodes[:k], edges[: k - 1]))
        self.new_base_request = False

    def on_instant_actions(self, msg: Any) -> bool:
        """Carry out an instantActions message; returns whether a state should be sent now."""
        checked = msg
        if self.version == "2.0" and isinstance(msg, dict) and isinstance(msg.get("actions"), list):
            # 2.0's schema names it actionName, its text actionType: either is taken
            checked = dict(
                msg,
                actions=[
                    dict(a, actionName=a["actionType"])
                    if isinstance(a, dict) and "actionType" in a and "actionName" not in a
                    else a
                    for a in msg["actions"]
                ],
            )
        _, _, found = lint(checked, topic="instantActions", version=self.version)
        bad = [f for f in found if f.level == "error"]
        if bad:
            self._error("validationError", "; ".join(f"{f.path}: {f.message}" for f in bad[:5]), msg)
            return True
        for a in msg["actions"]:
            kind = a.get("actionType", a.get("actionName"))
            status = "FINISHED"
            if kind == "startPause":
                self.paused = True
            elif kind == "stopPause":
                self.paused = False
            elif kind == "cancelOrder":
                status = self._cancel()
            elif kind not in INSTANT_ACTIONS:
                status = "FAILED"
            self.instant_states.append(
                {"actionId": a["actionId"], "actionType": kind, "actionStatus": status}
                | ({self.result_key: "not an action this vehicle carries out"} if status == "FAILED" else {})
            )
        return True

    def _cancel(self) -> str:
        self._pending.clear()
        self.node_states, self.edge_states = [], []
        self.new_base_request = False
        for a in self.action_states:
            if a["actionStatus"] == "WAITING":
                a["actionStatus"] = "FAILED"
        if self._drive is not None:
            self._drive.stop_after = 1
            return "RUNNING"
        return "FINISHED"

    # -- driving ---------------------------------------------------------------------------------------
    def _start(self) -> None:
        nodes, edges = self._pending.pop(0)
        route_edges = [RouteEdge(e["edgeId"], self._reversed(e["edgeId"], n["nodeId"])) for n, e in zip(nodes, edges)]
        sp = self.driver.stretch(nodes[0]["nodeId"], route_edges, self.arrival)
        if self.arrival is None:  # placed on the line at its home, facing along the first edge
            self.pose = tuple(float(v) for v in sp.plan.start_pose)
        world = self.driver.world(sp, self.seed, self.pose, self.faults)
        self._drive = _Drive(world, list(sp.node_s[1:]), list(nodes[1:]), list(edges))
        self.started_at = time.perf_counter()

    def advance(self, dt_s: float) -> list[str]:
        """Simulate ``dt_s`` more seconds (nothing while paused); returns the events: ``node`` (one passed),
        ``done`` (the base driven), ``failed``."""
        if self._drive is None and self._pending:
            self._start()
        d = self._drive
        if d is None or self.paused:
            self.velocity = (0.0, 0.0)
            return []
        before = self.pose
        d.world.advance(d.world.t_s + dt_s)
        st = d.world.state
        self.pose = (float(st["x_m"][0]), float(st["y_m"][0]), float(st["theta_rad"][0]))
        step = math.hypot(self.pose[0] - before[0], self.pose[1] - before[1])
        self.velocity = (step / dt_s, (self.pose[2] - before[2]) / dt_s)
        self.distance_since_node_m += step
        events = []
        progress = float(st["progress_m"][0])
        while d.node_s and progress >= d.node_s[0] - PASS_M:
            self._pass(d)
            events.append("node")
            if d.stop_after is not None:
                d.stop_after -= 1
        if d.stop_after == 0 or d.world.done:
            events += self._finish(d, str(st["outcome"][0]))
        return events

    def _pass(self, d: _Drive) -> None:
        d.node_s.pop(0)
        node, edge = d.nodes.pop(0), d.edges.pop(0)
        self.arrival = RouteEdge(edge["edgeId"], self._reversed(edge["edgeId"], self.node))
        self.node, self.node_seq = node["nodeId"], node["sequenceId"]
        self.node_states = [n for n in self.node_states if n["sequenceId"] != node["sequenceId"]]
        self.edge_states = [e for e in self.edge_states if e["sequenceId"] != edge["sequenceId"]]
        self.distance_since_node_m = 0.0
        for a in self.action_states:
            if a["actionStatus"] == "WAITING" and any(
                x["actionId"] == a["actionId"] for x in node.get("actions", []) + edge.get("actions", [])
            ):
                a.update(actionStatus="FAILED", **{self.result_key: "the simulated vehicle carries out no actions"})

    def _finish(self, d: _Drive, outcome: str) -> list[str]:
        self._drive = None
        self.velocity = (0.0, 0.0)
        if d.stop_after == 0:
            for a in self.instant_states:
                if a["actionType"] == "cancelOrder" and a["actionStatus"] == "RUNNING":
                    a["actionStatus"] = "FINISHED"
            return ["done"]
        if outcome != "done" or d.node_s:
            self._pending.clear()
            self.errors.append(
                {
                    "errorType": "navigationError",
                    "errorLevel": "FATAL",
                    "errorDescription": f"the run ended {outcome} before node "
                    f"{d.nodes[0]['nodeId'] if d.nodes else self.node!r}",
                    "errorReferences": [{"referenceKey": "orderId", "referenceValue": self.order_id}],
                }
            )
            return ["failed"]
        if not self._pending and any(not n["released"] for n in self.node_states):
            self.new_base_request = True
        return ["done"]
