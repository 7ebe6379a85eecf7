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
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from ..errors import UnknownEdgeError, UnknownNodeError

__all__ = ["Node", "Edge", "Correction", "TopoMap", "weight_from_difficulty"]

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


@dataclass(frozen=True)
class TopoMap:
    """A topological map G = (N, E) of a painted track (thesis section 3.2).

    Node and edge order is the order of the file; the thesis' Dijkstra tie-break depends on it.
    """

    name: str
    nodes: tuple[Node, ...]
    edges: tuple[Edge, ...]
    description: str = ""
    source: str = ""
    corrections: tuple[Correction, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict, compare=True, hash=False)

    @cached_property
    def _node_index(self) -> dict[str, int]:
        return {n.name: i for i, n in enumerate(self.nodes)}

    @cached_property
    def _edge_index(self) -> dict[str, int]:
        return {e.id: i for i, e in enumerate(self.edges)}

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
        self.node(name)
        return self._node_index[name]

    def has_node(self, name: str) -> bool:
        return name in self._node_index

    def has_edge(self, edge_id: str) -> bool:
        return edge_id in self._edge_index

    def edges_at(self, node: str) -> list[Edge]:
        """Edges with an end on ``node``, in map order."""
        return [e for e in self.edges if node in (e.start, e.end)]

    @cached_property
    def fingerprint(self) -> str:
        """A hash of what routing depends on (nodes, edges, weights, points)."""
        payload = {
            "nodes": [(n.name, n.x, n.y) for n in self.nodes],
            "edges": [(e.id, e.start, e.end, e.forward_weight, e.backward_weight, e.points) for e in self.edges],
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]
