"""VDMA's Layout Interchange Format (LIF, JSON, v1), read and written: one map per layout.

A LIF file is ``{metaInformation{projectIdentification, creator, exportTimestamp, lifVersion},
layouts[{layoutId, layoutName, layoutLevelId, layoutVersion, layoutDescription, nodes[{nodeId,
nodeName, nodePosition{x, y}, mapId, vehicleTypeNodeProperties}], edges[{edgeId, startNodeId,
endNodeId, vehicleTypeEdgeProperties[{vehicleTypeId, trajectory, …}]}], stations}]}``; every edge is
directed. The layout read is ``layout`` (a ``layoutId``), by default the first. Each node is one of ours
named by its ``nodeId``; an edge a→b and an edge b→a over the same track become one two-way edge named
by the first's ``edgeId``; the rest are one-way. An edge's track is its first vehicle type's
``trajectory`` (a NURBS curve: ``degree``, ``knotVector``, ``controlPoints`` with optional ``weight``),
sampled every :data:`SAMPLE_M` or so, else the straight line between its nodes. Everything else is kept
in ``extra`` (stations in the map's).

LIF has no cost field. Our two weights travel in an extension member of each edge, ``"topotrack":
{"weight": w}`` (the weight of that direction; JSON Schema allows extra members and LIF readers
ignore them), and ``"way": "backward"`` marks the second way of one of our two-way edges; an edge without
a weight weighs its length.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import shown
from .checks import END_TOLERANCE_M
from .interop import Directed, Reader, is_finite_number, merge_coincident, pair_directed
from .model import TopoMap

__all__ = ["is_lif", "lif_to_dict", "map_to_lif", "nurbs_points", "SAMPLE_M", "LIF_VERSION"]

#: About this far between the samples of a drawn trajectory [m], and at most this many samples per edge.
SAMPLE_M = 0.02
MAX_SAMPLES = 4096
#: The highest NURBS degree read (layouts draw degree 2 or 3; evaluation costs the degree squared per sample).
MAX_DEGREE = 10

#: The LIF version written.
LIF_VERSION = "1.0.0"

#: The vehicle types our writer gives a node or an edge that had none.
_OURS = [{"vehicleTypeId": "topotrack"}]


def is_lif(data: Any) -> bool:
    return isinstance(data, dict) and "metaInformation" in data and isinstance(data.get("layouts"), list)


def nurbs_points(degree: int, knots: list[float], ctrl: np.ndarray, weights: np.ndarray, n: int) -> np.ndarray:
    """``n`` points of a NURBS curve over its whole parameter range (de Boor on homogeneous coordinates).

    >>> p = nurbs_points(1, [0, 0, 1, 1], np.array([[0.0, 0.0], [2.0, 0.0]]), np.ones(2), 3)
    >>> p.tolist()
    [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    """
    k = np.asarray(knots, dtype=float)
    hw = np.column_stack([ctrl * weights[:, None], weights])
    u0, u1 = k[degree], k[len(k) - degree - 1]
    out = []
    for u in np.linspace(u0, u1, n):
        span = min(max(int(np.searchsorted(k, u, side="right")) - 1, degree), len(k) - degree - 2)
        d = [hw[j + span - degree].copy() for j in range(degree + 1)]
        for r in range(1, degree + 1):
            for j in range(degree, r - 1, -1):
                i = j + span - degree
                den = k[i + degree - r + 1] - k[i]
                a = 0.0 if den == 0 else (u - k[i]) / den
                d[j] = (1.0 - a) * d[j - 1] + a * d[j]
        out.append(d[degree][:2] / d[degree][2])
    return np.array(out)


def _trajectory(props: Any, item: str, r: Reader) -> list[list[float]] | None:
    """The first vehicle type's trajectory, sampled; ``None`` when none is drawn."""
    drawn = (
        [p.get("trajectory") for p in props if isinstance(p, dict) and p.get("trajectory")]
        if isinstance(props, list)
        else []
    )
    if not drawn:
        return None
    t = drawn[0]
    if len({repr(x) for x in drawn}) > 1:
        r.warn(item, f"{len(drawn)} vehicle types draw different trajectories: the first's is the track")
    try:
        degree = int(t["degree"])
        ctrl = np.array([[float(c["x"]), float(c["y"])] for c in t["controlPoints"]])
        weights = np.array([float(c.get("weight", 1.0)) for c in t["controlPoints"]])
        knots = [float(x) for x in t["knotVector"]]
    except (TypeError, KeyError, ValueError, OverflowError, AttributeError):
        r.error(item, f"trajectory needs degree, knotVector and controlPoints with x and y [got {shown(t)}]")
        return None
    if not (
        1 <= degree <= MAX_DEGREE
        and ctrl.ndim == 2
        and len(ctrl) >= degree + 1
        and len(knots) == len(ctrl) + degree + 1
        and np.all(np.diff(knots) >= 0)
        and np.all(np.isfinite(ctrl))
        and np.all(weights > 0)
    ):
        r.error(
            item,
            f"trajectory is not a NURBS curve of degree 1 to {MAX_DEGREE}: degree {degree}, {len(ctrl)} "
            "control points, "
            f"{len(knots)} knots (needs control points + degree + 1, non-decreasing, weights > 0)",
        )
        return None
    rough = float(np.sum(np.hypot(*np.diff(ctrl, axis=0).T)))
    if not (math.isfinite(rough) and np.all(np.isfinite(weights)) and all(math.isfinite(x) for x in knots)):
        r.error(item, "trajectory has a coordinate, weight or knot that is not a finite number")
        return None
    pts = nurbs_points(degree, knots, ctrl, weights, min(MAX_SAMPLES, max(8, int(math.ceil(rough / SAMPLE_M)) + 1)))
    keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-6])  # repeated knots repeat points
    return pts[keep].tolist()


