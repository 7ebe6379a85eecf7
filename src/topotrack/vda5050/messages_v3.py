"""VDA 5050 3.0 messages, declared from its official JSON schemas (the repository's ``main``, tag 3.0.0 and
after; the 3.0.0 tag's own order and factsheet schemas are not valid JSON): ``order``, ``instantActions``,
``state``, ``connection``, ``visualization`` and the new ``responses`` (:mod:`.messages` merges them).

What 3.0 changes for these messages: a robot, not an "AGV" (``mobileRobotPosition`` with ``localized``);
``…Descriptor`` for ``…Description``; an edge names no end nodes (it joins the nodes before and after it
in sequence); ``maximumSpeed``, ``maximumMobileRobotHeight``, ``minimumLoadHandlingDeviceHeight``,
``reachOrientationBeforeEntering``; a node's ``allowedDeviationXY`` is an ellipse ``{a, b, theta}``;
actions may be ``retriable`` and block ``SINGLE``; instant actions block ``NONE`` only; a trajectory needs
only its control points; the state's ``powerSupply``, ``instantActionStates``, ``zoneActionStates``,
``plannedPath``, ``intermediatePath``, zone and edge requests; error levels ``URGENT`` and ``CRITICAL``;
``CONNECTION_BROKEN`` and ``HIBERNATING``; a visualization names the state it goes with
(``referenceStateHeaderId``). The ``zoneSet`` message's conditional fields are not declared here.
"""

from __future__ import annotations

from .model import Spec, anyof, arr, b, i, n, obj, s

__all__ = ["MESSAGES_V3"]

PI = 3.14159265359

_HEADER = dict(headerId=i(), timestamp=s(), version=s(), manufacturer=s(), serialNumber=s())
_HEADER_KEYS = ("headerId", "timestamp", "version", "manufacturer", "serialNumber")
_ACTION_STATUS = ["WAITING", "INITIALIZING", "RUNNING", "PAUSED", "RETRIABLE", "FINISHED", "FAILED"]
_REQUEST_STATUS = ["REQUESTED", "GRANTED", "REVOKED", "EXPIRED"]


def _action(blocking: tuple[str, ...], retriable: bool = True) -> Spec:
    value = anyof("array", "boolean", "number", "integer", "string", "object")
    return obj(
        ["actionId", "actionType", "blockingType"],
        actionType=s(),
        actionId=s(),
        actionDescriptor=s(),
        blockingType=s(blocking),
        actionParameters=arr(obj(["key", "value"], key=s(), value=value)),
        **({"retriable": b()} if retriable else {}),
    )


def _trajectory() -> Spec:
    return obj(
        ["controlPoints"],
        degree=i(minimum=1),
        knotVector=arr(n(0.0, 1.0)),
        controlPoints=arr(obj(["x", "y"], x=n(), y=n(), weight=n())),
    )


def _order() -> Spec:
    action = _action(("NONE", "SOFT", "SINGLE", "HARD"))
    node = obj(
        ["nodeId", "sequenceId", "released", "actions"],
        nodeId=s(),
        sequenceId=i(minimum=0),
        nodeDescriptor=s(),
        released=b(),
        nodePosition=obj(
            ["x", "y", "mapId"],
            x=n(),
            y=n(),
            theta=n(-PI, PI),
            allowedDeviationXY=obj(
                ["a", "b", "theta"], a=n(minimum=0), b=n(minimum=0), theta=n(-1.570796327, 1.570796327)
            ),
            allowedDeviationTheta=n(0, 3.141592654),
            mapId=s(),
        ),
        actions=arr(action),
    )
    edge = obj(
        ["edgeId", "sequenceId", "released", "actions"],
        edgeId=s(),
        sequenceId=i(minimum=0),
        edgeDescriptor=s(),
        released=b(),
        maximumSpeed=n(),
        maximumMobileRobotHeight=n(),
        minimumLoadHandlingDeviceHeight=n(),
        orientation=n(-PI, PI),
        orientationType=s(["GLOBAL", "TANGENTIAL"]),
        direction=s(),
        reachOrientationBeforeEntering=b(),
        maxRotationSpeed=n(),
        trajectory=_trajectory(),
        length=n(),
        corridor=obj(
            ["leftWidth", "rightWidth"],
            leftWidth=n(minimum=0.0),
            rightWidth=n(minimum=0.0),
            corridorReferencePoint=s(["KINEMATIC_CENTER", "CONTOUR"]),
            releaseRequired=b(),
            releaseLossBehavior=s(["STOP", "RETURN"]),
        ),
        actions=arr(action),
    )
    return obj(
        [*_HEADER_KEYS, "orderId", "orderUpdateId", "nodes", "edges"],
        **_HEADER,
        orderId=s(),
        orderUpdateId=i(minimum=0),
        orderDescription=s(),
        nodes=arr(node),
        edges=arr(edge),
    )


