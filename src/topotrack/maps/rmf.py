"""Open-RMF graphs: the nav graph YAML that rmf_building_map_tools generates and the ``.building.yaml``
that rmf_traffic_editor saves — one map per level and lane graph.

- **Nav graph** (``levels: {L1: {vertices: [[x, y, {name, …}]], lanes: [[i, j, {…}]]}}``, metres):
  the generator writes a two-way lane as two directed lanes; each such pair is one two-way edge.
- **Building** (``levels: {L1: {vertices: [[x, y, z, name, {param: [type, value]}]], lanes: [[i, j,
  {bidirectional: [4, true], graph_idx: [2, 0], …}]], measurements: …}}``): the lanes of one
  ``graph_idx`` (``graph``, default the lowest with lanes) become the edges, a ``bidirectional`` lane
  two-way, the others one-way. Coordinates by ``coordinate_system``: ``reference_image`` (and files
  without the key, rmf's legacy default) are the drawing's pixels, y pointing down, scaled by the
  mean of the level's ``measurements`` (distance ÷ pixels, as rmf does; a level without one is refused:
  its scale is unknown); ``cartesian_meters`` are metres; ``wgs84`` (longitude, latitude in degrees) is
  converted explicitly, with a warning, to metres east and north of the level's first lane vertex by a
  local equirectangular projection (under 0.1 % off within 10 km; rmf itself projects to its
  ``generate_crs``); any other system is refused.

Only the vertices a lane of the graph uses become nodes, named by the vertex's name or, unnamed, by
its index in the level; every vertex parameter (``is_holding_point``, ``is_parking_spot``,
``is_charger``, ``dock_name``, …) is kept in the node's ``extra``, every lane parameter in the edge's.
An edge's weight is its length: RMF lanes carry no cost. Every interpretation is a warning.
"""

from __future__ import annotations

import math
from typing import Any

from ..errors import shown
from .interop import Directed, Reader, is_finite_number, merge_coincident, pair_directed
from .model import TopoMap

__all__ = ["is_rmf", "rmf_to_dict", "map_to_rmf", "EARTH_RADIUS_M"]

#: The WGS84 ellipsoid's equatorial radius [m] (the local projection of ``wgs84`` buildings).
EARTH_RADIUS_M = 6_378_137.0

_SYSTEMS = ("reference_image", "cartesian_meters", "wgs84")


def is_rmf(data: Any) -> bool:
    """An RMF nav graph or building: ``levels`` holding ``vertices`` or ``lanes``."""
    levels = data.get("levels") if isinstance(data, dict) else None
    return isinstance(levels, dict) and any(
        isinstance(v, dict) and ("vertices" in v or "lanes" in v) for v in levels.values()
    )


def _value(p: Any) -> Any:
    """A building parameter ``[type, value]`` → value (a nav graph's are plain)."""
    return p[1] if isinstance(p, list) and len(p) == 2 and isinstance(p[0], int) else p


def _params(v: Any) -> dict[str, Any]:
    return {str(k): _value(x) for k, x in v.items()} if isinstance(v, dict) else {}


def _pick_level(data: dict[str, Any], level: str | None, r: Reader) -> tuple[str, dict[str, Any]] | None:
    levels = {k: v for k, v in data["levels"].items() if isinstance(v, dict)}
    names = list(levels)
    if level is None:
        with_lanes = [k for k in names if levels[k].get("lanes")]
        if not with_lanes:
            r.error("levels", "no level has lanes: nothing to navigate")
            return None
        level = with_lanes[0]
        if len(names) > 1:
            r.warn("levels", f"levels {', '.join(names)}: reading {level!r} (choose one with --level)")
    if level not in levels:
        r.error("levels", f"no level {level!r}; the file has {', '.join(names) or 'none'}")
        return None
    return level, levels[level]


