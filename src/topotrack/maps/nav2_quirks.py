"""Reading Nav2 route graphs as Nav2 reads them: it ignores edge geometry and does not check ids, so
files in the wild carry quirks a line-following track cannot take literally. Each function here
interprets one of them and says so through ``note(item, message)`` (a warning line naming the
item and what was done); :mod:`topotrack.maps.geojson` calls them for edges Nav2's tools wrote,
and :func:`our_directions` for a file topotrack wrote that Nav2's tools then edited.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from .validate import END_TOLERANCE_M

if TYPE_CHECKING:
    from .model import TopoMap

__all__ = ["nested", "fit_to_nodes", "unique_name", "our_directions", "track_length", "feature_ids"]


def nested(coords: Any) -> bool:
    """Coordinates nested one level deeper than a LineString's ([[[x, y], ...]]), judged by the first
    point alone (a map's worth of points must not be walked twice to find out); anything odd further in
    is left to the map checks, which name it."""
    first = coords[0] if isinstance(coords, list) and coords else None
    return isinstance(first, list) and bool(first) and isinstance(first[0], list)


def fit_to_nodes(
    pts: list[Any], a_xy: tuple[float, float], b_xy: tuple[float, float], item: str, a: str, b: str, note: Any
) -> list[Any]:
    """A Nav2 edge's geometry as Nav2 reads it: drawn backwards, reversed; not reaching its nodes, the
    straight line between them (Nav2 ignores the geometry, so the graph's costs never depended on it)."""
    try:
        gaps = (math.dist(pts[0][:2], a_xy), math.dist(pts[-1][:2], b_xy))
        back = (math.dist(pts[0][:2], b_xy), math.dist(pts[-1][:2], a_xy))
    except (TypeError, ValueError, OverflowError, IndexError):
        return pts  # bad points: the map checks name them
    if max(gaps) <= END_TOLERANCE_M:
        return pts
    if max(back) <= END_TOLERANCE_M:
        note(item, f"geometry drawn from node {b!r} to node {a!r}; reversed")
        return list(reversed(pts))
    where = "starts" if gaps[0] > END_TOLERANCE_M else "ends"
    gap, node = (gaps[0], a) if where == "starts" else (gaps[1], b)
    note(item, f"geometry {where} {gap:.3g} m from node {node!r}; the track is the straight line between its nodes")
    return [list(a_xy), list(b_xy)]


def unique_name(edge: dict[str, Any], taken: set[str], note: Any) -> None:
    """A Nav2 edge named by an id an earlier edge already has gets ``<id>_2`` (``_3``, …)."""
    name = edge["id"]
    if name in taken:
        k = 2
        while f"{name}_{k}" in taken:
            k += 1
        edge["id"] = f"{name}_{k}"
        note(f"edge feature id {name}", f"the id is used again by another edge; this one is named {edge['id']!r}")
    taken.add(edge["id"])


def track_length(points: list[Any]) -> float:
    """The length of a feature's polyline [m]; NaN for bad points (the map checks name them)."""
    try:
        return sum(math.dist(points[i], points[i + 1]) for i in range(len(points) - 1))
    except (TypeError, ValueError, OverflowError):
        return math.nan


def _same(a: Any, b: Any) -> bool:
    """Two weights equal to 1e-9 (relative); anything that is not a float-sized number only to itself."""
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9)
    except (TypeError, ValueError, OverflowError):
        return a == b


def our_directions(
    name: str, group: list[dict[str, Any]], note: Any
) -> tuple[dict[str, Any] | None, dict[str, Any] | None, Any, Any]:
    """The forward and backward features of an edge topotrack wrote, and their weights, after Nav2's tools
    edited the file. What wins: the first feature of each direction (a second one with the same name and
    direction is reported and left out); each feature's ``cost`` over our metadata weight (Nav2 plans with the
    cost; 0 lets the track length decide); the forward feature's geometry over the backward one's."""
    item = f"edge {name}"
    picked: dict[str, Any] = {}
    for way in ("forward", "backward"):
        feats = [g for g in group if g["meta"]["direction"] == way]
        if len(feats) > 1:
            note(
                item,
                f"{len(feats)} {way} features (ids {', '.join(str(g['fid']) for g in feats)}); the first "
                f"(id {feats[0]['fid']}) is used",
            )
        picked[way] = feats[0] if feats else None
    fwd, bwd = picked["forward"], picked["backward"]
    meta = (fwd or bwd)["meta"]
    weights = []
    for g, key in ((fwd, "forward_weight"), (bwd, "backward_weight")):
        w = meta.get(key)
        if g is not None and g["cost"] is not None and not _same(g["cost"], w):
            cost = g["cost"] if g["cost"] else track_length(g["points"])  # Nav2's 0: the distance decides
            note(
                item,
                f"{key.split('_')[0]} cost {g['cost']!r:.40} differs from the metadata's {key} {w!r:.40}; "
                f"the cost wins ({cost!r:.40}: it is what Nav2 plans with)",
            )
            w = cost  # a cost out of range is then named by the map checks
        weights.append(w)
    if fwd is not None and bwd is not None and bwd["points"] != list(reversed(fwd["points"])):
        note(item, "the backward feature's geometry is not the forward one reversed; the forward geometry is the track")
    return fwd, bwd, weights[0], weights[1]


def feature_ids(m: TopoMap) -> dict[tuple[str, bool], int]:
    """The Nav2 id of each way of each edge — ``(edge id, reversed)`` → the id of the directed ``LineString``
    feature driven that way: the one a Nav2 file gave it (``extra.nav2_ids``), else the one
    :func:`map_to_geojson` writes (counting on after the nodes, edge by edge, forward then back).

    >>> from topotrack.maps import load_map
    >>> feature_ids(load_map("factory"))[("T1", True)]
    14
    """
    out: dict[tuple[str, bool], int] = {}
    next_id = len(m.nodes)
    for e in m.edges:
        ids = list(e.extra.get("nav2_ids", []))
        for k, rev in enumerate([False] + ([True] if e.backward_weight is not None else [])):
            out[(e.id, rev)] = int(ids[k]) if k < len(ids) else next_id
            next_id += 1
    return out