def _instant_actions() -> Spec:
    return obj([*_HEADER_KEYS, "actions"], **_HEADER, actions=arr(_action(("NONE",), retriable=False)))


def _paths() -> dict[str, Spec]:
    """The planned and intermediate paths a state and a visualization may carry, and the robot's position."""
    return dict(
        plannedPath=obj(["trajectory"], trajectory=_trajectory(), traversedNodes=arr(s())),
        intermediatePath=obj(
            ["polyline"], polyline=arr(obj(["x", "y", "eta"], x=n(), y=n(), theta=n(-PI, PI), eta=s()))
        ),
        mobileRobotPosition=obj(
            ["x", "y", "theta", "mapId", "localized"],
            x=n(),
            y=n(),
            theta=n(-PI, PI),
            mapId=s(),
            localized=b(),
            localizationScore=n(0.0, 1.0),
            deviationRange=n(minimum=0.0),
        ),
        velocity=obj([], vx=n(), vy=n(), omega=n()),
    )


def _translations() -> Spec:
    return arr(obj(["translationKey", "translationValue"], translationKey=s(), translationValue=s()))


def _order_states() -> dict[str, Spec]:
    """A state's view of its order: the nodes and edges still to pass."""
    return dict(
        nodeStates=arr(
            obj(
                ["nodeId", "sequenceId", "released"],
                nodeId=s(),
                sequenceId=i(),
                nodeDescriptor=s(),
                released=b(),
                nodePosition=obj(["x", "y", "mapId"], x=n(), y=n(), theta=n(-PI, PI), mapId=s()),
            )
        ),
        edgeStates=arr(
            obj(
                ["edgeId", "sequenceId", "released"],
                edgeId=s(),
                sequenceId=i(),
                edgeDescriptor=s(),
                released=b(),
                trajectory=_trajectory(),
            )
        ),
    )


def _requests() -> dict[str, Spec]:
    """A state's requests to the fleet manager: zones to enter, corridors to use."""
    return dict(
        zoneRequests=arr(
            obj(
                ["requestId", "requestType", "zoneId", "zoneSetId", "requestStatus"],
                requestId=s(),
                requestType=s(["ACCESS", "REPLANNING"]),
                zoneId=s(),
                zoneSetId=s(),
                requestStatus=s(_REQUEST_STATUS),
                trajectory=_trajectory(),
            )
        ),
        edgeRequests=arr(
            obj(
                ["requestId", "requestType", "edgeId", "sequenceId", "requestStatus"],
                requestId=s(),
                requestType=s(["CORRIDOR"]),
                edgeId=s(),
                sequenceId=i(),
                requestStatus=s(_REQUEST_STATUS),
            )
        ),
    )


