"""The messages a simulated VDA 5050 vehicle publishes, built from its state: ``state``, ``visualization``,
``connection`` and ``factsheet`` (from the robot profile: a line-guided differential drive, its speed and
size). Each validates against the official schema of its release (the test suite checks every one sent)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..vda5050.orders import PROTOCOL_VERSIONS, iso_now
from .vehicle import INSTANT_ACTIONS

if TYPE_CHECKING:
    from ..robot import RobotProfile
    from .vehicle import Vehicle

__all__ = ["header", "state_message", "visualization_message", "connection_message", "factsheet_message"]

def header(v: Vehicle, topic: str) -> dict[str, Any]:
    """A message header; ``headerId`` counts per topic from 0."""
    k = v.header_ids.get(topic, 0)
    v.header_ids[topic] = k + 1
    return {"headerId": k, "timestamp": iso_now(), "version": PROTOCOL_VERSIONS[v.version],
            "manufacturer": v.manufacturer, "serialNumber": v.serial}


def _position(v: Vehicle) -> dict[str, Any]:
    x, y, th = v.pose
    return {"x": x, "y": y, "theta": th, "mapId": v.map.name, "positionInitialized": True}


def state_message(v: Vehicle) -> dict[str, Any]:
    msg = header(v, "state") | {
        "orderId": v.order_id, "orderUpdateId": v.update_id, "lastNodeId": v.node, "lastNodeSequenceId": v.node_seq,
        "nodeStates": [dict(n) for n in v.node_states], "edgeStates": [dict(e) for e in v.edge_states],
        "driving": v.driving, "paused": v.paused, "newBaseRequest": v.new_base_request,
        "distanceSinceLastNode": round(v.distance_since_node_m, 6), "operatingMode": "AUTOMATIC",
        "agvPosition": _position(v), "velocity": {"vx": v.velocity[0], "vy": 0.0, "omega": v.velocity[1]},
        "loads": [], "actionStates": [dict(a) for a in v.action_states],
        "batteryState": {"batteryCharge": 100.0, "charging": False}, "errors": [dict(e) for e in v.errors],
        "information": [], "safetyState": {"eStop": "NONE", "fieldViolation": False}}
    if v.version == "2.1":
        msg["maps"] = [{"mapId": v.map.name, "mapVersion": "1", "mapStatus": "ENABLED"}]
    return msg


def visualization_message(v: Vehicle) -> dict[str, Any]:
    return header(v, "visualization") | {"agvPosition": _position(v),
                                         "velocity": {"vx": v.velocity[0], "vy": 0.0, "omega": v.velocity[1]}}


def connection_message(v: Vehicle, state: str) -> dict[str, Any]:
    """``state``: ONLINE, OFFLINE or CONNECTIONBROKEN (the last will)."""
    return header(v, "connection") | {"connectionState": state}


def factsheet_message(v: Vehicle, profile: RobotProfile) -> dict[str, Any]:
    """What the vehicle is: a physically line-guided differential drive, from its profile."""
    body = profile.body.radius_m * 2 if profile.body is not None else profile.wheel_base_m
    limits = {"maxStringLens": {}, "maxArrayLens": {},
              "timing": {"minOrderInterval": 0.1, "minStateInterval": 0.1, "defaultStateInterval": 1.0,
                         "visualizationInterval": 0.2}}
    actions = [{"actionType": a, "actionScopes": ["INSTANT"]} for a in INSTANT_ACTIONS]
    return header(v, "factsheet") | {
        "typeSpecification": {"seriesName": profile.name, "seriesDescription": profile.description or profile.name,
                              "agvKinematic": "DIFF", "agvClass": "CARRIER", "maxLoadMass": 0.0,
                              "localizationTypes": ["SPOT"], "navigationTypes": ["PHYSICAL_LINE_GUIDED"]},
        "physicalParameters": {"speedMin": 0.0, "speedMax": profile.max_speed_m_s, "accelerationMax": 1.0,
                               "decelerationMax": 1.0, "heightMax": 0.05, "width": body, "length": body},
        "protocolLimits": limits,
        "protocolFeatures": {"optionalParameters": [], "agvActions": actions},
        "agvGeometry": {}, "loadSpecification": {}}
