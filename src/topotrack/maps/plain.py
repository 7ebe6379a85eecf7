"""The plain map items, checked in one expression each: the fast path of :mod:`.validate`.

A node ``{name, x, y}`` and an edge ``{id, start, end, forward_weight, backward_weight[, two points]}``
whose every value is valid give no problem and are normalised here; anything else (a key more or
less, a wrong value) goes through :mod:`.validate`'s full checks, which alone write messages. A large
map is almost all plain items: this keeps its checks to a few dict and type tests per item (the full
path costs about ten function calls an item).
"""

from __future__ import annotations

import math
from typing import Any

from .checks import (
    END_TOLERANCE_M,
    MAX_COORDINATE_M,
    MAX_WEIGHT,
    MIN_STEP_M,
    PLAIN_EDGE_KEYS,
    PLAIN_NODE_KEYS,
    PLAIN_NUMBER_TYPES,
)
from .columns import EdgeColumns, NodeColumns

__all__ = ["plain_node", "plain_edge"]

_PLAIN_NODE = frozenset(PLAIN_NODE_KEYS)
_PLAIN_EDGE = frozenset(PLAIN_EDGE_KEYS)
_PLAIN_EDGE_POINTS = _PLAIN_EDGE | {"points"}  # as topotrack writes a straight edge: its two end points


def plain_node(node: Any, nodes: NodeColumns) -> bool:
    """A plain node, valid: record it and return True (nothing to say); otherwise False, untouched."""
    if type(node) is not dict or node.keys() != _PLAIN_NODE:
        return False
    name, x, y = node["name"], node["x"], node["y"]
    if (
        type(name) is not str
        or not name
        or name in nodes.rows
        or type(x) not in PLAIN_NUMBER_TYPES
        or type(y) not in PLAIN_NUMBER_TYPES
        or not (-MAX_COORDINATE_M <= x <= MAX_COORDINATE_M)
        or not (-MAX_COORDINATE_M <= y <= MAX_COORDINATE_M)
    ):
        return False  # (a NaN fails the range test: comparisons with it are false)
    nodes.add(name, float(x), float(y), {})
    return True


def plain_edge(edge: Any, nodes: NodeColumns, seen_edges: set[str], edges: EdgeColumns) -> bool:
    """A plain edge, valid (its track the straight line between two distinct node positions): record it
    and return True; otherwise False, nothing recorded."""
    if type(edge) is not dict or (edge.keys() != _PLAIN_EDGE and edge.keys() != _PLAIN_EDGE_POINTS):
        return False
    eid, a, b, wf, wb = edge["id"], edge["start"], edge["end"], edge["forward_weight"], edge["backward_weight"]
    if (
        type(eid) is not str
        or not eid
        or eid in seen_edges
        or type(wf) not in PLAIN_NUMBER_TYPES
        or type(wb) not in PLAIN_NUMBER_TYPES
        or not (0 <= wf <= MAX_WEIGHT)
        or not (0 <= wb <= MAX_WEIGHT)
    ):
        return False
    p_a, p_b = nodes.position(a) if type(a) is str else None, nodes.position(b) if type(b) is str else None
    if p_a is None or p_b is None:
        return False
    track = (p_a, p_b) if "points" not in edge else _two_points(edge["points"], p_a, p_b)
    if track is None or math.dist(*track) < MIN_STEP_M:
        return False
    seen_edges.add(eid)
    edges.add(eid, a, b, float(wf), float(wb), list(track), {}, nodes)
    return True


def _two_points(
    raw: Any, p_a: tuple[float, float], p_b: tuple[float, float]
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """A plain track of two [x, y] points, each within END_TOLERANCE_M of its node; else ``None``."""
    if type(raw) is not list or len(raw) != 2:
        return None
    out = []
    for p, node in zip(raw, (p_a, p_b)):
        if (
            type(p) not in (list, tuple)
            or len(p) != 2
            or type(p[0]) not in PLAIN_NUMBER_TYPES
            or type(p[1]) not in PLAIN_NUMBER_TYPES
            or not (-MAX_COORDINATE_M <= p[0] <= MAX_COORDINATE_M)
            or not (-MAX_COORDINATE_M <= p[1] <= MAX_COORDINATE_M)
        ):
            return None
        q = (float(p[0]), float(p[1]))
        if math.dist(q, node) > END_TOLERANCE_M:
            return None
        out.append(q)
    return out[0], out[1]
