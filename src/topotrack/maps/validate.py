"""Checks of a map as read from a file, before it becomes a :class:`~topotrack.maps.model.TopoMap`.

Every problem is collected (not only the first) and names the file, the item and the value,
so that ``topotrack map validate FILE`` can print them all. Nothing is repaired here: a map
that breaks a rule is refused, and a map author fixes the file (recording the fix in its
``corrections`` list, as the built-in maps do).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Mapping
from itertools import groupby
from typing import Any

import numpy as np

from ..errors import shown
from .bulk import RUN, edge_run, node_run
from .checks import (
    END_TOLERANCE_M,
    MAX_COORDINATE_M,
    MAX_DIFFICULTY,
    MAX_TURN_AT_CONTROL_POINT_DEG,
    MAX_WEIGHT,
    MIN_STEP_M,
    Collector,
    Keys,
    Problem,
    check_track_shape,
    extra_table,
    fmt_point,
    is_table,
    number,
    points,
)
from .columns import EdgeColumns, NodeColumns
from .model import weight_from_difficulty

__all__ = [
    "Problem",
    "check_map_data",
    "check_map_columns",
    "END_TOLERANCE_M",
    "MAX_TURN_AT_CONTROL_POINT_DEG",
    "MAX_DIFFICULTY",
    "MAX_COORDINATE_M",
    "MAX_WEIGHT",
    "MIN_STEP_M",
]

_MAP_KEYS = Keys("name", "description", "source", "corrections", "nodes", "edges", "extra")
_NODE_KEYS = Keys("name", "x", "y", "extra")
_EDGE_KEYS = Keys(
    "id",
    "start",
    "end",
    "forward_weight",
    "backward_weight",
    "difficulty",
    "preferred",
    "one_way",
    "points",
    "extra",
)
_CORRECTION_KEYS = Keys("item", "table", "printed", "used", "why")
_PREFERRED = ("forward", "backward", "none")


def check_map_data(data: Any, source: str) -> tuple[list[Problem], dict[str, Any] | None]:
    """Check a map given as plain data (as read from TOML, YAML or JSON).

    Returns every problem found and, when there is no error, the normalised data
    (weights computed from ``difficulty`` where given, points as float pairs).
    """
    problems, checked = check_map_columns(data, source)
    if checked is None:
        return problems, None
    out, nodes, edges = checked
    return problems, out | {"nodes": nodes.as_dicts(), "edges": edges.as_dicts()}


def check_map_columns(
    data: Any, source: str
) -> tuple[list[Problem], tuple[dict[str, Any], NodeColumns, EdgeColumns] | None]:
    """:func:`check_map_data` with the normalised items in columns: every problem and, when there is no
    error, (the map's own normalised keys, its nodes, its edges)."""
    c = Collector(source)
    if not is_table(data):
        c.error("map", f"must be a table of name, nodes and edges [got {type(data).__name__}]")
        return c.problems, None
    out = check_header(c, data)
    nodes = check_nodes(c, data.get("nodes"))
    edges_raw = data.get("edges")
    if not isinstance(edges_raw, list):
        c.error("map", "needs a list 'edges'")
        edges_raw = []
    edges = check_edges(c, edges_raw, nodes)
    return finish(c, out, nodes, edges)


def finish(
    c: Collector, out: dict[str, Any], nodes: NodeColumns, edges: EdgeColumns
) -> tuple[list[Problem], tuple[dict[str, Any], NodeColumns, EdgeColumns] | None]:
    """The checks of the whole map once its items are read: a node no edge reaches is a warning; then
    every problem and, when none is an error, the map's keys, nodes and edges."""
    used = np.zeros(len(nodes.names) + 1, dtype=bool)  # by node row; the last stands for "no such node"
    for rows in edges.node_rows():
        used[rows] = True
    for row in np.flatnonzero(~used[:-1]).tolist():
        c.warning(f"node {nodes.names[row]!r}", "no edge reaches this node")
    if any(p.severity == "error" for p in c.problems):
        return c.problems, None
    return c.problems, (out, nodes, edges)


def check_nodes(c: Collector, nodes_raw: Any) -> NodeColumns:
    """The node list, normalised (a node whose coordinates are wrong is recorded without them)."""
    if not isinstance(nodes_raw, list) or not nodes_raw:
        c.error("map", "needs a non-empty list 'nodes'")
        nodes_raw = []
    nodes = NodeColumns(len(nodes_raw))
    in_runs(
        len(nodes_raw),
        lambda first, last: node_run(nodes_raw[first:last], nodes),
        lambda k: _check_node(c, k + 1, nodes_raw[k], nodes),
    )
    return nodes.done()


def check_edges(c: Collector, edges_raw: list[Any], nodes: NodeColumns) -> EdgeColumns:
    """Every edge, stretches of plain ones at once (:mod:`.bulk`), normalised."""
    xy_nodes = nodes.coordinates()
    return record_edges(
        c,
        len(edges_raw),
        nodes,
        lambda first, last, cols, seen: edge_run(edges_raw[first:last], nodes, xy_nodes, cols, seen),
        edges_raw.__getitem__,
    )


#: what a run's check gives (:func:`~.bulk.node_run`): by item, plain and valid; and the recorder of a
#: stretch of those, by its bounds within the run
Recorder = Callable[[int, int], None]
RunCheck = Callable[[int, int], tuple[list[bool], Recorder]]


def in_runs(n: int, check_run: RunCheck, check_one: Callable[[int], None]) -> None:
    """Items 0 … n−1 in order, in runs of :data:`~.bulk.RUN`: ``check_run(first, last)`` says which items of
    the run are plain and valid and records each stretch of those at once; every other item goes, in its
    place, to ``check_one(k)``: every check, which alone writes messages. (A run of one item is a run:
    one path for every list.)"""
    for first in range(0, n, RUN):
        ok, record = check_run(first, min(first + RUN, n))
        k = 0
        for plain, group in groupby(ok):
            size = sum(1 for _ in group)
            if plain:
                record(k, k + size)
            else:
                for j in range(first + k, first + k + size):
                    check_one(j)
            k += size


def record_edges(
    c: Collector,
    n: int,
    nodes: NodeColumns,
    check_run: Callable[[int, int, EdgeColumns, set[str]], tuple[list[bool], Recorder]],
    edge: Callable[[int], Any],
) -> EdgeColumns:
    """The ``n`` edges ``edge(0)``, ``edge(1)``, ... checked by :func:`in_runs`, ``check_run(first, last,
    edges, seen)`` finding the plain, valid ones with new ids (not in ``seen``, the ids recorded so far,
    which its recorder adds them to: :func:`~.bulk.edge_run`); every other edge goes through every check."""
    edges, seen_edges = EdgeColumns(n), set()
    in_runs(
        n,
        lambda first, last: check_run(first, last, edges, seen_edges),
        lambda k: check_edge(c, k + 1, edge(k), nodes, seen_edges, edges),
    )
    return edges.done()


def check_header(c: Collector, data: Mapping[str, Any]) -> dict[str, Any]:
    """The map's own keys: name, description, source, extra, corrections; the normalised map without its
    items."""
    c.unknown_keys("map", data, _MAP_KEYS)
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        c.error("map", f"needs a non-empty 'name' [got {shown(name)}]")
    out: dict[str, Any] = {
        "name": name,
        "description": data.get("description", ""),
        "source": data.get("source", ""),
        "extra": extra_table(c, "map", data),
        "corrections": [],
        "nodes": [],
        "edges": [],
    }
    for key in ("description", "source"):
        if not isinstance(out[key], str):
            c.error("map", f"{key} must be text [got {shown(out[key])}]")
    out["corrections"] = _check_corrections(c, data.get("corrections", []))
    return out


def _check_corrections(c: Collector, corrections: Any) -> list[dict[str, Any]]:
    """The ``[[corrections]]`` list (item, table, printed, used, why), normalised."""
    out: list[dict[str, Any]] = []
    if not isinstance(corrections, list):
        c.error("corrections", "must be a list of tables")
        return out
    for k, corr in enumerate(corrections, start=1):
        item = f"correction {k}"
        if not is_table(corr):
            c.error(item, f"must be a table [got {shown(corr)}]")
            continue
        c.unknown_keys(item, corr, _CORRECTION_KEYS)
        for key in ("item", "printed", "used", "why"):
            if not isinstance(corr.get(key), str):
                c.error(item, f"needs text {key!r} [got {shown(corr.get(key))}]")
        out.append({k2: corr.get(k2, "") for k2 in _CORRECTION_KEYS})
    return out


def _check_node(c: Collector, k: int, node: Any, nodes: NodeColumns) -> None:
    """Node #``k``, every check with its messages; recorded unless it has no usable name."""
    if not is_table(node):
        c.error(f"node #{k}", f"must be a table with name, x, y [got {shown(node)}]")
        return
    nname = node.get("name")
    item = f"node {nname!r}" if isinstance(nname, str) else f"node #{k}"
    c.unknown_keys(item, node, _NODE_KEYS)
    if not isinstance(nname, str) or not nname:
        c.error(item, f"needs a non-empty text 'name' [got {shown(nname)}]")
        return
    x, y = number(c, item, node, "x"), number(c, item, node, "y")
    if nname in nodes.rows:
        c.error(item, f"duplicate node name {nname!r} (node #{k})")
        return
    nodes.add(nname, x, y, extra_table(c, item, node))


def _edge_ends(
    c: Collector, item: str, edge: Mapping[str, Any], nodes: NodeColumns
) -> list[tuple[float, float] | None]:
    """The positions of an edge's start and end nodes (``None`` where unknown, with close names suggested)."""
    ends: list[tuple[float, float] | None] = []
    for key in ("start", "end"):
        nref = edge.get(key)
        if not isinstance(nref, str):
            c.error(item, f"needs a node name {key!r} [got {shown(nref)}]")
            ends.append(None)
        elif nref not in nodes.rows:
            close = difflib.get_close_matches(nref, list(nodes.rows), n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
            c.error(item, f"{key} node {nref!r} is not in the node list{hint}")
            ends.append(None)
        else:
            ends.append(nodes.position(nref))
    return ends


def _edge_weights(
    c: Collector,
    item: str,
    edge: Mapping[str, Any],
    p_start: tuple[float, float] | None,
    p_end: tuple[float, float] | None,
    one_way: bool,
) -> tuple[float | None, float | None]:
    """The directed weights (ψ_if, ψ_fi): given, or from difficulty φ and the preferred direction
    (eq. 3.1–3.3: ψ = d (φ + ν), ν = 0.5 against the preferred direction)."""
    has_w = "forward_weight" in edge or "backward_weight" in edge
    has_phi = "difficulty" in edge or "preferred" in edge
    wf = wb = None
    if has_w and has_phi:
        c.error(item, "give either forward_weight/backward_weight or difficulty/preferred, not both")
    elif has_w:
        wf = number(c, item, edge, "forward_weight", nonneg=True, limit=MAX_WEIGHT, unit="")
        if one_way:
            if "backward_weight" in edge:
                c.error(item, "a one_way edge has no backward_weight")
        else:
            wb = number(c, item, edge, "backward_weight", nonneg=True, limit=MAX_WEIGHT, unit="")
    elif has_phi:
        phi = number(c, item, edge, "difficulty", nonneg=True, limit=MAX_WEIGHT, unit="")
        preferred = edge.get("preferred", "forward")
        if preferred not in _PREFERRED:
            c.error(item, f"preferred must be one of {', '.join(_PREFERRED)} [got {shown(preferred)}]")
        elif phi is not None and p_start is not None and p_end is not None:
            if phi > MAX_DIFFICULTY:
                c.warning(item, f"difficulty {phi:g} is above the thesis' range [0, {MAX_DIFFICULTY:g}]")
            d = math.dist(p_start, p_end)
            wf = weight_from_difficulty(d, phi, against_preferred=preferred == "backward")
            wb = None if one_way else weight_from_difficulty(d, phi, against_preferred=preferred == "forward")
    else:
        c.error(item, "needs forward_weight and backward_weight (or difficulty and preferred)")
    return wf, wb


def _edge_points(
    c: Collector,
    item: str,
    edge: Mapping[str, Any],
    p_start: tuple[float, float] | None,
    p_end: tuple[float, float] | None,
) -> list[tuple[float, float]] | None:
    """The track's control points (the straight line between the nodes if none are given), checked
    for shape and for starting and ending on the edge's nodes."""
    if "points" in edge:
        pts = points(c, item, edge["points"])
    elif p_start is not None and p_end is not None:
        pts = [p_start, p_end]  # no control points given: the track is the straight line
    else:
        pts = None
    if pts is None:
        return None
    check_track_shape(c, item, pts)
    for label, node_key, p_node, p_track in (("starts", "start", p_start, pts[0]), ("ends", "end", p_end, pts[-1])):
        if p_node is None:
            continue
        gap = math.dist(p_node, p_track)
        if gap > END_TOLERANCE_M:
            c.error(
                item,
                f"track {label} {gap * 1000:.1f} mm from its {node_key} node {edge[node_key]!r}: "
                f"point {fmt_point(p_track)}, node {fmt_point(p_node)} (tolerance {END_TOLERANCE_M * 1000:g} mm)",
            )
    return pts


def check_edge(c: Collector, k: int, edge: Any, nodes: NodeColumns, seen_edges: set[str], edges: EdgeColumns) -> None:
    """Edge #``k``, every check with its messages; recorded unless it cannot be read at all."""
    if not is_table(edge):
        c.error(f"edge #{k}", f"must be a table [got {shown(edge)}]")
        return
    eid = edge.get("id")
    item = f"edge {eid}" if isinstance(eid, str) and eid else f"edge #{k}"
    c.unknown_keys(item, edge, _EDGE_KEYS)
    if not isinstance(eid, str) or not eid:
        c.error(item, f"needs a non-empty text 'id' [got {shown(eid)}]")
        return
    if eid in seen_edges:
        c.error(item, f"duplicate edge id {eid!r} (edge #{k})")
        return
    seen_edges.add(eid)
    p_start, p_end = _edge_ends(c, item, edge, nodes)
    one_way = edge.get("one_way", False)
    if not isinstance(one_way, bool):
        c.error(item, f"one_way must be true or false [got {shown(one_way)}]")
        one_way = False
    wf, wb = _edge_weights(c, item, edge, p_start, p_end, one_way)
    pts = _edge_points(c, item, edge, p_start, p_end)
    edges.add(eid, edge.get("start"), edge.get("end"), wf, wb, pts, extra_table(c, item, edge), nodes)