def _fitted(
    pts: list[list[float]] | None, pa: tuple[float, float], pb: tuple[float, float], item: str, r: Reader
) -> list[list[float]] | None:
    """The drawn track if it runs from the start node to the end node (reversed if drawn the other way, with
    a warning), else the straight line (``None``), with a warning saying how far off it was."""
    if pts is None:
        return None
    d0, d1 = math.dist(pts[0], pa), math.dist(pts[-1], pb)
    if max(d0, d1) <= END_TOLERANCE_M:
        return pts
    if max(math.dist(pts[-1], pa), math.dist(pts[0], pb)) <= END_TOLERANCE_M:
        r.warn(item, "trajectory drawn from the end node to the start node: reversed")
        return pts[::-1]
    r.warn(
        item,
        f"trajectory does not join its nodes (starts {d0:.3f} m from the start node, ends {d1:.3f} m from "
        "the end node): the track is the straight line between them",
    )
    return None


def _pick_layout(data: dict[str, Any], layout: str | None, r: Reader) -> dict[str, Any] | None:
    layouts = [x for x in data["layouts"] if isinstance(x, dict)]
    ids = [str(x.get("layoutId")) for x in layouts]
    if not layouts:
        r.error("layouts", "no layout in the file")
        return None
    if layout is None:
        if len(layouts) > 1:
            r.warn("layouts", f"layouts {', '.join(ids)}: reading {ids[0]!r} (choose one with --level)")
        return layouts[0]
    if layout not in ids:
        r.error("layouts", f"no layout {layout!r}; the file has {', '.join(ids)}")
        return None
    return layouts[ids.index(layout)]


