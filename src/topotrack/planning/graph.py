"""A map as the planner sees it: node indices, CSR adjacency, the directed weights of a query.

Per node, its adjacency in edge-table order, an edge's forward direction (start → end) before
its backward one; each entry is (neighbour, code = 2 × edge index + reversed) with its weight
(−1 for a direction that is closed or hidden). Built once per map and kept on the map.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import UnknownEdgeError

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

if TYPE_CHECKING:
    from ..maps.model import Edge, TopoMap

__all__ = ["Graph", "graph_of", "cached_on", "edge_weights", "blocked_set", "components", "WeightFunction"]

#: ``weight(edge, reversed) -> cost or None``; ``None`` hides that direction of the edge.
WeightFunction = Callable[["Edge", bool], "float | None"]


class Graph:
    """The CSR adjacency of a map (arrays for the compiled engine, lists for the interpreted one)."""

    def __init__(self, m: TopoMap):
        self.names = list(m.nodes.names)
        adj: list[list[tuple[int, int]]] = [[] for _ in self.names]
        for k, (a, b) in enumerate(zip(*(rows.tolist() for rows in m.edge_rows))):
            adj[a].append((b, 2 * k))
            adj[b].append((a, 2 * k + 1))
        flat = [entry for row in adj for entry in row]
        self.indptr = np.cumsum([0] + [len(row) for row in adj], dtype=np.int64)
        self.nbr = np.array([v for v, _ in flat], dtype=np.int64)
        self.code = np.array([c for _, c in flat], dtype=np.int64)
        self.lists = (self.indptr.tolist(), self.nbr.tolist(), self.code.tolist())
        self.weight = self.entry_weights(list(zip(m.edges.forward, m.edges.backward)))

    def entry_weights(self, pairs: list[tuple[float | None, float | None]]) -> np.ndarray:
        """Per CSR entry, its weight from per-edge (forward, backward) pairs (−1: closed)."""
        table = np.array([(-1.0 if f is None else f, -1.0 if b is None else b) for f, b in pairs], dtype=float)
        return table.reshape(-1)[self.code] if len(self.code) else np.zeros(0)


def components(n: int, pairs: Iterable[tuple[int, int]]) -> np.ndarray:
    """The connected piece of each of nodes 0 … n − 1 joined by ``pairs`` (either way): a label per node
    (scipy's ``connected_components``).

    >>> components(4, [(0, 2), (3, 1)]).tolist()
    [0, 1, 0, 1]
    """
    from scipy.sparse import coo_array  # only the tours and stop orders need scipy here
    from scipy.sparse.csgraph import connected_components

    a = np.array(list(pairs), dtype=np.int64).reshape(-1, 2).T
    g = coo_array((np.ones(a.shape[1]), (a[0], a[1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def cached_on(m: TopoMap, key: str, build: Callable[[TopoMap], Any]) -> Any:
    """``build(m)``, kept on the map instance (an lru_cache would hash the whole frozen map on every call)."""
    cache = m._cache.setdefault("planner", {})
    if key not in cache:
        cache[key] = build(m)
    return cache[key]


def graph_of(m: TopoMap) -> Graph:
    """The map's :class:`Graph`, built on first use."""
    return cached_on(m, "graph", Graph)


def blocked_set(m: TopoMap, blocked: Iterable[str]) -> frozenset[str]:
    """The blocked edge ids, each checked (``UnknownEdgeError`` with close ids)."""
    out = frozenset(blocked)
    for b in out:
        if not m.has_edge(b):
            raise UnknownEdgeError(m.name, b, m.edges.ids)
    return out


def edge_weights(
    m: TopoMap, weight: WeightFunction | None, blocked: frozenset[str]
) -> list[tuple[float | None, float | None]]:
    """Per edge, its (forward, backward) cost for a query: the map's or ``weight``'s, ``None`` for a
    closed, hidden or blocked direction. A direction the map closes stays closed."""
    if weight is None:
        t = m.edges
        return [(None, None) if eid in blocked else (f, b) for eid, f, b in zip(t.ids, t.forward, t.backward)]
    out: list[tuple[float | None, float | None]] = []
    for e in m.edges:
        if e.id in blocked:
            out.append((None, None))
        else:
            pair = []
            for rev in (False, True):
                w = weight(e, rev) if e.weight(rev) is not None else None
                if w is not None and (not math.isfinite(w) or w < 0):
                    raise ValueError(
                        f"weight function gave {w!r} for edge {e.id} (reversed={rev}); "
                        "weights must be finite and non-negative, or None to hide the edge"
                    )
                pair.append(w)
            out.append((pair[0], pair[1]))
    return out
