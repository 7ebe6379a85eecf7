"""The painted track: a smooth line through every edge's control points.

Interpolation: per edge, a parametric cubic spline x(u), y(u) through the control points,
with u the cumulative chord length (so that u is close to arc length and the spline does not
overshoot between unevenly spaced points), C² inside an edge. Its end tangents are clamped:

- where the track runs on through a node (two edge ends whose own end directions differ by
  less than :data:`JOIN_MAX_DEG`, each the other's best match, or a fork of several such
  ends), all of them share one tangent, so the track has no kink there (C¹ across nodes);
  a straight edge (control points collinear within 1°) keeps its own direction and a curved
  edge that continues it adopts that direction — an arc leaving a straight line is tangent
  to it, which is how such tracks are painted;
- elsewhere (a corner, a dead end) an end keeps its own direction: the chord for a straight
  edge, the not-a-knot spline's end derivative otherwise.

Why not a single global spline or Catmull-Rom: edges are planned and driven one at a time
and a map can cross itself (the factory's rose at node M), so each edge must be its own
curve; Catmull-Rom is only C¹ inside an edge, and the line follower feels curvature jumps.

>>> from topotrack.maps import load_map
>>> t = load_map("piping").tracks["T1"]
>>> round(t.length_m, 9), t.point_at(2.5)
(5.0, (0.5, 6.0))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import CubicSpline

if TYPE_CHECKING:
    from .model import Edge, TopoMap

__all__ = ["EdgeTrack", "TrackNetwork", "JOIN_MAX_DEG", "STRAIGHT_TOL_DEG"]

#: Largest turn between two edge ends at a node for the track to run on smoothly through it [deg].
JOIN_MAX_DEG = 25.0
#: An edge whose chords all head within this of its end-to-end chord is straight [deg].
STRAIGHT_TOL_DEG = 1.0
_DENSE_SPACING_M = 0.002


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.hypot(v[0], v[1]))
    return v / n


def _chord_params(p: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])


def _is_straight(p: np.ndarray) -> bool:
    d = np.diff(p, axis=0)
    overall = math.atan2(p[-1, 1] - p[0, 1], p[-1, 0] - p[0, 0])
    dev = (np.arctan2(d[:, 1], d[:, 0]) - overall + np.pi) % (2 * np.pi) - np.pi
    return bool(np.all(np.abs(dev) <= math.radians(STRAIGHT_TOL_DEG)))


def _own_tangents(p: np.ndarray, straight: bool) -> tuple[np.ndarray, np.ndarray]:
    if straight or len(p) == 2:
        t = _unit(p[-1] - p[0])
        return t, t
    spline = CubicSpline(_chord_params(p), p, bc_type="not-a-knot")
    u = _chord_params(p)
    return _unit(spline(u[0], 1)), _unit(spline(u[-1], 1))


@dataclass(frozen=True)
class _End:
    edge: int
    at_start: bool
    outward: np.ndarray  # unit vector pointing from the node into the edge
    straight: bool


class EdgeTrack:
    """The smooth track of one edge, from its start node (arc length 0) to its end node.

    Arc lengths ``s_m`` are measured from the start node, or from the end node when
    ``reversed=True`` (driving the edge end→start).
    """

    def __init__(self, edge: Edge, t_start: np.ndarray, t_end: np.ndarray, straight: bool):
        self.edge_id = edge.id
        self.straight = straight
        p = np.asarray(edge.points, dtype=float)
        u = _chord_params(p)
        self._spline = CubicSpline(u, p, bc_type=((1, t_start), (1, t_end)))
        self.start_tangent = t_start
        self.end_tangent = t_end
        n = max(int(math.ceil(u[-1] / _DENSE_SPACING_M)), 8 * (len(p) - 1))
        uu = np.unique(np.concatenate([np.linspace(0.0, u[-1], n + 1), u]))
        xy = self._spline(uu)
        self._u = uu
        self._xy = xy
        self._arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        self.length_m = float(self._arc[-1])
        self.knot_arc_m = np.interp(u, uu, self._arc)  # arc length at each control point

    def _u_at(self, s_m: float | np.ndarray, reversed: bool) -> np.ndarray:
        s = np.asarray(s_m, dtype=float)
        if reversed:
            s = self.length_m - s
        return np.interp(np.clip(s, 0.0, self.length_m), self._arc, self._u)

    def point_at(self, s_m: float, reversed: bool = False) -> tuple[float, float]:
        """The track point at arc length ``s_m`` [m] from the start (or from the end if ``reversed``)."""
        x, y = self._spline(self._u_at(s_m, reversed))
        return (float(x), float(y))

    def heading_at(self, s_m: float, reversed: bool = False) -> float:
        """Heading of the track [rad] at arc length ``s_m``, in the direction of travel."""
        dx, dy = self._spline(self._u_at(s_m, reversed), 1)
        return math.atan2(-dy, -dx) if reversed else math.atan2(dy, dx)

    def sample(self, spacing_m: float = 0.005, reversed: bool = False) -> np.ndarray:
        """Points along the track every ``spacing_m`` [m] (both ends included), shape (n, 2)."""
        n = max(1, int(math.ceil(self.length_m / spacing_m)))
        s = np.linspace(0.0, self.length_m, n + 1)
        pts = self._spline(self._u_at(s, False))
        return pts[::-1].copy() if reversed else pts


class TrackNetwork:
    """The smooth tracks of every edge of a map, with their tangents shared across nodes."""

    def __init__(self, topomap: TopoMap):
        self._index = {e.id: k for k, e in enumerate(topomap.edges)}
        pts = [np.asarray(e.points, dtype=float) for e in topomap.edges]
        straight = [_is_straight(p) for p in pts]
        own = [_own_tangents(p, s) for p, s in zip(pts, straight)]
        tangents = [[t0.copy(), t1.copy()] for t0, t1 in own]
        ends_at: dict[str, list[_End]] = {}
        for k, e in enumerate(topomap.edges):
            ends_at.setdefault(e.start, []).append(_End(k, True, own[k][0], straight[k]))
            ends_at.setdefault(e.end, []).append(_End(k, False, -own[k][1], straight[k]))
        self.joins: list[tuple[str, tuple[tuple[str, str], ...]]] = []
        for node, ends in ends_at.items():
            for group in self._groups(ends):
                ref = group[0].outward
                signs = [1.0 if float(np.dot(g.outward, ref)) >= 0 else -1.0 for g in group]
                chosen = [(s, g) for s, g in zip(signs, group) if g.straight] or list(zip(signs, group))
                axis = _unit(sum(s * g.outward for s, g in chosen))
                for s, g in zip(signs, group):
                    out = s * axis
                    if g.at_start:
                        tangents[g.edge][0] = out
                    else:
                        tangents[g.edge][1] = -out
                names = tuple((topomap.edges[g.edge].id, "start" if g.at_start else "end") for g in group)
                self.joins.append((node, names))
        self._tracks = [
            EdgeTrack(e, tangents[k][0], tangents[k][1], straight[k]) for k, e in enumerate(topomap.edges)
        ]

    @staticmethod
    def _groups(ends: list[_End]) -> list[list[_End]]:
        n = len(ends)
        parent = list(range(n))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        def turn(i: int, j: int) -> float:
            c = float(np.clip(np.dot(ends[i].outward, -ends[j].outward), -1.0, 1.0))
            return math.degrees(math.acos(c))

        for i in range(n):
            turns = [(turn(i, j), j) for j in range(n) if j != i]
            if not turns:
                continue
            best = min(t for t, _ in turns)
            for t, j in turns:
                if t > best + 1e-6 or t >= JOIN_MAX_DEG:
                    continue
                if ends[i].straight and ends[j].straight and t > STRAIGHT_TOL_DEG:
                    continue  # two straight lines meeting at an angle: a real corner
                parent[find(i)] = find(j)
        groups: dict[int, list[_End]] = {}
        for i in range(n):
            groups.setdefault(find(i), []).append(ends[i])
        return [g for g in groups.values() if len(g) > 1]

    def __getitem__(self, edge_id: str) -> EdgeTrack:
        return self._tracks[self._index[edge_id]]

    def __iter__(self):
        return iter(self._tracks)

    def __len__(self) -> int:
        return len(self._tracks)