def lif_to_dict(data: dict[str, Any], source: str, notes: list, layout: str | None = None) -> dict[str, Any]:
    """The human-format data of one LIF layout; warnings appended to ``notes``, refused items raised as
    ``MapValidationError``."""
    r = Reader(source)
    lay = _pick_layout(data, layout, r)
    r.stop_if_failed()
    assert lay is not None
    names, rows = [], []
    for k, n in enumerate(r.items(lay.get("nodes"), "layout", "nodes")):
        pos = n.get("nodePosition") if isinstance(n, dict) else None
        if not (
            isinstance(n, dict)
            and isinstance(n.get("nodeId"), str)
            and n["nodeId"]
            and isinstance(pos, dict)
            and is_finite_number(pos.get("x"))
            and is_finite_number(pos.get("y"))
        ):
            r.error(f"node #{k}", f"needs a nodeId and nodePosition with finite x and y [got {shown(n)}]")
            continue
        names.append(n["nodeId"])
        fields = {key: v for key, v in n.items() if key not in ("nodeId", "nodePosition")}
        if fields.get("vehicleTypeNodeProperties") == _OURS:
            del fields["vehicleTypeNodeProperties"]
        rows.append((float(pos["x"]), float(pos["y"]), fields))
    names = r.unique(names, "node")
    position = {nm: (x, y) for nm, (x, y, _) in zip(names, rows)}
    others = {
        n.get("nodeId")
        for x in data["layouts"]
        if isinstance(x, dict) and x is not lay
        for n in (x.get("nodes") if isinstance(x.get("nodes"), list) else [])
        if isinstance(n, dict) and isinstance(n.get("nodeId"), str)
    }
    directed = []
    for k, e in enumerate(r.items(lay.get("edges"), "layout", "edges")):
        eid = e.get("edgeId") if isinstance(e, dict) else None
        item = f"edge {eid}" if isinstance(eid, str) and eid else f"edge #{k}"
        if not isinstance(e, dict) or not isinstance(eid, str) or not eid:
            r.error(item, f"needs a text edgeId [got {shown(e)}]")
            continue
        a, b = e.get("startNodeId"), e.get("endNodeId")
        if not (isinstance(a, str) and isinstance(b, str)) or a not in position or b not in position:
            elsewhere = [x for x in (a, b) if isinstance(x, str) and x not in position and x in others]
            if elsewhere:
                r.warn(item, f"leads to {', '.join(map(repr, elsewhere))} of another layout: left out")
            else:
                r.error(item, f"joins {shown(a)} and {shown(b)}, which are not both nodes of the layout")
            continue
        ours = e.get("topotrack") if isinstance(e.get("topotrack"), dict) else {}
        w = ours.get("weight")
        if w is not None and not (is_finite_number(w) and w >= 0):
            r.error(item, f"topotrack.weight must be a number ≥ 0 [got {shown(w)}]")
            continue
        pts = _fitted(_trajectory(e.get("vehicleTypeEdgeProperties"), item, r), position[a], position[b], item, r)
        fields = {key: v for key, v in e.items() if key not in ("edgeId", "startNodeId", "endNodeId", "topotrack")}
        if fields.get("vehicleTypeEdgeProperties") == _OURS:
            del fields["vehicleTypeEdgeProperties"]  # what our writer gives an edge that had none
        directed.append(
            Directed(
                eid,
                a,
                b,
                weight=None if w is None else float(w),
                points=pts,
                extra=fields,
                back=ours.get("way") == "backward",
            )
        )
    r.stop_if_failed()
    nodes = [{"name": nm, "x": x, "y": y} | ({"extra": ex} if ex else {}) for nm, (x, y, ex) in zip(names, rows)]
    directed, nodes = merge_coincident(directed, nodes, r)
    edges = pair_directed(directed, position, r, "edge", back_name=lambda e: f"{e['id']}-back")
    notes.extend(r.problems)
    meta = data.get("metaInformation") if isinstance(data.get("metaInformation"), dict) else {}
    kept = {key: v for key, v in lay.items() if key not in ("nodes", "edges")}
    return {
        "name": str(lay.get("layoutName") or lay.get("layoutId") or "lif"),
        "source": source,
        "extra": {"format": "lif", "metaInformation": meta, **kept},
        "nodes": nodes,
        "edges": edges,
    }


def _lif_edge(eid: str, a: str, b: str, w: float, fields: dict[str, Any], back: bool = False) -> dict[str, Any]:
    props = fields.pop("vehicleTypeEdgeProperties", _OURS)
    return {
        "edgeId": eid,
        "startNodeId": a,
        "endNodeId": b,
        "vehicleTypeEdgeProperties": props,
        **fields,
        "topotrack": {"weight": w} | ({"way": "backward"} if back else {}),
    }


def map_to_lif(m: TopoMap, timestamp: str) -> dict[str, Any]:
    """The map as a LIF document of one layout; each direction an edge carrying its weight (``topotrack``).
    ``timestamp``: the ``exportTimestamp`` (ISO 8601)."""
    edges = []
    for e in m.edges:
        extra = dict(e.extra)
        fwd, bwd = (
            (dict(extra.get("forward") or {}), dict(extra.get("backward") or {})) if "forward" in extra else (extra, {})
        )
        edges.append(_lif_edge(e.id, e.start, e.end, e.forward_weight, fwd))
        if e.backward_weight is not None:
            edges.append(_lif_edge(bwd.pop("id", f"{e.id}-back"), e.end, e.start, e.backward_weight, bwd, back=True))
    kept = {k: v for k, v in m.extra.items() if k not in ("format", "metaInformation")}
    layout = {
        "layoutId": kept.pop("layoutId", m.name),
        "layoutName": kept.pop("layoutName", m.name),
        "layoutVersion": kept.pop("layoutVersion", "1"),
        **kept,
        "nodes": [
            {"nodeId": n.name, "nodePosition": {"x": n.x, "y": n.y}, "vehicleTypeNodeProperties": _OURS, **n.extra}
            for n in m.nodes
        ],
        "edges": edges,
    }
    layout.setdefault("stations", [])
    return {
        "metaInformation": {
            "projectIdentification": m.name,
            "creator": "topotrack",
            "exportTimestamp": timestamp,
            "lifVersion": LIF_VERSION,
        },
        "layouts": [layout],
    }
