"""Routes on large maps (over ``LARGE_MAP_NODES`` nodes) by scipy.sparse.csgraph's compiled Dijkstra.

The default rule only: least cost, then fewer edges through a 1e-9 per-edge bias (csgraph has no
tie-break of its own); parallel edges keep the cheapest, the first in edge-table order among
equals. The CSR matrix is built with numpy in int32 indices (as csgraph uses them) and kept on
the map.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .graph import WeightFunction, cached_on, edge_weights

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = ["LARGE_MAP_NODES", "SparseMap", "path_large"]

#: Maps with more nodes than this are planned with scipy.sparse.csgraph.
LARGE_MAP_NODES = 20_000


def _by_ends(
    rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, eid: np.ndarray, rev: np.ndarray, n: int
) -> np.ndarray:
    """The order of directed edges by (start, end), and among parallel ones by (cost, edge, reversed): the
    first of each (start, end) is the one to keep. One sort of a combined key (a fifth of a five-key
    lexsort's time on a 1 M-node grid), then the parallel edges, if any, sorted among themselves."""
    key = rows.astype(np.int64) * n + cols
    order = np.argsort(key)
    ordered = key[order]
    same = ordered[1:] == ordered[:-1]
    if same.any():
        grouped = np.zeros(len(key), dtype=bool)
        grouped[1:] |= same
        grouped[:-1] |= same
        at = np.flatnonzero(grouped)
        sub = order[at]
        order[at] = sub[np.lexsort((rev[sub], eid[sub], vals[sub], key[sub]))]
    return order


class SparseMap:
    """A map as a CSR matrix of directed weights (parallel edges: the cheapest kept)."""

    def __init__(self, m: TopoMap, weight: WeightFunction | None, blocked: frozenset[str]):
        from scipy.sparse import csr_matrix

        n = len(m.nodes)
        edges = m.edges
        count = len(edges)
        # int32 indices, as csgraph uses them (int64 ones would be copied on every query)
        itype = np.int32 if max(n, count) < 2**31 - 1 else np.int64
        a, b = (rows.astype(itype) for rows in m.edge_rows)
        if weight is None:
            wf = np.array(edges.forward, dtype=float)  # None (a closed direction) becomes NaN
            wb = np.array(edges.backward, dtype=float)
            if blocked:
                hide = [m._edge_index[eid] for eid in blocked]
                wf[hide] = wb[hide] = math.nan
        else:
            pairs = edge_weights(m, weight, blocked)
            wf = np.array([math.nan if f is None else f for f, _ in pairs], dtype=float)
            wb = np.array([math.nan if r is None else r for _, r in pairs], dtype=float)
        k = np.arange(count, dtype=itype)
        okf, okb = ~np.isnan(wf), ~np.isnan(wb)
        rows = np.concatenate([a[okf], b[okb]])
        cols = np.concatenate([b[okf], a[okb]])
        del a, b
        vals = np.concatenate([wf[okf], wb[okb]])
        del wf, wb
        eid = np.concatenate([k[okf], k[okb]])
        rev = np.concatenate([np.zeros(int(okf.sum()), dtype=np.bool_), np.ones(int(okb.sum()), dtype=np.bool_)])
        del k, okf, okb
        size = len(rows)
        positive = vals[vals > 0]
        eps = 1e-9 * (float(positive.min()) if len(positive) else 1.0)
        del positive
        # csgraph treats explicit zeros as missing edges: every edge gets at least eps (the hop tie-break)
        order = _by_ends(rows, cols, vals, eid, rev, n)
        rows = rows[order]  # one array at a time: the peak memory holds one copy, not five
        cols = cols[order]
        vals = vals[order]
        eid = eid[order]
        rev = rev[order]
        del order
        keep = np.ones(size, dtype=bool)
        keep[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])  # cheapest of parallel edges
        if not keep.all():
            rows, cols, vals, eid, rev = rows[keep], cols[keep], vals[keep], eid[keep], rev[keep]
        del keep
        self.eid, self.rev = eid, rev
        indptr = np.zeros(n + 1, dtype=itype)
        np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
        del rows
        # rows are sorted and, within a row, columns are sorted: the arrays are CSR already
        vals += eps
        self.matrix = csr_matrix((vals, cols, indptr), shape=(n, n), copy=False)
        self.cols = cols
        self.indptr = indptr

    def edge(self, a: int, b: int) -> tuple[int, bool]:
        lo, hi = self.indptr[a], self.indptr[a + 1]
        j = lo + int(np.searchsorted(self.cols[lo:hi], b))
        return int(self.eid[j]), bool(self.rev[j])


def _sparse(m: TopoMap) -> SparseMap:
    return cached_on(m, "sparse", lambda mm: SparseMap(mm, None, frozenset()))


def path_large(
    m: TopoMap, s: int, t: int, weight: WeightFunction | None, blocked: frozenset[str]
) -> tuple[list[int], list[int], float] | None:
    """The least-cost path from node index ``s`` to ``t``: (node indices, edge codes 2 × edge + reversed,
    cost by the map's weights), or ``None`` when ``t`` cannot be reached."""
    from scipy.sparse.csgraph import dijkstra as csgraph_shortest

    sp = _sparse(m) if weight is None and not blocked else SparseMap(m, weight, blocked)
    dist, pred = csgraph_shortest(sp.matrix, directed=True, indices=s, return_predecessors=True)
    if not np.isfinite(dist[t]):
        return None
    nodes = [t]
    while nodes[-1] != s:
        nodes.append(int(pred[nodes[-1]]))
    nodes.reverse()
    codes = []
    cost = 0.0
    for a, b in zip(nodes, nodes[1:]):
        k, rev = sp.edge(a, b)
        codes.append(2 * k + int(rev))
        cost += m.edges[k].weight(rev)  # type: ignore[operator]
    return nodes, codes, cost