def rmf_to_dict(
    data: dict[str, Any], source: str, notes: list, level: str | None = None, graph: int | None = None
) -> dict[str, Any]:
    """The human-format data of one level and lane graph of an RMF file; warnings appended to ``notes``,
    refused items raised as ``MapValidationError``."""
    r = Reader(source)
    picked = _pick_level(data, level, r)
    r.stop_if_failed()
    assert picked is not None
    lname, lv = picked
    verts = r.items(lv.get("vertices"), f"level {lname}", "vertices")
    lanes = r.items(lv.get("lanes"), f"level {lname}", "lanes")
    building = any(isinstance(v, list) and len(v) >= 4 for v in verts)
    if building:
        chosen, g = _graph_lanes(lanes, graph, lname, r)
        to_m = _frame(data, lv, verts, chosen, lname, r)
    else:
        if graph is not None:
            r.error("graphs", "a nav graph file holds one lane graph: --graph applies to a .building.yaml")
        chosen, g, to_m = list(enumerate(lanes)), None, (lambda x, y: (float(x), float(y)))
    r.stop_if_failed()
    nodes, index_name, position = _nodes(verts, chosen, building, to_m, lname, r)
    directed = _lanes(chosen, index_name, building, r)
    r.stop_if_failed()
    directed, nodes = merge_coincident(directed, nodes, r, "lane")
    # a building says which lanes run both ways; a nav graph writes a two-way lane as two directed ones
    edges = pair_directed(directed, position, r, "lane", pair=not building)
    notes.extend(r.problems)
    base = str(data.get("building_name") or data.get("name") or "rmf")
    single = len([v for v in data["levels"].values() if isinstance(v, dict)]) == 1 and not building
    label = base if single else f"{base} {lname}" + (f" graph {g}" if g is not None else "")
    return {
        "name": label,
        "source": source,
        "nodes": nodes,
        "edges": edges,
        "extra": {"format": "rmf-building" if building else "rmf-nav-graph", "level": lname}
        | (
            {"graph": g, "coordinate_system": data.get("coordinate_system") or "reference_image (legacy)"}
            if building
            else {}
        ),
    }


def _graph_lanes(lanes: list[Any], graph: int | None, lname: str, r: Reader) -> tuple[list[tuple[int, Any]], int]:
    by_graph: dict[int, list[tuple[int, Any]]] = {}
    for k, lane in enumerate(lanes):
        params = _params(lane[2]) if isinstance(lane, list) and len(lane) > 2 else {}
        gi = params.get("graph_idx", 0)
        by_graph.setdefault(gi if isinstance(gi, int) else -1, []).append((k, lane))
    graphs = sorted(g for g in by_graph if g >= 0)
    if graph is None:
        graph = graphs[0] if graphs else 0
        if len(graphs) > 1:
            r.warn(
                f"level {lname}",
                f"lane graphs {', '.join(map(str, graphs))}: reading graph {graph} (choose one with --graph)",
            )
    if graph not in by_graph:
        r.error(f"level {lname}", f"no lane graph {graph}; the level has {', '.join(map(str, graphs)) or 'none'}")
        return [], graph
    return by_graph[graph], graph


def _frame(
    data: dict[str, Any], lv: dict[str, Any], verts: list[Any], chosen: list[tuple[int, Any]], lname: str, r: Reader
):
    """The function (x, y) → metres of a building level, by its coordinate system."""
    system = data.get("coordinate_system")
    item = f"level {lname}"
    if system is None:
        system = "reference_image"
        r.warn("coordinate_system", "absent: read as reference_image (rmf's legacy default: pixels, y down)")
    if system not in _SYSTEMS:
        r.error("coordinate_system", f"{shown(system)} is not one of {', '.join(_SYSTEMS)}")
        return None
    if system == "cartesian_meters":
        return lambda x, y: (float(x), float(y))
    if system == "wgs84":
        first = next(
            (
                verts[i]
                for _, lane in chosen
                if isinstance(lane, list)
                for i in lane[:1]
                if isinstance(i, int) and 0 <= i < len(verts)
            ),
            None,
        )
        if first is None or not (
            isinstance(first, list) and len(first) >= 2 and all(is_finite_number(c) for c in first[:2])
        ):
            return None  # the vertex's own error says what is wrong
        lon0, lat0 = float(first[0]), float(first[1])
        k = math.cos(math.radians(lat0))
        r.warn(
            "coordinate_system",
            f"wgs84: longitude and latitude [deg] converted to metres east and north of "
            f"({lon0:.6f}, {lat0:.6f}) by a local equirectangular projection",
        )
        return lambda x, y: (
            math.radians(float(x) - lon0) * EARTH_RADIUS_M * k,
            math.radians(float(y) - lat0) * EARTH_RADIUS_M,
        )
    scales = []
    for k, m in enumerate(r.items(lv.get("measurements"), item, "measurements")):
        try:
            a, b, params = m[0], m[1], _params(m[2])
            px = math.dist(verts[a][:2], verts[b][:2])
            dist = params["distance"]
        except (TypeError, IndexError, KeyError, OverflowError, ValueError):
            r.error(f"{item} measurement #{k}", f"needs two vertex indices and a distance [got {shown(m)}]")
            continue
        if not (is_finite_number(dist) and dist > 0 and px > 0):
            r.error(f"{item} measurement #{k}", f"distance {shown(dist)} m over {px:g} px gives no scale")
            continue
        scales.append(dist / px)
    if not scales:
        if not r.failed:
            r.error(item, "has no measurements: the drawing's scale (metres per pixel) is unknown")
        return None
    s = sum(scales) / len(scales)
    r.warn(
        item,
        f"pixels of the drawing: {s:.6g} m per pixel (the mean of {len(scales)} measurement(s)), y flipped "
        "(the image's y points down)",
    )
    return lambda x, y: (float(x) * s, -float(y) * s)


