"""Dijkstra compiled with numba: the same two tie-break rules as :mod:`topotrack.planning.routes`.

The graph is in CSR form, per node its adjacency in the order the pure-Python engines scan it
(edge-table order, an edge's forward direction before its backward one). ``weight < 0`` hides
a direction. A binary heap of (key1, key2, key3) labels, compared lexicographically as Python
compares tuples, with stale entries skipped: the labels popped, and so the routes, are the
pure-Python engines' exactly (a test checks every pair of every built-in map and random graphs).

- default rule: labels (cost, hops, node); a label replaces another if cheaper beyond the
  relative tolerance, or as cheap within it and with fewer edges.
- thesis rule: labels (cost, −node, node), replaced only on a strictly smaller cost.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["dijkstra"]


@njit(cache=True, inline="always")
def _less(a1, a2, a3, b1, b2, b3):
    if a1 != b1:
        return a1 < b1
    if a2 != b2:
        return a2 < b2
    return a3 < b3


@njit(cache=True)
def _push(k1, k2, k3, size, x1, x2, x3):
    i = size
    k1[i], k2[i], k3[i] = x1, x2, x3
    while i > 0:
        p = (i - 1) >> 1
        if _less(k1[i], k2[i], k3[i], k1[p], k2[p], k3[p]):
            k1[i], k1[p] = k1[p], k1[i]
            k2[i], k2[p] = k2[p], k2[i]
            k3[i], k3[p] = k3[p], k3[i]
            i = p
        else:
            break
    return size + 1


@njit(cache=True)
def _pop(k1, k2, k3, size):
    size -= 1
    k1[0], k2[0], k3[0] = k1[size], k2[size], k3[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _less(k1[c + 1], k2[c + 1], k3[c + 1], k1[c], k2[c], k3[c]):
            c += 1
        if _less(k1[c], k2[c], k3[c], k1[i], k2[i], k3[i]):
            k1[i], k1[c] = k1[c], k1[i]
            k2[i], k2[c] = k2[c], k2[i]
            k3[i], k3[c] = k3[c], k3[i]
            i = c
        else:
            break
    return size


@njit(cache=True)
def _labels(n, source):
    """Tentative distance, edge count and parent (node, edge, reversed) of every node; settled flags."""
    dist = np.full(n, np.inf)
    dist[source] = 0.0
    return (dist, np.zeros(n, dtype=np.int64), np.full(n, -1, dtype=np.int64), np.full(n, -1, dtype=np.int64),
            np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_))


@njit(cache=True, inline="always")
def _improves(thesis, nd, nh, dv, hv, settled, rel_tol):
    """Does the label (nd, nh) replace (dv, hv)? Thesis: strictly cheaper. Default: cheaper beyond the
    relative tolerance, or as cheap within it with fewer edges; settled nodes keep theirs."""
    if thesis:
        return dv > nd
    if settled:
        return False
    tol = rel_tol * max(abs(nd), abs(dv) if dv < np.inf else 0.0)
    return nd < dv - tol or (abs(nd - dv) <= tol and nh < hv)


@njit(cache=True)
def dijkstra(indptr, nbr, weight, edge, rev, source, target, thesis, rel_tol):
    """Distances and the tree of parents (node, edge, reversed) from ``source``; stops at ``target`` (−1: none)."""
    dist, hops, pnode, pedge, prev, done = _labels(indptr.shape[0] - 1, source)
    cap = nbr.shape[0] + 1
    k1 = np.empty(cap)
    k2 = np.empty(cap, dtype=np.int64)
    k3 = np.empty(cap, dtype=np.int64)
    size = _push(k1, k2, k3, 0, 0.0, -source if thesis else 0, source)
    while size > 0:
        d, h, u = k1[0], k2[0], k3[0]
        size = _pop(k1, k2, k3, size)
        if done[u] or d != dist[u] or (not thesis and h != hops[u]):
            continue  # a stale label: u was relabelled since
        done[u] = True
        if u == target:
            break
        nh = hops[u] + 1
        for j in range(indptr[u], indptr[u + 1]):
            v = nbr[j]
            if weight[j] < 0.0:
                continue
            nd = d + weight[j]
            if _improves(thesis, nd, nh, dist[v], hops[v], done[v], rel_tol):
                dist[v], hops[v] = nd, nh
                pnode[v], pedge[v], prev[v] = u, edge[j], rev[j]
                size = _push(k1, k2, k3, size, nd, -v if thesis else nh, v)
    return dist, pnode, pedge, prev


#: Up to this many nodes a linear scan for the next node beats the heap.
SCAN_MAX_NODES = 512


@njit(cache=True)
def dijkstra_scan(indptr, nbr, weight, edge, rev, source, target, thesis, rel_tol):
    """:func:`dijkstra` for small graphs: the next node is found by scanning the reached, unsettled
    nodes, not by a heap. The node a heap would pop (the least live label) is the one the scan picks."""
    n = indptr.shape[0] - 1
    dist, hops, pnode, pedge, prev, done = _labels(n, source)
    front = np.empty(n, dtype=np.int64)  # the reached, unsettled nodes (the heap's live labels)
    size = 1
    front[0] = source
    while size > 0:
        u = -1
        at = 0
        bd = np.inf
        bh = 0
        for q in range(size):
            v = front[q]
            dv = dist[v]
            hv = -v if thesis else hops[v]
            if u < 0 or dv < bd or (dv == bd and (hv < bh or (hv == bh and v < u))):
                u, bd, bh, at = v, dv, hv, q
        size -= 1
        front[at] = front[size]
        done[u] = True
        if u == target:
            break
        nh = hops[u] + 1
        for j in range(indptr[u], indptr[u + 1]):
            v = nbr[j]
            if weight[j] < 0.0:
                continue
            nd = bd + weight[j]
            if _improves(thesis, nd, nh, dist[v], hops[v], done[v], rel_tol):
                if not dist[v] < np.inf:
                    front[size] = v
                    size += 1
                dist[v], hops[v] = nd, nh
                pnode[v], pedge[v], prev[v] = u, edge[j], rev[j]
    return dist, pnode, pedge, prev


@njit(cache=True)
def route(packed, weight, source, target, thesis, rel_tol):
    """One query, with as few arguments to unbox as possible: ``packed`` = [n, n_entries, indptr…,
    nbr…, code…] (code = 2 × edge + reversed). Returns (cost, path) with path = [nodes…, codes…]
    from source to target, or (inf, empty) when the target is not reached."""
    n = packed[0]
    m = packed[1]
    indptr = packed[2:3 + n]
    nbr = packed[3 + n:3 + n + m]
    code = packed[3 + n + m:3 + n + 2 * m]
    edge = code >> 1
    rev = (code & 1) == 1
    if n <= SCAN_MAX_NODES:
        dist, pnode, pedge, prev = dijkstra_scan(indptr, nbr, weight, edge, rev, source, target, thesis, rel_tol)
    else:
        dist, pnode, pedge, prev = dijkstra(indptr, nbr, weight, edge, rev, source, target, thesis, rel_tol)
    if not dist[target] < np.inf:
        return np.inf, np.zeros(0, dtype=np.int64)
    length = 1
    v = target
    while v != source:
        v = pnode[v]
        length += 1
    path = np.empty(2 * length - 1, dtype=np.int64)
    v = target
    for k in range(length - 1, -1, -1):
        path[k] = v
        if k > 0:
            path[length + k - 1] = 2 * pedge[v] + (1 if prev[v] else 0)
            v = pnode[v]
    return dist[target], path
