"""Control points spread over a track: annex G's rose tour with a given number of points.

The thesis drove the factory's rose tour A→F→E→D→A with 17, 41 and 124 control points (annex
G): the nodes, aid points around the centre node, and points spread evenly over the rest of
the track, split between its stretches by length.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .waypoints import Waypoints

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..maps.track import TrackPath

__all__ = ["allocate", "rose_waypoints", "spread_waypoints"]


def allocate(total: int, lengths: np.ndarray) -> np.ndarray:
    """Largest-remainder split of ``total`` interior points over edges by length."""
    share = total * lengths / lengths.sum()
    k = np.floor(share).astype(int)
    for j in np.argsort(-(share - k))[: total - k.sum()]:
        k[j] += 1
    return k


def rose_waypoints(
    m: TopoMap,
    route,
    path: TrackPath,
    n_points: int,
    aid_m: float | None,
    rotate_centre: bool = False,
    centre: str = "M",
) -> Waypoints:
    """Annex G's control points on the tour, ``n_points`` in all: the nodes (at each interior pass
    through ``centre``, two aid points ``aid_m`` along the track before and after it instead, or
    the node itself with a turn in place if ``rotate_centre``), plus points spread evenly over the
    rest of the track, split between its stretches by length."""
    node_s = np.asarray(path.node_s, dtype=float)
    fixed: list[tuple[float, str, str | None]] = []
    gaps: list[bool] = []  # per interval between consecutive fixed points: may hold control points
    for j, s0 in enumerate(node_s):
        name = path.nodes[j]
        if name == centre and aid_m is not None and 0 < j < len(node_s) - 1:
            fixed += [(s0 - aid_m, "aid", None), (s0 + aid_m, "aid", None)]
            gaps += [False, True]
        else:
            fixed.append((float(s0), "node", name))
            gaps.append(True)
    gaps = gaps[: len(fixed) - 1]
    starts = np.array([f[0] for f in fixed])
    if np.any(np.diff(starts) <= 0):
        raise ValueError(f"aid points {aid_m} m from {centre} overlap a neighbouring node")
    lengths = np.diff(starts) * np.array(gaps, dtype=float)
    extra = n_points - len(fixed)
    if extra < 0:
        raise ValueError(f"{n_points} control points cannot hold the tour's {len(fixed)} nodes and aid points")
    interior = allocate(extra, lengths) if extra else np.zeros(len(lengths), dtype=int)
    pts: list[tuple[float, str, str | None]] = []
    for k, f in enumerate(fixed):
        pts.append(f)
        if k < len(lengths) and interior[k]:
            pts += [(float(v), "control", None) for v in np.linspace(starts[k], starts[k + 1], interior[k] + 2)[1:-1]]
    xy = np.array([path.point_at(v) for v, _, _ in pts])
    xy.setflags(write=False)
    kinds = tuple(k for _, k, _ in pts)
    nodes = tuple(n for _, _, n in pts)
    rotate = tuple(rotate_centre and n == centre for n in nodes)
    return Waypoints(xy, kinds, nodes, (None,) * len(xy), rotate, (0.0,) * len(xy))


def spread_waypoints(base: Waypoints, route, path: TrackPath, n_points: int) -> Waypoints:
    """``base`` (a route's nodes and aid points, in order along ``path``) with control points added evenly
    over the track between them, split by length, up to ``n_points`` in all (``base`` unchanged when it
    already holds that many): the thesis' transports at their own point counts (section 4.5)."""
    node_s = np.asarray(path.node_s, dtype=float)
    s, j = [], 0
    for k, (x, y) in enumerate(base.xy):
        if base.kind[k] not in ("node", "aid") or base.node[k] != path.nodes[j]:
            raise ValueError(
                f"spread_waypoints takes a route's nodes and aid points in order [got {base.kind[k]} "
                f"point {k} for {base.node[k]!r}, expected {path.nodes[j]!r}]"
            )
        # a node's aid points lie within a few τ of it along the track: located near it, not across a crossing
        s.append(
            node_s[j] if base.kind[k] == "node" else path.locate(float(x), float(y), hint_s=node_s[j], window_m=0.5)[0]
        )
        last_aid = base.kind[k] == "aid" and (k + 1 == len(base) or base.node[k + 1] != base.node[k])
        j += base.kind[k] == "node" or last_aid
    starts = np.asarray(s, dtype=float)
    # never between the two aid points of one node: that arc is the corner's
    open_gap = np.array(
        [
            not (base.kind[k] == base.kind[k + 1] == "aid" and base.node[k] == base.node[k + 1])
            for k in range(len(base) - 1)
        ],
        dtype=float,
    )
    lengths = np.maximum(np.diff(starts), 0.0) * open_gap
    extra = n_points - len(base)
    if extra <= 0 or lengths.sum() <= 0:
        return base
    interior = allocate(extra, lengths)
    xy, kind, node, edge, rotate, turn = [], [], [], [], [], []
    for k in range(len(base)):
        xy.append(base.xy[k])
        kind.append(base.kind[k])
        node.append(base.node[k])
        edge.append(base.edge[k])
        rotate.append(base.rotate[k])
        turn.append(base.turn_deg[k])
        if k < len(lengths) and interior[k]:
            for v in np.linspace(starts[k], starts[k + 1], interior[k] + 2)[1:-1]:
                j = min(int(np.searchsorted(node_s, v, side="right")) - 1, len(route.edges) - 1)
                xy.append(np.asarray(path.point_at(float(v))))
                kind.append("control")
                node.append(None)
                edge.append(route.edges[max(j, 0)].id)
                rotate.append(False)
                turn.append(0.0)
    arr = np.array(xy, dtype=float)
    arr.setflags(write=False)
    return Waypoints(arr, tuple(kind), tuple(node), tuple(edge), tuple(rotate), tuple(turn))
