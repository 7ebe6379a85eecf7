"""The topological map: nodes, two-way weighted edges and the control points of their tracks.

Thesis section 3.2 and annex E. A map is immutable; build one with
:func:`topotrack.maps.build_map` or load one with :func:`topotrack.maps.load_map`. This module
imports nothing from the formats or the track: they are built from a map, not inside it.

>>> from topotrack.maps import build_map
>>> m = build_map("demo",
...     nodes=[("A", 0.0, 0.0), ("B", 1.0, 0.0)],
...     edges=[("T1", "A", "B", 1.0, 1.5, [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)])])
>>> m.edge("T1").weight(reversed=True)
1.5
"""

from __future__ import annotations

import hashlib
import json
import math
import operator
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ..errors import UnknownEdgeError, UnknownNodeError

__all__ = ["Node", "Edge", "Correction", "TopoMap", "NodeTable", "EdgeTable", "weight_from_difficulty"]

Point = tuple[float, float]


def weight_from_difficulty(distance_m: float, difficulty: float, against_preferred: bool) -> float:
    """Edge weight ψ = d·σ with σ = φ + ν (thesis eq. 3.1–3.3).

    ν is 0 in the organisationally preferred direction and 0.5 in the opposite one.

    >>> round(weight_from_difficulty(5.0, 0.1, False), 12), round(weight_from_difficulty(5.0, 0.1, True), 12)
    (0.5, 3.0)
    """
    return distance_m * (difficulty + (0.5 if against_preferred else 0.0))


@dataclass(frozen=True)
class Node:
    """A place on the map: ``name`` and position ``x``, ``y`` [m]. ``extra`` keeps foreign data (Nav2)."""

    name: str
    x: float
    y: float
    extra: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)

    @property
    def xy(self) -> Point:
        return (self.x, self.y)


@dataclass(frozen=True)
class Edge:
    """A stretch of painted track between two nodes ("trajeto" Tn).

    Attributes:
        id: edge name, such as ``"T5"``.
        start, end: node names; the control points run from ``start`` to ``end``.
        forward_weight: cost of driving start→end, or ``None`` if that way is closed.
        backward_weight: cost of driving end→start, or ``None`` if that way is closed
            (a one-way edge).
        points: the track's control points [m], first on ``start``, last on ``end``.
        extra: foreign data kept through a round trip (Nav2 properties per direction).
    """

    id: str
    start: str
    end: str
    forward_weight: float | None
    backward_weight: float | None
    points: tuple[Point, ...]
    extra: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)

    def weight(self, reversed: bool = False) -> float | None:
        """The weight in the direction of travel (``reversed`` = end→start); ``None`` if closed."""
        return self.backward_weight if reversed else self.forward_weight

    def directed_points(self, reversed: bool = False) -> tuple[Point, ...]:
        """Control points in the direction of travel (a reversed edge walks them last to first)."""
        return self.points[::-1] if reversed else self.points

    def other(self, node: str) -> str:
        """The node at the other end from ``node``."""
        return self.end if node == self.start else self.start

    @property
    def chord_length_m(self) -> float:
        """Length of the control-point polyline [m]."""
        p = self.points
        return sum(math.dist(p[i], p[i + 1]) for i in range(len(p) - 1))


@dataclass(frozen=True)
class Correction:
    """A repair of the printed source, recorded in the map file: what it said, what we use, why."""

    item: str
    printed: str
    used: str
    why: str
    table: str = ""


#: A table this small makes all its objects at its first use; a larger one makes an item when it is
#: asked for, and all of them only when iterated (a million-node map is loaded and planned on without
#: ever making its three million objects).
EAGER_ITEMS = 4096


class _Table(Sequence):
    """The shared half of :class:`NodeTable` and :class:`EdgeTable`: a read-only sequence of map items
    held as columns, equal to the tuple of its items."""

    __slots__ = ("_all",)

    def __len__(self) -> int:
        raise NotImplementedError

    def _make(self, i: int) -> Any:
        raise NotImplementedError

    def _make_all(self) -> tuple:
        return tuple(self._make(i) for i in range(len(self)))

    def all(self) -> tuple:
        """Every item, made once and kept."""
        if self._all is None:
            self._all = self._make_all()
        return self._all

    def __getitem__(self, i: Any) -> Any:
        if self._all is not None or len(self) <= EAGER_ITEMS:
            return self.all()[i]
        if isinstance(i, slice):
            return tuple(self._make(k) for k in range(*i.indices(len(self))))
        k = operator.index(i)
        k = k + len(self) if k < 0 else k
        if not 0 <= k < len(self):
            raise IndexError(f"map item index {i} out of range (the map has {len(self)})")
        return self._make(k)

    def __iter__(self) -> Iterator[Any]:
        return iter(self.all())

    def _same_columns(self, other: Any) -> bool:
        raise NotImplementedError

    def __eq__(self, other: object) -> bool:
        if type(other) is type(self):  # column by column: a large map's items need not be made
            return self._same_columns(other)
        return isinstance(other, (tuple, _Table)) and self.all() == tuple(other)

    def __hash__(self) -> int:
        return hash(self.all())

    def __repr__(self) -> str:
        return repr(self.all())


