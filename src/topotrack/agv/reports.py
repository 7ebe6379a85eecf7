"""The messages a simulated VDA 5050 vehicle publishes, built from its state: ``state``, ``visualization``,
``connection`` and ``factsheet`` (from the robot profile: a line-guided differential drive, its speed and
size). Each validates against the official schema of its release, 2.0, 2.1 or 3.0 (the test suite checks
every one sent)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..kinematics import wrap_angle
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
    return {
        "headerId": k,
        "timestamp": iso_now(),
        "version": PROTOCOL_VERSIONS[v.version],
        "manufacturer": v.manufacturer,
        "serialNumber": v.serial,
    }


def _v3(v: Vehicle) -> bool:
    return v.version.startswith("3.")


def _position(v: Vehicle) -> dict[str, Any]:
    """The robot's pose: 2.x ``agvPosition``, 3.0 ``mobileRobotPosition`` (theta within ±π)."""
    x, y, th = v.pose
    if _v3(v):
        return {
            "mobileRobotPosition": {"x": x, "y": y, "theta": wrap_angle(th), "mapId": v.map.name, "localized": True}
        }
    return {"agvPosition": {"x": x, "y": y, "theta": th, "mapId": v.map.name, "positionInitialized": True}}


def _velocity(v: Vehicle) -> dict[str, Any]:
    return {"velocity": {"vx": v.velocity[0], "vy": 0.0, "omega": v.velocity[1]}}


def _state_v3(v: Vehicle) -> dict[str, Any]:
    return header(v, "state") | {
        "maps": [{"mapId": v.map.name, "mapVersion": "1", "mapStatus": "ENABLED"}],
        "orderId": v.order_id,
        "orderUpdateId": v.update_id,
        "lastNodeId": v.node,
        "lastNodeSequenceId": v.node_seq,
        "nodeStates": [dict(n) for n in v.node_states],
        "edgeStates": [dict(e) for e in v.edge_states],
        **_position(v),
        **_velocity(v),
        "loads": [],
        "driving": v.driving,
        "paused": v.paused,
        "newBaseRequest": v.new_base_request,
        "distanceSinceLastNode": round(v.distance_since_node_m, 6),
        "actionStates": [dict(a) for a in v.action_states],
        "instantActionStates": [dict(a) for a in v.instant_states],
        "powerSupply": {"stateOfCharge": 100.0, "charging": False},
        "operatingMode": "AUTOMATIC",
        "errors": [dict(e) for e in v.errors],
        "information": [],
        "safetyState": {"activeEmergencyStop": "NONE", "fieldViolation": False},
    }


def state_message(v: Vehicle) -> dict[str, Any]:
    if _v3(v):
        return _state_v3(v)
    msg = header(v, "state") | {
        "orderId": v.order_id,
        "orderUpdateId": v.update_id,
        "lastNodeId": v.node,
        "lastNodeSequenceId": v.node_seq,
        "nodeStates": [dict(n) for n in v.node_states],
        "edgeStates": [dict(e) for e in v.edge_states],
        "driving": v.driving,
        "paused": v.paused,
        "newBaseRequest": v.new_base_request,
        "distanceSinceLastNode": round(v.distance_since_node_m, 6),
        "operatingMode": "AUTOMATIC",
        **_position(v),
        **_velocity(v),
        "loads": [],
        "actionStates": [dict(a) for a in v.action_states + v.instant_states],
        "batteryState": {"batteryCharge": 100.0, "charging": False},
        "errors": [dict(e) for e in v.errors],
        "information": [],
        "safetyState": {"eStop": "NONE", "fieldViolation": False},
    }
    if v.version == "2.1":
        msg["maps"] = [{"mapId": v.map.name, "mapVersion": "1", "mapStatus": "ENABLED"}]
    return msg


def visualization_message(v: Vehicle) -> dict[str, Any]:
    """The pose between states (3.0: naming the last state sent, ``referenceStateHeaderId``)."""
    ref = {"referenceStateHeaderId": max(v.header_ids.get("state", 0) - 1, 0)} if _v3(v) else {}
    return header(v, "visualization") | ref | _position(v) | _velocity(v)


def connection_message(v: Vehicle, state: str) -> dict[str, Any]:
    """``state``: ONLINE, OFFLINE or CONNECTIONBROKEN (the last will; 3.0 spells it CONNECTION_BROKEN)."""
    if state == "CONNECTIONBROKEN" and _v3(v):
        state = "CONNECTION_BROKEN"
    return header(v, "connection") | {"connectionState": state}


def _factsheet_v3(v: Vehicle, profile: RobotProfile, body: float) -> dict[str, Any]:
    actions = [
        {"actionType": a, "actionScopes": ["INSTANT"], "pauseAllowed": False, "cancelAllowed": False}
        for a in INSTANT_ACTIONS
    ]
    return header(v, "factsheet") | {
        "typeSpecification": {
            "seriesName": profile.name,
            "seriesDescription": profile.description or profile.name,
            "mobileRobotKinematics": "DIFFERENTIAL",
            "mobileRobotClass": "CARRIER",
            "maximumLoadMass": 0.0,
            "localizationTypes": ["SPOT"],
            "navigationTypes": ["PHYSICAL_LINE_GUIDED"],
        },
        "physicalParameters": {
            "minimumSpeed": 0.0,
            "maximumSpeed": profile.max_speed_m_s,
            "maximumAcceleration": 1.0,
            "maximumDeceleration": 1.0,
            "minimumHeight": 0.0,
            "maximumHeight": 0.05,
            "width": body,
            "length": body,
        },
        "protocolLimits": {
            "maximumStringLengths": {},
            "maximumArrayLengths": {},
            "timing": {
                "minimumOrderInterval": 0.1,
                "minimumStateInterval": 0.1,
                "defaultStateInterval": 1.0,
                "visualizationInterval": 0.2,
            },
        },
        "protocolFeatures": {"optionalParameters": [], "mobileRobotActions": actions},
        "mobileRobotGeometry": {},
        "loadSpecification": {},
    }


def factsheet_message(v: Vehicle, profile: RobotProfile) -> dict[str, Any]:
    """What the vehicle is: a physically line-guided differential drive, from its profile."""
    body = profile.body.radius_m * 2 if profile.body is not None else profile.wheel_base_m
    if _v3(v):
        return _factsheet_v3(v, profile, body)
    limits = {
        "maxStringLens": {},
        "maxArrayLens": {},
        "timing": {
            "minOrderInterval": 0.1,
            "minStateInterval": 0.1,
            "defaultStateInterval": 1.0,
            "visualizationInterval": 0.2,
        },
    }
    actions = [{"actionType": a, "actionScopes": ["INSTANT"]} for a in INSTANT_ACTIONS]
    return header(v, "factsheet") | {
        "typeSpecification": {
            "seriesName": profile.name,
            "seriesDescription": profile.description or profile.name,
            "agvKinematic": "DIFF",
            "agvClass": "CARRIER",
            "maxLoadMass": 0.0,
            "localizationTypes": ["SPOT"],
            "navigationTypes": ["PHYSICAL_LINE_GUIDED"],
        },
        "physicalParameters": {
            "speedMin": 0.0,
            "speedMax": profile.max_speed_m_s,
            "accelerationMax": 1.0,
            "decelerationMax": 1.0,
            "heightMax": 0.05,
            "width": body,
            "length": body,
        },
        "protocolLimits": limits,
        "protocolFeatures": {"optionalParameters": [], "agvActions": actions},
        "agvGeometry": {},
        "loadSpecification": {},
    }
