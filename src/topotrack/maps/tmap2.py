"""L-CAS topological_navigation maps (``tmap2`` YAML), read and written.

A tmap2 map is ``{name, pointset, metric_map, transformation, meta, nodes: [{meta, node: {name,
parent_frame, pose: {position {x, y, z}, orientation {w, x, y, z}}, properties, restrictions_planning,
restrictions_runtime, verts, localise_by_topic, edges: [{edge_id, node, action, action_type, config,
fail_policy, fluid_navigation, goal, recovery_behaviours_config, restrictions_planning,
restrictions_runtime}]}}]}``: directed edges stored under their origin node, with no published
schema (LCAS/topological_navigation #203) and no cost. Each node is one of ours at its pose's x and y
(its heading, as ``yaw_rad``, and every other field kept in ``extra``); an edge a→b and b→a over the
straight line become one two-way edge named by the first's ``edge_id``, each direction's fields kept
(``extra.forward``, ``extra.backward``); an edge without a partner is one-way. A weight is the edge's
``cost`` where one is given (some forks add it), else its length. The writer puts each edge back
under its origin node (a two-way edge as two), with the weights as ``cost`` and our fields as they were
read, so a tmap2 export reads back as an equal map where tmap2 can hold it (straight edges).
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import shown
from .interop import Directed, Reader, is_finite_number, merge_coincident, pair_directed
from .model import TopoMap

__all__ = ["is_tmap2", "tmap2_to_dict", "map_to_tmap2"]

#: The action of an edge written without one (topological_navigation's move to the next node).
_DEFAULT_ACTION = "NavigateToPose"


def is_tmap2(data: Any) -> bool:
    """A tmap2 map: ``nodes`` a list of entries that hold a ``node`` with a ``pose``."""
    nodes = data.get("nodes") if isinstance(data, dict) else None
    return (
        isinstance(nodes, list)
        and bool(nodes)
        and all(isinstance(n, dict) and isinstance(n.get("node"), dict) and "pose" in n["node"] for n in nodes)
    )


def _yaw(q: Any) -> float | None:
    if not (isinstance(q, dict) and all(is_finite_number(q.get(k, 0.0)) for k in "wxyz")):
        return None
    w, x, y, z = (float(q.get(k, 0.0)) for k in "wxyz")
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def tmap2_to_dict(data: dict[str, Any], source: str, notes: list) -> dict[str, Any]:
    """The human-format data of a tmap2 map; warnings appended to ``notes``, refused items raised as
    ``MapValidationError``."""
    r = Reader(source)
    names, rows, raw_edges = [], [], []
    frames: set[str] = set()
    for k, entry in enumerate(data["nodes"]):
        node = entry["node"]
        item = f"node #{k}"
        pos = (node.get("pose") or {}).get("position") if isinstance(node.get("pose"), dict) else None
        if not (isinstance(pos, dict) and is_finite_number(pos.get("x")) and is_finite_number(pos.get("y"))):
            r.error(item, f"needs pose.position with finite x and y [got {shown(node.get('pose'))}]")
            continue
        name = node.get("name")
        if not isinstance(name, str) or not name:
            r.error(item, f"needs a non-empty text name [got {shown(name)}]")
            continue
        extra = {key: v for key, v in node.items() if key not in ("name", "pose", "edges")}
        if extra.get("parent_frame") == "map":
            del extra["parent_frame"]
        yaw = _yaw(node["pose"].get("orientation"))
        if yaw is not None and abs(yaw) > 1e-12:
            extra["yaw_rad"] = yaw
        meta = {
            key: v
            for key, v in (entry["meta"] if isinstance(entry.get("meta"), dict) else {}).items()
            if v != {"map": data.get("metric_map"), "node": name, "pointset": data.get("pointset")}.get(key)
        }
        if meta:
            extra["meta"] = meta
        frames.add(str(node.get("parent_frame", "map")))
        names.append(name)
        rows.append((float(pos["x"]), float(pos["y"]), extra))
        for j, e in enumerate(r.items(node.get("edges"), f"node {name}", "edges")):
            raw_edges.append((name, j, e))
    if len(frames) > 1:
        r.warn("nodes", f"poses in {len(frames)} frames ({', '.join(sorted(frames))}) read as one plane")
    names = r.unique(names, "node")
    position = {n: (x, y) for n, (x, y, _) in zip(names, rows)}
    directed = []
    for origin, j, e in raw_edges:
        item = f"node {origin} edge #{j}"
        if not isinstance(e, dict):
            r.error(item, f"must be a table [got {shown(e)}]")
            continue
        target, eid = e.get("node"), e.get("edge_id") or f"{origin}_{e.get('node')}"
        if not isinstance(target, str) or target not in position:
            r.error(item, f"leads to {shown(target)}, which is not a node of the map")
            continue
        cost = e.get("cost")
        if cost is not None and not (is_finite_number(cost) and cost >= 0):
            r.error(f"edge {eid}", f"cost must be a number ≥ 0 [got {shown(cost)}]")
            continue
        fields = {k: v for k, v in e.items() if k not in ("node", "cost", "edge_id", "topotrack_way")}
        if fields.get("action") == _DEFAULT_ACTION and "action_type" not in fields:
            del fields["action"]  # the action our writer gives an edge that had none
        directed.append(
            Directed(
                str(eid),
                origin,
                str(target),
                weight=None if cost is None else float(cost),
                extra=fields,
                back=e.get("topotrack_way") == "backward",
            )
        )
    r.stop_if_failed()
    nodes = [{"name": n, "x": x, "y": y} | ({"extra": ex} if ex else {}) for n, (x, y, ex) in zip(names, rows)]
    directed, nodes = merge_coincident(directed, nodes, r)
    edges = [
        _plain_ids(e)
        for e in pair_directed(directed, position, r, "edge", back_name=lambda e: f"{e['end']}_{e['start']}")
    ]
    notes.extend(r.problems)
    extra = {key: data[key] for key in ("pointset", "metric_map", "transformation", "meta") if key in data}
    return {
        "name": str(data.get("name") or "tmap2"),
        "source": source,
        "extra": {"format": "tmap2", **extra},
        "nodes": nodes,
        "edges": edges,
    }


def _plain_ids(e: dict[str, Any]) -> dict[str, Any]:
    """An ``extra`` with nothing in either way goes: nothing is left to tell the two ways apart."""
    if "extra" in e and "forward" in e["extra"] and not e["extra"]["forward"] and not e["extra"]["backward"]:
        del e["extra"]
    return e


def _pose(x: float, y: float, yaw: float) -> dict[str, Any]:
    return {
        "position": {"x": x, "y": y, "z": 0.0},
        "orientation": {"w": math.cos(yaw / 2.0), "x": 0.0, "y": 0.0, "z": math.sin(yaw / 2.0)},
    }


def map_to_tmap2(m: TopoMap) -> dict[str, Any]:
    """The map as tmap2 data: every direction an edge under its origin node, its weight as ``cost``."""
    out_edges: dict[str, list[dict[str, Any]]] = {n.name: [] for n in m.nodes}
    for e in m.edges:
        extra = dict(e.extra)
        fwd, bwd = (extra.get("forward") or {}, extra.get("backward") or {}) if "forward" in extra else (extra, {})
        out_edges[e.start].append(
            {"edge_id": e.id, "node": e.end, "cost": e.forward_weight, "action": _DEFAULT_ACTION, **fwd}
        )
        if e.backward_weight is not None:
            back = dict(bwd)
            out_edges[e.end].append(
                {
                    "edge_id": back.pop("id", f"{e.end}_{e.start}"),
                    "node": e.start,
                    "cost": e.backward_weight,
                    "action": _DEFAULT_ACTION,
                    **back,
                    "topotrack_way": "backward",
                }
            )
    nodes = []
    for n in m.nodes:
        extra = dict(n.extra)
        meta = {
            "map": m.extra.get("metric_map", "map"),
            "node": n.name,
            "pointset": m.extra.get("pointset", m.name),
            **extra.pop("meta", {}),
        }
        yaw = float(extra.pop("yaw_rad", 0.0))
        nodes.append(
            {
                "meta": meta,
                "node": {
                    "name": n.name,
                    "parent_frame": extra.pop("parent_frame", "map"),
                    "pose": _pose(n.x, n.y, yaw),
                    **extra,
                    "edges": out_edges[n.name],
                },
            }
        )
    keep = {k: v for k, v in m.extra.items() if k in ("transformation", "meta")}
    return {
        "name": m.name,
        "pointset": m.extra.get("pointset", m.name),
        "metric_map": m.extra.get("metric_map", "map"),
        **keep,
        "nodes": nodes,
    }
