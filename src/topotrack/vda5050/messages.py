"""VDA 5050 messages of versions 2.0 and 2.1 (and 3.0, :mod:`.messages_v3`), declared from the specification
(:mod:`.model`): ``order``, ``instantActions``, ``state``, ``connection`` and ``visualization`` (3.0 also
``responses``), as the official JSON schemas of each release give them — their slips included, so that a
message the schema of its version passes, passes here (:mod:`.rules` says where a schema and the
specification's text differ).

Where the two 2.x releases differ: 2.1 adds an edge's ``corridor`` and ``orientationType``, the state's
``maps``, an object as an action parameter's value, lower bounds on a trajectory's degree and weights,
and spells ``allowedDeviationXY`` (2.0: ``allowedDeviationXy``); 2.0's instantActions schema names an
action's type ``actionName`` and requires nothing at the top; 2.0's state wants a node position's ``theta``
and a control point's ``weight``, and a battery's health as an integer.
"""

from __future__ import annotations

from .messages_v3 import MESSAGES_V3
from .model import Spec, anyof, arr, b, i, n, obj, s

__all__ = ["VERSIONS", "MESSAGES", "message_spec"]

#: The releases whose messages are declared (their major version names the topic: ``uagv/v2/…``, ``…/v3/…``).
VERSIONS = ("2.0", "2.1", "3.0")

PI = 3.14159265359

_HEADER = dict(headerId=i(), timestamp=s(), version=s(), manufacturer=s(), serialNumber=s())
_HEADER_KEYS = ("headerId", "timestamp", "version", "manufacturer", "serialNumber")


def _action(v: str, type_key: str = "actionType") -> Spec:
    value = anyof("array", "boolean", "number", "string", *(("object",) if v == "2.1" else ()))
    return obj(
        ["actionId", type_key, "blockingType"],
        **{type_key: s()},
        actionId=s(),
        actionDescription=s(),
        blockingType=s(["NONE", "SOFT", "HARD"]),
        actionParameters=arr(obj(["key", "value"], key=s(), value=value)),
    )


def _trajectory(v: str, weight_required: bool = False, knot_bounds: tuple[float, float] = (0, 1)) -> Spec:
    lo = 0 if v == "2.1" else None
    return obj(
        ["degree", "knotVector", "controlPoints"],
        degree=i(minimum=1 if v == "2.1" else None),
        knotVector=arr(n(*knot_bounds)),
        controlPoints=arr(
            obj(["x", "y", *(["weight"] if weight_required else [])], x=n(), y=n(), weight=n(minimum=lo))
        ),
    )


def _order(v: str) -> Spec:
    deviation = "allowedDeviationXY" if v == "2.1" else "allowedDeviationXy"
    node = obj(
        ["nodeId", "sequenceId", "released", "actions"],
        nodeId=s(),
        sequenceId=i(minimum=0),
        nodeDescription=s(),
        released=b(),
        nodePosition=obj(
            ["x", "y", "mapId"],
            x=n(),
            y=n(),
            theta=n(-PI, PI),
            **{deviation: n(minimum=0)},
            allowedDeviationTheta=n(-3.141592654, 3.141592654),
            mapId=s(),
            mapDescription=s(),
        ),
        actions=arr(_action(v)),
    )
    edge_fields: dict[str, Spec] = dict(
        edgeId=s(),
        sequenceId=i(minimum=0),
        edgeDescription=s(),
        released=b(),
        startNodeId=s(),
        endNodeId=s(),
        maxSpeed=n(),
        maxHeight=n(),
        minHeight=n(),
        orientation=n(-PI, PI),
        direction=s(),
        rotationAllowed=b(),
        maxRotationSpeed=n(),
        length=n(),
        trajectory=_trajectory(v),
        actions=arr(_action(v)),
    )
    if v == "2.1":
        edge_fields |= dict(
            orientationType=s(),
            corridor=obj(
                ["leftWidth", "rightWidth"],
                leftWidth=n(minimum=0),
                rightWidth=n(minimum=0),
                corridorRefPoint=s(["KINEMATICCENTER", "CONTOUR"]),
            ),
        )
    edge = obj(["edgeId", "sequenceId", "released", "startNodeId", "endNodeId", "actions"], **edge_fields)
    return obj(
        [*_HEADER_KEYS, "orderId", "orderUpdateId", "nodes", "edges"],
        **_HEADER,
        orderId=s(),
        orderUpdateId=i(minimum=0),
        zoneSetId=s(),
        nodes=arr(node),
        edges=arr(edge),
    )


def _instant_actions(v: str) -> Spec:
    if v == "2.0":
        return obj([], **_HEADER, actions=arr(_action(v, "actionName")))
    return obj([*_HEADER_KEYS, "actions"], **_HEADER, actions=arr(_action(v)))


def _position(described: bool) -> Spec:
    """The vehicle's position; the state's has a ``mapDescription``, the visualization's does not."""
    return obj(
        ["x", "y", "theta", "mapId", "positionInitialized"],
        x=n(),
        y=n(),
        theta=n(),
        mapId=s(),
        **({"mapDescription": s()} if described else {}),
        positionInitialized=b(),
        localizationScore=n(0, 1),
        deviationRange=n(),
    )


def _references(key: str) -> Spec:
    return arr(obj(["referenceKey", "referenceValue"], referenceKey=s(), referenceValue=s()))


