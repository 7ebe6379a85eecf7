"""Dijkstra's algorithm over a map's CSR adjacency: the one engine behind ``plan_route`` and
``shortest_costs``, with the tie-break rule passed as a key.

The same source runs interpreted (on lists) or compiled by numba (on arrays: ``_compiled``
registers these functions with numba and compiles :func:`route` and :func:`tree`), so the two
give the same routes by construction. Heap entries are (cost, key, node), compared as tuples: the
rule's key orders equal costs, and a stale entry (its node relabelled since) is skipped when popped.

Rules (``RULES``, by name):

``"default"``
    key = the label's edge count: least cost; among costs equal to ``rel_tol`` (relative), the
    fewest edges; then the node found first when equal labels are expanded in map order. A label
    replaces another if cheaper beyond the tolerance, or as cheap within it with fewer edges;
    settled nodes keep theirs.
``"thesis"``
    key = −node: the thesis' MATLAB code (annex F.1) — among equal tentative distances the node
    listed last in the node table is expanded first; a parent is replaced only on a strictly
    smaller distance (exact float comparisons).

``weight[j] < 0`` hides a direction; ``code[j]`` = 2 × edge index + reversed.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["RULES", "DEFAULT", "THESIS", "REL_TOL", "SCAN_MAX_NODES", "dijkstra", "route", "tree"]

DEFAULT, THESIS = 0, 1
RULES = {"default": DEFAULT, "thesis": THESIS}
#: costs closer than this (relative) are equal under the default rule
REL_TOL = 1e-9
#: up to this many nodes a linear scan for the next node to settle beats a heap
SCAN_MAX_NODES = 512


def _improves(rule, nd, nh, dv, hv, settled, rel_tol):
    """Does the label (cost ``nd``, ``nh`` edges) replace (``dv``, ``hv``) under ``rule``?"""
    if rule == THESIS:
        return dv > nd
    if settled:
        return False
    tol = rel_tol * max(abs(nd), abs(dv) if dv < math.inf else 0.0)
    return nd < dv - tol or (abs(nd - dv) <= tol and nh < hv)


def _filled(n, value):
    """``n`` copies of ``value``: a list when interpreted, an array in the compiled twin (``_compiled``)."""
    return [value] * n


def _less(a1, a2, a3, b1, b2, b3):
    """(a1, a2, a3) < (b1, b2, b3), as Python compares tuples."""
    if a1 != b1:
        return a1 < b1
    if a2 != b2:
        return a2 < b2
    return a3 < b3


def _swap(k1, k2, k3, i, j):
    """Swap heap entries ``i`` and ``j``."""
    k1[i], k1[j] = k1[j], k1[i]
    k2[i], k2[j] = k2[j], k2[i]
    k3[i], k3[j] = k3[j], k3[i]


def _push(k1, k2, k3, size, x1, x2, x3):
    """Push (x1, x2, x3) on the binary heap held in k1, k2, k3 (``size`` entries); returns the new size."""
    i = size
    k1[i] = x1
    k2[i] = x2
    k3[i] = x3
    while i > 0:
        p = (i - 1) >> 1
        if not _less(k1[i], k2[i], k3[i], k1[p], k2[p], k3[p]):
            break
        _swap(k1, k2, k3, i, p)
        i = p
    return size + 1


def _pop(k1, k2, k3, size):
    """Remove the heap's least entry (read it at index 0 first); returns the new size."""
    size -= 1
    k1[0], k2[0], k3[0] = k1[size], k2[size], k3[size]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= size:
            break
        if c + 1 < size and _less(k1[c + 1], k2[c + 1], k3[c + 1], k1[c], k2[c], k3[c]):
            c += 1
        if not _less(k1[c], k2[c], k3[c], k1[i], k2[i], k3[i]):
            break
        _swap(k1, k2, k3, i, c)
        i = c
    return size


def _scan_pop(front, size, dist, hops, rule):
    """Remove the least label (cost, key, node) of the reached, unsettled nodes ``front[:size]`` — the
    label a heap of them would pop. Returns (node, cost, new size)."""
    at = 0
    u = front[0]
    bd = dist[u]
    bk = -u if rule == THESIS else hops[u]
    for q in range(1, size):
        v = front[q]
        dv = dist[v]
        kv = -v if rule == THESIS else hops[v]
        if dv < bd or (dv == bd and (kv < bk or (kv == bk and v < u))):
            u, bd, bk, at = v, dv, kv, q
    front[at] = front[size - 1]
    return u, bd, size - 1


def dijkstra(indptr, nbr, weight, code, source, target, rule, rel_tol):
    """Costs from ``source``, stopping once ``target`` is settled (−1: never), with each reached node's
    parent node and the code of the edge it was reached by (−1 for the source and unreached nodes).

    The next node to settle is the least label: on graphs of up to ``SCAN_MAX_NODES`` nodes found by
    scanning the reached, unsettled nodes (faster there), on larger ones popped from a binary heap."""
    n = len(indptr) - 1
    dist = _filled(n, math.inf)
    hops = _filled(n, 0)
    parent = _filled(n, -1)
    via = _filled(n, -1)
    done = _filled(n, False)
    dist[source] = 0.0
    scan = n <= SCAN_MAX_NODES
    front = _filled(n if scan else 1, source)
    cap = 1 if scan else len(nbr) + 1  # every entry pushes at most once, the source once
    k1 = _filled(cap, 0.0)
    k2 = _filled(cap, 0)
    k3 = _filled(cap, 0)
    size = 1 if scan else _push(k1, k2, k3, 0, 0.0, -source if rule == THESIS else 0, source)
    while size > 0:
        if scan:
            u, d, size = _scan_pop(front, size, dist, hops, rule)
        else:
            d, u = k1[0], k3[0]
            size = _pop(k1, k2, k3, size)
            if done[u] or d != dist[u]:
                continue  # a stale entry: u was relabelled since
        done[u] = True
        if u == target:
            break
        nh = hops[u] + 1
        for j in range(indptr[u], indptr[u + 1]):
            w = weight[j]
            if w < 0.0:
                continue
            v = nbr[j]
            nd = d + w
            if _improves(rule, nd, nh, dist[v], hops[v], done[v], rel_tol):
                if scan and not dist[v] < math.inf:
                    front[size] = v  # reached for the first time: onto the frontier
                    size += 1
                dist[v] = nd
                hops[v] = nh
                parent[v] = u
                via[v] = code[j]
                if not scan:
                    size = _push(k1, k2, k3, size, nd, -v if rule == THESIS else nh, v)
    return dist, parent, via


def route(indptr, nbr, weight, code, source, target, rule, rel_tol):
    """One query: (cost, [nodes…, edge codes…] from source to target), or (inf, empty)."""
    dist, parent, via = dijkstra(indptr, nbr, weight, code, source, target, rule, rel_tol)
    if not dist[target] < math.inf:
        return math.inf, np.zeros(0, dtype=np.int64)
    path = [target]
    while path[-1] != source:
        path.append(parent[path[-1]])
    codes = [via[v] for v in path[:-1]]
    path.reverse()
    codes.reverse()
    return dist[target], np.array(path + codes, dtype=np.int64)


def tree(indptr, nbr, weight, code, source, rule, rel_tol):
    """The costs from ``source`` to every node (inf where unreached), as an array."""
    dist, _, _ = dijkstra(indptr, nbr, weight, code, source, -1, rule, rel_tol)
    return np.asarray(dist, dtype=np.float64)