def _nodes(verts: list[Any], chosen: list[tuple[int, Any]], building: bool, to_m, lname: str, r: Reader):
    used: list[int] = []
    for k, lane in chosen:
        if not (isinstance(lane, list) and len(lane) >= 2):
            r.error(f"lane {k}", f"must be [from, to, {{params}}] [got {shown(lane)}]")
            continue
        for i in lane[:2]:
            if not (isinstance(i, int) and not isinstance(i, bool) and 0 <= i < len(verts)):
                r.error(f"lane {k}", f"vertex {shown(i)} is not one of the level's {len(verts)} vertices")
            elif i not in used:
                used.append(i)
    names, rows, unnamed = [], [], []
    for i in sorted(used):
        v = verts[i]
        ok = isinstance(v, list) and len(v) >= 2 and all(is_finite_number(c) for c in v[:2])
        if not ok:
            r.error(f"vertex {i}", f"needs finite x and y [got {shown(v)}]")
            continue
        params = _params(v[4] if building and len(v) > 4 else v[2] if not building and len(v) > 2 else {})
        name = str(v[3]) if building and len(v) > 3 and v[3] else str(params.pop("name", "") or "")
        params.pop("name", None)
        if not name:
            unnamed.append(i)
            name = str(i)
        x, y = to_m(v[0], v[1])
        names.append(name)
        rows.append((i, x, y, params))
    if unnamed:
        shown_ids = ", ".join(map(str, unnamed[:12])) + (", …" if len(unnamed) > 12 else "")
        r.warn(f"level {lname}", f"{len(unnamed)} vertices have no name: named by their index ({shown_ids})")
    names = r.unique(names, "vertex")
    index_name = {i: n for (i, *_), n in zip(rows, names)}
    nodes = [{"name": n, "x": x, "y": y} | ({"extra": p} if p else {}) for (i, x, y, p), n in zip(rows, names)]
    return nodes, index_name, {n: (x, y) for (i, x, y, _), n in zip(rows, names)}


def _lanes(chosen: list[tuple[int, Any]], index_name: dict[int, str], building: bool, r: Reader) -> list[Directed]:
    out = []
    for k, lane in chosen:
        if not (
            isinstance(lane, list) and len(lane) >= 2 and all(isinstance(i, int) and i in index_name for i in lane[:2])
        ):
            continue  # refused above
        params = _params(lane[2]) if len(lane) > 2 else {}
        two_way = bool(params.get("bidirectional", params.get("is_bidirectional", False)))
        # ours, where topotrack wrote the graph: the edge's name and this way's weight
        eid, w = params.pop("edge_id", None), params.pop("weight", None)
        if w is not None and not (is_finite_number(w) and w >= 0):
            r.error(f"lane {k}", f"weight must be a number ≥ 0 [got {shown(w)}]")
            continue
        out.append(
            Directed(
                str(eid) if eid else f"lane{k}",
                index_name[lane[0]],
                index_name[lane[1]],
                weight=None if w is None else float(w),
                extra=params,
                two_way=two_way,
            )
        )
    return out


def map_to_rmf(m: TopoMap, level: str = "L1") -> dict[str, Any]:
    """The map as an RMF nav graph (what ``building_map_generator nav`` writes): every node a vertex, every way of
    an edge a lane (a two-way edge as two, as the generator writes a bidirectional lane), with our edge's name
    (``edge_id``) and that way's weight (``weight``) as lane parameters rmf passes over. Tracks are straight
    in a nav graph: a curved edge's control points are not written."""
    index = {n.name: k for k, n in enumerate(m.nodes)}
    vertices = [[n.x, n.y, {"name": n.name, **n.extra}] for n in m.nodes]
    lanes = []
    for e in m.edges:
        extra = dict(e.extra)
        fwd, bwd = (
            (dict(extra.get("forward") or {}), dict(extra.get("backward") or {}))
            if "forward" in extra
            else (extra, dict(extra))
        )
        lanes.append([index[e.start], index[e.end], {**fwd, "edge_id": e.id, "weight": e.forward_weight}])
        if e.backward_weight is not None:
            bid = bwd.pop("id", e.id)
            lanes.append([index[e.end], index[e.start], {**bwd, "edge_id": bid, "weight": e.backward_weight}])
    return {"building_name": m.name, "levels": {level: {"vertices": vertices, "lanes": lanes}}}