def _state_items(v: str) -> tuple[Spec, Spec, Spec]:
    """A release ``v`` state's node state, edge state and load."""
    new = v == "2.1"
    node_state = obj(
        ["nodeId", "sequenceId", "released"],
        nodeId=s(),
        sequenceId=i(),
        nodeDescription=s(),
        nodePosition=obj(
            ["x", "y", "mapId"] if new else ["x", "y", "theta", "mapId"], x=n(), y=n(), theta=n(), mapId=s()
        ),
        released=b(),
    )
    edge_state = obj(
        ["edgeId", "sequenceId", "released"],
        edgeId=s(),
        sequenceId=i(),
        edgeDescription=s(),
        released=b(),
        trajectory=_trajectory(v, weight_required=not new),
    )
    load = obj(
        [],
        loadId=s(),
        loadType=s(),
        loadPosition=s(),
        boundingBoxReference=obj(["x", "y", "z"], x=n(), y=n(), z=n(), theta=n()),
        loadDimensions=obj(["length", "width"], length=n(), width=n(), height=n()),
        weight=n(minimum=0 if new else None),
    )
    return node_state, edge_state, load


def _reports(v: str) -> dict[str, Spec]:
    """A release ``v`` state's reports of the vehicle: actions, battery, errors, information, safety."""
    new = v == "2.1"
    return dict(
        actionStates=arr(
            obj(
                ["actionId", "actionStatus"],
                actionId=s(),
                actionType=s(),
                actionDescription=s(),
                actionStatus=s(["WAITING", "INITIALIZING", "RUNNING", "FINISHED", "FAILED"]),
                resultDescription=s(),
            )
        ),
        batteryState=obj(
            ["batteryCharge", "charging"],
            batteryCharge=n(),
            batteryVoltage=n(),
            batteryHealth=n(0, 100) if new else i(),
            charging=b(),
            reach=n(minimum=0) if new else i(),
        ),
        errors=arr(
            obj(
                ["errorType", "errorLevel"],
                errorType=s(),
                errorReferences=_references("error"),
                errorDescription=s(),
                **({"errorHint": s()} if new else {}),
                errorLevel=s(["WARNING", "FATAL"]),
            )
        ),
        information=arr(
            obj(
                ["infoType", "infoLevel"],
                infoType=s(),
                infoReferences=_references("info"),
                infoDescription=s(),
                infoLevel=s(["INFO", "DEBUG"]),
            )
        ),
        safetyState=obj(
            ["eStop", "fieldViolation"], eStop=s(["AUTOACK", "MANUAL", "REMOTE", "NONE"]), fieldViolation=b()
        ),
    )


def _state(v: str) -> Spec:
    new = v == "2.1"
    node_state, edge_state, load = _state_items(v)
    fields: dict[str, Spec] = dict(
        **_HEADER,
        orderId=s(),
        orderUpdateId=i(),
        zoneSetId=s(),
        lastNodeId=s(),
        lastNodeSequenceId=i(),
        driving=b(),
        paused=b(),
        newBaseRequest=b(),
        distanceSinceLastNode=n(),
        operatingMode=s(["AUTOMATIC", "SEMIAUTOMATIC", "MANUAL", "SERVICE", "TEACHIN"]),
        nodeStates=arr(node_state),
        edgeStates=arr(edge_state),
        agvPosition=_position(True),
        velocity=obj([], vx=n(), vy=n(), omega=n()),
        loads=arr(load),
        **_reports(v),
    )
    if new:
        fields["maps"] = arr(
            obj(
                ["mapId", "mapVersion", "mapStatus"],
                mapId=s(),
                mapVersion=s(),
                mapDescription=s(),
                mapStatus=s(["ENABLED", "DISABLED"]),
            )
        )
    return obj(
        [
            *_HEADER_KEYS,
            "orderId",
            "orderUpdateId",
            "lastNodeId",
            "lastNodeSequenceId",
            "nodeStates",
            "edgeStates",
            "driving",
            "actionStates",
            "batteryState",
            "operatingMode",
            "errors",
            "safetyState",
        ],
        **fields,
    )


def _connection(v: str) -> Spec:
    return obj(
        [*_HEADER_KEYS, "connectionState"], **_HEADER, connectionState=s(["ONLINE", "OFFLINE", "CONNECTIONBROKEN"])
    )


def _visualization(v: str) -> Spec:
    return obj([], **_HEADER, agvPosition=_position(False), velocity=obj([], vx=n(), vy=n(), omega=n()))


#: topic → version → the message's shape (``responses`` is 3.0's only)
MESSAGES: dict[str, dict[str, Spec]] = {
    topic: {v: make(v) for v in ("2.0", "2.1")}
    for topic, make in (
        ("order", _order),
        ("instantActions", _instant_actions),
        ("state", _state),
        ("connection", _connection),
        ("visualization", _visualization),
    )
}
for _topic, _spec in MESSAGES_V3.items():
    MESSAGES.setdefault(_topic, {})["3.0"] = _spec


def message_spec(topic: str, version: str) -> Spec:
    """The shape of a ``topic`` message of release ``version`` (``2.0``, ``2.1``, ``3.0``; a patch number is
    ignored)."""
    v = ".".join(version.split(".")[:2])
    if topic not in MESSAGES:
        raise ValueError(f"unknown VDA 5050 message {topic!r}; choose from {', '.join(MESSAGES)}")
    if v not in VERSIONS:
        raise ValueError(f"VDA 5050 version {version!r} is not declared; choose from {', '.join(VERSIONS)}")
    if v not in MESSAGES[topic]:
        raise ValueError(f"VDA 5050 {v} has no {topic!r} message (it is {', '.join(MESSAGES[topic])}'s)")
    return MESSAGES[topic][v]
