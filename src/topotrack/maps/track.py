"""The painted track: a smooth line through every edge's control points.

Interpolation: per edge, a piecewise cubic Hermite curve through the control points
(parameter: cumulative chord length), with the tangent at each control point chosen
geometrically:

- where a straight run starts or ends (the next two chords, or the previous two, are
  collinear), the run's direction — so straights stay exactly straight and an arc meets
  them tangentially, as painted tracks are laid out;
- elsewhere, the tangent of the circle through the point and its two neighbours — so
  points sampled from a circular arc give that arc (within 0.6 mm for the thesis' 30°
  spacing on a 1 m radius); at an edge's ends, the circle through its first (last) three
  points.

The curve is C¹ (no kinks) and passes through every control point. Component-wise cubic
splines (C²) were tried first and rejected: they overshoot where an arc meets a straight,
by 17–21 mm on the piping map — as wide as the painted line. Edges are separate curves
because a map can cross itself (the factory's rose at node M).

At nodes, edge ends that continue each other share one tangent, so the track has no kink
across a node either: two ends join when each is the other's best match and their own end
directions differ by less than :data:`JOIN_MAX_DEG` (curved–curved) or
:data:`JOIN_STRAIGHT_MAX_DEG` (one straight: the curved edge adopts the straight's
direction); two straight edges meeting at an angle are a real corner and are left alone.
A fork (one end continued by several) shares one tangent among all of them.

>>> from topotrack.maps import load_map
>>> t = track_network(load_map("piping"))["T1"]
>>> round(t.length_m, 9), t.point_at(2.5)
(5.0, (0.5, 6.0))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ..errors import MapError
from ..kinematics import wrap_angle
from .junctions import junction_lines

if TYPE_CHECKING:
    from .model import Edge, TopoMap

#: the most samples of one edge's arc-length table (at 2 mm: edges up to 400 m are sampled in full)
_MAX_EDGE_SAMPLES = 200_000
#: the most samples a driven path may have (16 bytes each, and the simulator's geometry 64 more)
MAX_PATH_POINTS = 20_000_000

__all__ = [
    "EdgeTrack",
    "TrackNetwork",
    "track_network",
    "MAX_PATH_POINTS",
    "JOIN_MAX_DEG",
    "JOIN_STRAIGHT_MAX_DEG",
    "STRAIGHT_TOL_DEG",
]

#: Largest turn between two curved edge ends at a node for the track to run on through it [deg].
JOIN_MAX_DEG = 25.0
#: Largest turn between a straight and a curved edge end for the curve to adopt the straight's direction [deg].
JOIN_STRAIGHT_MAX_DEG = 10.0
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
    dev = wrap_angle(np.arctan2(d[:, 1], d[:, 0]) - overall)
    return bool(np.all(np.abs(dev) <= math.radians(STRAIGHT_TOL_DEG)))


def _circle_tangent(a: np.ndarray, b: np.ndarray, c: np.ndarray, at: int) -> np.ndarray:
    """Unit tangent, in the direction a→b→c, of the circle through a, b, c at point ``at`` (0, 1 or 2)."""
    ab, ac = b - a, c - a
    cross = ab[0] * ac[1] - ab[1] * ac[0]
    if abs(cross) <= 1e-12 * float(np.dot(ab, ab) + np.dot(ac, ac)):
        return _unit(c - a)
    d = 2.0 * cross
    ab2, ac2 = float(np.dot(ab, ab)), float(np.dot(ac, ac))
    centre = a + np.array([ac[1] * ab2 - ab[1] * ac2, ab[0] * ac2 - ac[0] * ab2]) / d
    r = (a, b, c)[at] - centre
    t = np.array([-r[1], r[0]]) if cross > 0 else np.array([r[1], -r[0]])  # counter-clockwise if turning left
    return _unit(t)


def _collinear(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    h1 = math.atan2(b[1] - a[1], b[0] - a[0])
    h2 = math.atan2(c[1] - b[1], c[0] - b[0])
    return abs(wrap_angle(h2 - h1)) <= math.radians(0.5 * STRAIGHT_TOL_DEG)


def _knot_tangents(p: np.ndarray) -> np.ndarray:
    """The geometric tangent at every control point (see the module docstring)."""
    n = len(p)
    if n == 2:
        t = _unit(p[1] - p[0])
        return np.array([t, t])
    out = np.empty_like(p)
    out[0] = _unit(p[1] - p[0]) if _collinear(p[0], p[1], p[2]) else _circle_tangent(p[0], p[1], p[2], 0)
    out[-1] = _unit(p[-1] - p[-2]) if _collinear(p[-3], p[-2], p[-1]) else _circle_tangent(p[-3], p[-2], p[-1], 2)
    for i in range(1, n - 1):
        back = i >= 2 and _collinear(p[i - 2], p[i - 1], p[i])
        fwd = i <= n - 3 and _collinear(p[i], p[i + 1], p[i + 2])
        if fwd and not back:
            out[i] = _unit(p[i + 1] - p[i])
        elif back and not fwd:
            out[i] = _unit(p[i] - p[i - 1])
        else:
            out[i] = _circle_tangent(p[i - 1], p[i], p[i + 1], 1)
    return out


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

    def __init__(self, edge: Edge, tangents: np.ndarray, straight: bool):
        self.edge_id = edge.id
        self.straight = straight
        p = np.asarray(edge.points, dtype=float)
        u = _chord_params(p)
        self._spline = CubicHermiteSpline(u, p, tangents)
        self.start_tangent = tangents[0]
        self.end_tangent = tangents[-1]
        # the arc-length table, every 2 mm but bounded: a kilometre-long edge would cost millions of samples
        n = max(min(int(math.ceil(u[-1] / _DENSE_SPACING_M)), _MAX_EDGE_SAMPLES), 8 * (len(p) - 1))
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


def track_network(topomap: TopoMap) -> TrackNetwork:
    """The smooth painted track of every edge of ``topomap``, built on first use and kept on the map."""
    net = topomap._cache.get("track_network")
    if net is None:
        net = topomap._cache["track_network"] = TrackNetwork(topomap)
    return net


class TrackNetwork:
    """The smooth tracks of every edge of a map, with their tangents shared across nodes."""

    def __init__(self, topomap: TopoMap):
        self._index = {e.id: k for k, e in enumerate(topomap.edges)}
        pts = [np.asarray(e.points, dtype=float) for e in topomap.edges]
        straight = [_is_straight(p) for p in pts]
        tangents = [_knot_tangents(p) for p in pts]
        own = [(t[0].copy(), t[-1].copy()) for t in tangents]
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
                        tangents[g.edge][-1] = -out
                names = tuple((topomap.edges[g.edge].id, "start" if g.at_start else "end") for g in group)
                self.joins.append((node, names))
        self._tracks = [EdgeTrack(e, tangents[k], straight[k]) for k, e in enumerate(topomap.edges)]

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
                n_straight = ends[i].straight + ends[j].straight
                limit = (JOIN_MAX_DEG, JOIN_STRAIGHT_MAX_DEG, STRAIGHT_TOL_DEG)[n_straight]
                if t > best + 1e-6 or t >= limit:
                    continue  # not the best match, or a real corner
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


class TrackPath:
    """The track along a sequence of directed edges, sampled densely: what a robot drives.

    Attributes:
        xy: points every ``spacing_m`` or less, shape (n, 2) [m].
        s: arc length at each point [m], from 0 to ``length_m``.
        node_s: arc length of each node passed, start and end included [m].
        nodes: the node names at ``node_s``.
        stretches: ``(edge_id, reversed, s_start, s_end)`` per edge driven.
        junctions: the other lines at each node (:func:`~topotrack.maps.junctions.junction_lines`):
            chords (x0, y0, x1, y1) [m] and where each node's start; none unless built from a map.

    :meth:`locate` finds the signed lateral offset (left of the direction of travel positive)
    and progress of a point; given the progress it had a moment ago (``hint_s``) it searches
    only nearby, so at a crossing (the factory's rose at M) it stays with the stretch being
    driven instead of jumping to the crossing one.
    """

    def __init__(
        self,
        xy: np.ndarray,
        node_s: np.ndarray,
        nodes: tuple[str, ...],
        stretches: tuple[tuple[str, bool, float, float], ...],
        junctions: tuple[np.ndarray, np.ndarray] | None = None,
    ):
        self.xy = np.ascontiguousarray(xy, dtype=float)
        self._cache: dict[str, Any] = {}  # what the simulator builds from the path on first use
        seg = np.hypot(*np.diff(self.xy, axis=0).T)
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.length_m = float(self.s[-1])
        self.node_s = np.asarray(node_s, dtype=float)
        self.nodes = nodes
        self.stretches = stretches
        self.junctions = junctions if junctions is not None else (np.zeros((0, 4)), np.zeros(len(nodes) + 1, np.int64))
        for a in (self.xy, self.s, self.node_s, *self.junctions):
            a.setflags(write=False)

    @classmethod
    def along(cls, topomap: TopoMap, start: str, edges, spacing_m: float = 0.002) -> TrackPath:
        """The path from node ``start`` along ``edges`` (``RouteEdge``-like: ``.id``, ``.reversed``), sampled
        every ``spacing_m``; ``MapError`` if that is more than ``MAX_PATH_POINTS`` samples."""
        length = sum(track_network(topomap)[re_.id].length_m for re_ in edges)
        if length / spacing_m > MAX_PATH_POINTS:
            raise MapError(
                f"map {topomap.name!r}: a path of {length:.6g} m sampled every {spacing_m:g} m would be "
                f"{length / spacing_m:.3g} points (at most {MAX_PATH_POINTS:,}: "
                f"{MAX_PATH_POINTS * spacing_m / 1000:g} km at that spacing)"
            )
        parts = []
        node_s = [0.0]
        names = [start]
        stretches = []
        s0 = 0.0
        here = start
        for re_ in edges:
            e = topomap.edge(re_.id)
            frm, to = (e.end, e.start) if re_.reversed else (e.start, e.end)
            if frm != here:
                raise ValueError(
                    f"map {topomap.name!r}: edge {'-' if re_.reversed else ''}{re_.id} starts at "
                    f"{frm!r}, not at {here!r} where the path has got to"
                )
            tr = track_network(topomap)[re_.id]
            n = max(2, int(math.ceil(tr.length_m / spacing_m)) + 1)
            s = np.linspace(0.0, tr.length_m, n)
            pts = (
                np.array([tr.point_at(float(v), reversed=re_.reversed) for v in s])
                if n < 64
                else tr._spline(tr._u_at(s, re_.reversed))
            )
            parts.append(pts if not parts else pts[1:])
            s0_next = s0 + tr.length_m
            stretches.append((re_.id, bool(re_.reversed), s0, s0_next))
            s0 = s0_next
            here = to
            node_s.append(s0)
            names.append(to)
        xy = np.concatenate(parts) if parts else np.array([topomap.node(start).xy, topomap.node(start).xy])
        junctions = junction_lines(topomap, track_network(topomap), names, [re_.id for re_ in edges])
        path = cls(xy, np.array(node_s), tuple(names), tuple(stretches), junctions)
        # the sampled polyline is a hair shorter than the curve: put the marks on the polyline's scale
        if stretches:
            scale = path.length_m / s0
            path.node_s.setflags(write=True)
            path.node_s[:] = np.array(node_s) * scale
            path.node_s.setflags(write=False)
            path.stretches = tuple((i, r, a * scale, b * scale) for i, r, a, b in stretches)
        return path

    @classmethod
    def from_route(cls, topomap: TopoMap, route, spacing_m: float = 0.002) -> TrackPath:
        """The path of a planned :class:`~topotrack.planning.routes.Route`."""
        return cls.along(topomap, route.nodes[0], route.edges, spacing_m)

    def point_at(self, s_m: float) -> tuple[float, float]:
        """The point at arc length ``s_m`` [m] (clamped to the path)."""
        return (float(np.interp(s_m, self.s, self.xy[:, 0])), float(np.interp(s_m, self.s, self.xy[:, 1])))

    def heading_at(self, s_m: float) -> float:
        """Heading of the path [rad] at arc length ``s_m``."""
        k = int(np.clip(np.searchsorted(self.s, s_m, side="right") - 1, 0, len(self.s) - 2))
        d = self.xy[k + 1] - self.xy[k]
        return math.atan2(d[1], d[0])

    def locate(self, x: float, y: float, hint_s: float | None = None, window_m: float = 0.25) -> tuple[float, float]:
        """``(progress s [m], signed lateral offset [m])`` of the point (x, y).

        The offset is positive when the point is left of the direction of travel. With
        ``hint_s`` only the stretch within ``window_m`` of it is searched.
        """
        if hint_s is None:
            lo, hi = 0, len(self.s) - 1
        else:
            lo = max(0, int(np.searchsorted(self.s, hint_s - window_m)) - 1)
            hi = min(len(self.s) - 1, int(np.searchsorted(self.s, hint_s + window_m)) + 1)
        a = self.xy[lo:hi]
        d = self.xy[lo + 1 : hi + 1] - a
        L2 = np.einsum("ij,ij->i", d, d)
        p = np.array([x, y])
        t = np.clip(np.einsum("ij,ij->i", p - a, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        q = a + t[:, None] * d
        dist2 = np.einsum("ij,ij->i", p - q, p - q)
        k = int(np.argmin(dist2))
        cross = d[k, 0] * (y - a[k, 1]) - d[k, 1] * (x - a[k, 0])
        seg_len = math.sqrt(float(L2[k]))
        t_raw = float(np.dot(p - a[k], d[k])) / float(L2[k]) if L2[k] > 0 else 0.0
        if L2[k] > 0 and ((lo + k == 0 and t_raw < 0) or (lo + k == len(self.s) - 2 and t_raw > 1)):
            # before the start or past the end: the offset from the path's end line, not from its end point
            return float(self.s[lo + k] + t_raw * seg_len), float(cross) / seg_len
        off = math.sqrt(float(dist2[k]))
        s = float(self.s[lo + k] + t[k] * seg_len)
        return s, (off if cross >= 0 else -off)