class NodeTable(_Table):
    """A map's nodes as columns: ``names``, ``x``, ``y`` [m] (lists, in map order) and the ``extra``
    tables of the nodes that have one (by row). A sequence of :class:`Node`, equal to their tuple."""

    __slots__ = ("names", "x", "y", "extra")

    def __init__(self, names: list[str], x: list[float], y: list[float], extra: dict[int, Mapping[str, Any]]):
        self.names, self.x, self.y, self.extra, self._all = names, x, y, extra, None

    @classmethod
    def of(cls, nodes: Iterable[Node]) -> NodeTable:
        """The table of given :class:`Node` objects (kept as they are)."""
        items = tuple(nodes)
        t = cls(
            [n.name for n in items],
            [n.x for n in items],
            [n.y for n in items],
            {k: n.extra for k, n in enumerate(items) if n.extra},
        )
        t._all = items
        return t

    def __len__(self) -> int:
        return len(self.names)

    def _make(self, i: int) -> Node:
        return Node(self.names[i], self.x[i], self.y[i], self.extra.get(i) or {})

    def _same_columns(self, other: NodeTable) -> bool:
        return (self.names, self.x, self.y, self.extra) == (other.names, other.x, other.y, other.extra)

    def __reduce__(self) -> tuple:
        return NodeTable, (self.names, self.x, self.y, self.extra)


class EdgeTable(_Table):
    """A map's edges as columns: ``ids``, ``starts``, ``ends``, ``forward`` and ``backward`` weights
    (``None``: closed), every control point in one (P, 2) array ``xy`` [m] with edge k's points in
    rows ``offsets[k]:offsets[k + 1]``, and the ``extra`` tables by row. A sequence of :class:`Edge`."""

    __slots__ = ("ids", "starts", "ends", "forward", "backward", "xy", "offsets", "extra")

    def __init__(
        self,
        ids: list[str],
        starts: list[str],
        ends: list[str],
        forward: list[float | None],
        backward: list[float | None],
        xy: np.ndarray,
        offsets: np.ndarray,
        extra: dict[int, Mapping[str, Any]],
    ):
        self.ids, self.starts, self.ends, self.forward, self.backward = ids, starts, ends, forward, backward
        self.xy, self.offsets, self.extra, self._all = xy, offsets, extra, None

    @classmethod
    def of(cls, edges: Iterable[Edge]) -> EdgeTable:
        """The table of given :class:`Edge` objects (kept as they are)."""
        items = tuple(edges)
        xy = np.array([p for e in items for p in e.points], dtype=float).reshape(-1, 2)
        offsets = np.cumsum([0] + [len(e.points) for e in items], dtype=np.int64)
        t = cls(
            [e.id for e in items],
            [e.start for e in items],
            [e.end for e in items],
            [e.forward_weight for e in items],
            [e.backward_weight for e in items],
            xy,
            offsets,
            {k: e.extra for k, e in enumerate(items) if e.extra},
        )
        t._all = items
        return t

    def __len__(self) -> int:
        return len(self.ids)

    def _make(self, i: int) -> Edge:
        a, b = int(self.offsets[i]), int(self.offsets[i + 1])
        return Edge(
            self.ids[i],
            self.starts[i],
            self.ends[i],
            self.forward[i],
            self.backward[i],
            tuple(map(tuple, self.xy[a:b].tolist())),
            self.extra.get(i) or {},
        )

    def point_lists(self) -> list[Any]:
        """Each edge's control points (the items' own where they were given as :class:`Edge` objects)."""
        if self._all is not None:
            return [e.points for e in self._all]
        flat, o = self.xy.tolist(), self.offsets.tolist()
        return [flat[o[k] : o[k + 1]] for k in range(len(self.ids))]

    def _same_columns(self, other: EdgeTable) -> bool:
        return (
            (self.ids, self.starts, self.ends, self.forward, self.backward, self.extra)
            == (other.ids, other.starts, other.ends, other.forward, other.backward, other.extra)
            and np.array_equal(self.offsets, other.offsets)
            and np.array_equal(self.xy, other.xy)
        )

    def _make_all(self) -> tuple:
        flat = list(map(tuple, self.xy.tolist()))  # one conversion of the whole array, then slices
        o = self.offsets.tolist()
        extra = self.extra
        return tuple(
            [
                Edge(
                    self.ids[k],
                    self.starts[k],
                    self.ends[k],
                    self.forward[k],
                    self.backward[k],
                    tuple(flat[o[k] : o[k + 1]]),
                    extra.get(k) or {},
                )
                for k in range(len(self.ids))
            ]
        )

    def __reduce__(self) -> tuple:
        return EdgeTable, (
            self.ids,
            self.starts,
            self.ends,
            self.forward,
            self.backward,
            self.xy,
            self.offsets,
            self.extra,
        )


