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

__all__ = ["allocate", "rose_waypoints"]


def allocate(total: int, lengths: np.ndarray) -> np.ndarray:
    """Largest-remainder split of ``total`` interior points over edges by length."""
    share = total * lengths / lengths.sum()
    k = np.floor(share).astype(int)
    for j in np.argsort(-(share - k))[: total - k.sum()]:
        k[j] += 1
    return k


def rose_waypoints(m: TopoMap, route, path: TrackPath, n_points: int, aid_m: float | None,
                   rotate_centre: bool = False, centre: str = "M") -> Waypoints:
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
            pts += [(float(v), "control", None)
                    for v in np.linspace(starts[k], starts[k + 1], interior[k] + 2)[1:-1]]
    xy = np.array([path.point_at(v) for v, _, _ in pts])
    xy.setflags(write=False)
    kinds = tuple(k for _, k, _ in pts)
    nodes = tuple(n for _, _, n in pts)
    rotate = tuple(rotate_centre and n == centre for n in nodes)
    return Waypoints(xy, kinds, nodes, (None,) * len(xy), rotate, (0.0,) * len(xy))