def _reports(references: Spec) -> dict[str, Spec]:
    """A state's reports of the vehicle: power, operating mode, errors, information, safety."""
    return dict(
        powerSupply=obj(
            ["stateOfCharge", "charging"],
            stateOfCharge=n(0, 100),
            batteryVoltage=n(),
            batteryCurrent=n(),
            batteryHealth=n(0, 100),
            charging=b(),
            range=n(minimum=0),
        ),
        operatingMode=s(["STARTUP", "AUTOMATIC", "SEMIAUTOMATIC", "INTERVENED", "MANUAL", "SERVICE", "TEACH_IN"]),
        errors=arr(
            obj(
                ["errorType", "errorLevel"],
                errorType=s(),
                errorReferences=references,
                errorDescription=s(),
                errorDescriptionTranslations=_translations(),
                errorHint=s(),
                errorHintTranslations=_translations(),
                errorLevel=s(["WARNING", "URGENT", "CRITICAL", "FATAL"]),
            )
        ),
        information=arr(
            obj(
                ["infoType", "infoLevel"],
                infoType=s(),
                infoReferences=references,
                infoDescriptor=s(),
                infoLevel=s(["INFO", "DEBUG"]),
            )
        ),
        safetyState=obj(
            ["activeEmergencyStop", "fieldViolation"],
            activeEmergencyStop=s(["MANUAL", "REMOTE", "NONE"]),
            fieldViolation=b(),
        ),
    )


def _state() -> Spec:
    references = arr(obj(["referenceKey", "referenceValue"], referenceKey=s(), referenceValue=s()))
    action_state = obj(
        ["actionId", "actionStatus"],
        actionId=s(),
        actionType=s(),
        actionDescriptor=s(),
        actionStatus=s(_ACTION_STATUS),
        actionResult=s(),
    )
    load = obj(
        [],
        loadId=s(),
        loadType=s(),
        loadPosition=s(),
        boundingBoxReference=obj(["x", "y", "z"], x=n(), y=n(), z=n(), theta=n()),
        loadDimensions=obj(["length", "width"], length=n(minimum=0.0), width=n(minimum=0.0), height=n(minimum=0.0)),
        weight=n(minimum=0.0),
    )
    fields: dict[str, Spec] = dict(
        **_HEADER,
        maps=arr(
            obj(
                ["mapId", "mapVersion", "mapStatus"],
                mapId=s(),
                mapVersion=s(),
                mapDescriptor=s(),
                mapStatus=s(["ENABLED", "DISABLED"]),
            )
        ),
        zoneSets=arr(
            obj(
                ["zoneSetId", "mapId", "zoneSetStatus"],
                zoneSetId=s(),
                mapId=s(),
                zoneSetStatus=s(["ENABLED", "DISABLED"]),
            )
        ),
        orderId=s(),
        orderUpdateId=i(),
        lastNodeId=s(),
        lastNodeSequenceId=i(),
        **_order_states(),
        **_paths(),
        loads=arr(load),
        driving=b(),
        paused=b(),
        newBaseRequest=b(),
        **_requests(),
        distanceSinceLastNode=n(),
        actionStates=arr(action_state),
        instantActionStates=arr(action_state),
        zoneActionStates=arr(action_state),
        **_reports(references),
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
            "instantActionStates",
            "powerSupply",
            "operatingMode",
            "errors",
            "safetyState",
        ],
        **fields,
    )


def _connection() -> Spec:
    return obj(
        [*_HEADER_KEYS, "connectionState"],
        **_HEADER,
        connectionState=s(["ONLINE", "OFFLINE", "HIBERNATING", "CONNECTION_BROKEN"]),
    )


def _visualization() -> Spec:
    return obj([*_HEADER_KEYS, "referenceStateHeaderId"], **_HEADER, referenceStateHeaderId=i(), **_paths())


def _responses() -> Spec:
    return obj(
        [*_HEADER_KEYS, "responses"],
        **_HEADER,
        responses=arr(
            obj(
                ["requestId", "grantType"],
                requestId=s(),
                grantType=s(["GRANTED", "QUEUED", "REVOKED", "REJECTED"]),
                leaseExpiry=s(),
            )
        ),
    )


#: topic → the 3.0 message's shape
MESSAGES_V3: dict[str, Spec] = {
    "order": _order(),
    "instantActions": _instant_actions(),
    "state": _state(),
    "connection": _connection(),
    "visualization": _visualization(),
    "responses": _responses(),
}