@dataclass(frozen=True)
class TopoMap:
    """A topological map G = (N, E) of a painted track (thesis section 3.2).

    Node and edge order is the order of the file; the thesis' Dijkstra tie-break depends on it.
    ``nodes`` and ``edges`` may be given as any sequence of :class:`Node` and :class:`Edge`; the map
    holds them as a :class:`NodeTable` and an :class:`EdgeTable` (sequences equal to their tuples, with
    the columns a large map's planner reads).
    """

    name: str
    nodes: NodeTable
    edges: EdgeTable
    description: str = ""
    source: str = ""
    corrections: tuple[Correction, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)
    #: what is built from the map on first use and kept with it (the painted track, the planner's
    #: graph): the one place a frozen map keeps anything, never part of its value
    _cache: dict[str, Any] = field(default_factory=dict, init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if not isinstance(self.nodes, NodeTable):
            object.__setattr__(self, "nodes", NodeTable.of(self.nodes))
        if not isinstance(self.edges, EdgeTable):
            object.__setattr__(self, "edges", EdgeTable.of(self.edges))

    @classmethod
    def with_indexes(cls, m: TopoMap, node_index: dict[str, int], edge_rows: tuple[np.ndarray, np.ndarray]) -> TopoMap:
        """``m`` with the name → row index of its nodes and each edge's end rows (:attr:`edge_rows`)
        already known (the map checks compute both): they are not computed again on first use."""
        m.__dict__["_node_index"] = node_index  # the cached properties below, filled in
        m.__dict__["edge_rows"] = edge_rows
        return m

    @cached_property
    def _node_index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.nodes.names)}

    @cached_property
    def _edge_index(self) -> dict[str, int]:
        return {eid: i for i, eid in enumerate(self.edges.ids)}

    @cached_property
    def edge_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Each edge's start and end node as a node index (int64 arrays, in edge order)."""
        index = self._node_index
        count = len(self.edges)
        return (
            np.fromiter(map(index.__getitem__, self.edges.starts), dtype=np.int64, count=count),
            np.fromiter(map(index.__getitem__, self.edges.ends), dtype=np.int64, count=count),
        )

    def node(self, name: str) -> Node:
        """The node called ``name``; ``UnknownNodeError`` (with close names) if there is none."""
        try:
            return self.nodes[self._node_index[name]]
        except KeyError:
            raise UnknownNodeError(self.name, name, self._node_index) from None

    def edge(self, edge_id: str) -> Edge:
        """The edge ``edge_id``; ``UnknownEdgeError`` (with close ids) if there is none."""
        try:
            return self.edges[self._edge_index[edge_id]]
        except KeyError:
            raise UnknownEdgeError(self.name, edge_id, self._edge_index) from None

    def node_index(self, name: str) -> int:
        """The row of node ``name``; ``UnknownNodeError`` (with close names) if there is none."""
        try:
            return self._node_index[name]
        except KeyError:
            raise UnknownNodeError(self.name, name, self._node_index) from None

    def has_node(self, name: str) -> bool:
        return name in self._node_index

    def has_edge(self, edge_id: str) -> bool:
        return edge_id in self._edge_index

    def edges_at(self, node: str) -> list[Edge]:
        """Edges with an end on ``node``, in map order."""
        t = self.edges
        return [t[k] for k, (a, b) in enumerate(zip(t.starts, t.ends)) if node == a or node == b]

    @cached_property
    def fingerprint(self) -> str:
        """A hash of what routing depends on (nodes, edges, weights, points)."""
        n, e = self.nodes, self.edges
        payload = {
            "nodes": list(zip(n.names, n.x, n.y)),
            "edges": list(zip(e.ids, e.starts, e.ends, e.forward, e.backward, e.point_lists())),
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]
