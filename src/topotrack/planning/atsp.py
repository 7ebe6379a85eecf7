"""The order of many stops proved optimal by integer programming: the asymmetric travelling-salesman
path from the start (row 0 of a cost matrix) through every stop to the goal (the last row).

Held–Karp (``multistop``) costs 2^n · n² and stops being practical past a dozen stops; this is
the formulation that scales: a binary x_ij per arc, each stop left once and entered once (the
assignment problem), solved by scipy's ``milp`` (HiGHS), and every closed cycle of the solution
that misses the start cut off (Σ x_ij over the cycle's arcs ≤ |S| − 1, Dantzig–Fulkerson–Johnson)
and the programme solved again, until the solution is one path. With precedences (a drop after
its pickup) the order variables of Miller–Tucker–Zemlin carry them (u_j ≥ u_i + 1 where x_ij = 1;
u_drop ≥ u_pickup + 1), which also rule out cycles. Each solve gets what is left of the time limit;
when it runs out the last proved lower bound is returned with no order.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_array

from .graph import components

__all__ = ["exact_order"]


def _arcs(c: np.ndarray) -> list[tuple[int, int]]:
    """The arcs a path from 0 to the last row may use: out of 0 … n, into 1 … n + 1, finite cost;
    the direct arc start → goal only when there is no stop between."""
    last = c.shape[0] - 1
    return [
        (i, j)
        for i in range(last)
        for j in range(1, last + 1)
        if i != j and math.isfinite(c[i, j]) and not (i == 0 and j == last and last > 1)
    ]


def _degree_rows(arcs: list[tuple[int, int]], size: int) -> tuple[coo_array, np.ndarray]:
    """Each of 0 … n left once, each of 1 … n + 1 entered once: one row per node and side."""
    rows, cols = [], []
    for k, (i, j) in enumerate(arcs):
        rows += [i, size + j]
        cols += [k, k]
    a = coo_array((np.ones(len(rows)), (rows, cols)), shape=(2 * size, len(arcs)))
    need = np.ones(2 * size)
    need[size - 1] = 0.0  # the goal is left by nobody
    need[size] = 0.0  # the start is entered by nobody
    return a, need


def _cycles(arcs: list[tuple[int, int]], x: np.ndarray, size: int) -> list[list[int]]:
    """The closed cycles of an assignment solution (the path from the start excluded)."""
    nxt = {arcs[k][0]: arcs[k][1] for k in np.flatnonzero(x > 0.5)}
    seen = {0}
    at = 0
    while at in nxt:
        at = nxt[at]
        seen.add(at)
    out = []
    for s in range(1, size - 1):
        if s in seen:
            continue
        cyc = [s]
        seen.add(s)
        while nxt[cyc[-1]] != s:
            cyc.append(nxt[cyc[-1]])
            seen.add(cyc[-1])
        out.append(cyc)
    return out


def _components(arcs: list[tuple[int, int]], x: np.ndarray, size: int) -> list[list[int]]:
    """The pieces of a (fractional) solution's support that the start's piece does not reach: each is a
    set of stops whose arcs a path through all would use at most |S| − 1 times."""
    label = components(size, [arcs[k] for k in np.flatnonzero(x > 1e-6)])
    pieces: dict[int, list[int]] = {}
    for s in range(1, size - 1):
        if label[s] not in (label[0], label[size - 1]):
            pieces.setdefault(int(label[s]), []).append(s)
    return list(pieces.values())


def _cut(arcs: list[tuple[int, int]], members: list[int], n_var: int) -> LinearConstraint:
    """Σ x_ij over the arcs inside ``members`` ≤ |members| − 1 (Dantzig–Fulkerson–Johnson)."""
    inside = set(members)
    row = np.zeros(n_var)
    for k, (i, j) in enumerate(arcs):
        if i in inside and j in inside:
            row[k] = 1.0
    return LinearConstraint(row[None, :], -np.inf, len(members) - 1)


def _order(arcs: list[tuple[int, int]], x: np.ndarray) -> list[int]:
    nxt = {arcs[k][0]: arcs[k][1] for k in np.flatnonzero(x > 0.5)}
    order, at = [], nxt[0]
    while at in nxt:
        order.append(at)
        at = nxt[at]
    return order


def _mtz(arcs: list[tuple[int, int]], size: int, before: Sequence[int]) -> tuple[coo_array, np.ndarray]:
    """Miller–Tucker–Zemlin rows over order variables u_0 … u_{n+1} (columns after the arcs):
    u_i − u_j + M·x_ij ≤ M − 1 for arcs between stops, and u_k − u_j ≤ −1 for each stop j that must
    come before stop k (``before[k - 1]``, a bit mask)."""
    m_big = float(size)
    rows, cols, vals, ub = [], [], [], []
    r = 0
    n_arc = len(arcs)
    for k, (i, j) in enumerate(arcs):
        if i == 0 or j == size - 1:
            continue
        rows += [r, r, r]
        cols += [n_arc + i, n_arc + j, k]
        vals += [1.0, -1.0, m_big]
        ub.append(m_big - 1.0)
        r += 1
    for k in range(1, size - 1):
        for j in range(1, size - 1):
            if before[k - 1] >> (j - 1) & 1:
                rows += [r, r]
                cols += [n_arc + j, n_arc + k]
                vals += [1.0, -1.0]
                ub.append(-1.0)
                r += 1
    return coo_array((vals, (rows, cols)), shape=(r, n_arc + size)), np.array(ub)


def exact_order(c: np.ndarray, before: Sequence[int], time_limit_s: float) -> tuple[list[int] | None, float, bool]:
    """The least-cost order of stops 1 … n between the start (row 0) and the goal (last row) of ``c``,
    each stop k after the stops in the bit mask ``before[k - 1]``: (order or None when the time ran out
    first, the best proved lower bound, proved optimal)."""
    t0 = time.perf_counter()
    size = c.shape[0]
    arcs = _arcs(c)
    cost = np.array([c[i, j] for i, j in arcs])
    a, need = _degree_rows(arcs, size)
    precedence = any(before)
    n_var = len(arcs) + (size if precedence else 0)
    obj = np.concatenate([cost, np.zeros(n_var - len(arcs))])
    a = coo_array((a.data, (a.row, a.col)), shape=(a.shape[0], n_var))
    rows = [LinearConstraint(a, need, need)]
    lo, hi = np.zeros(n_var), np.ones(n_var)
    integral = np.ones(n_var)
    if precedence:
        m, ub = _mtz(arcs, size, before)
        rows.append(LinearConstraint(m, -np.inf, ub))
        lo[len(arcs) :], hi[len(arcs) :] = 0.0, float(size - 1)
        integral[len(arcs) :] = 0
    else:
        pairs = {(i, j): k for k, (i, j) in enumerate(arcs)}
        two = [(k, pairs[(j, i)]) for (i, j), k in pairs.items() if i < j and (j, i) in pairs]
        if two:  # no stop pair goes to and fro (the cycles of two, cut before any solve)
            r = np.repeat(np.arange(len(two)), 2)
            rows.append(
                LinearConstraint(
                    coo_array((np.ones(2 * len(two)), (r, np.ravel(two))), shape=(len(two), n_var)), -np.inf, 1.0
                )
            )
        # cuts from the linear relaxation first (cheap solves): the integer solves then start tight
        for _ in range(4 * size):
            lp = milp(
                obj,
                constraints=rows,
                bounds=Bounds(lo, hi),
                options={"time_limit": max(time_limit_s - (time.perf_counter() - t0), 1e-3), "disp": False},
            )
            pieces = _components(arcs, lp.x, size) if lp.x is not None else []
            if not pieces:
                break
            rows += [_cut(arcs, p, n_var) for p in pieces]
    bound = -math.inf
    while True:
        left = time_limit_s - (time.perf_counter() - t0)
        if left <= 0:
            return None, bound, False
        res = milp(
            obj,
            constraints=rows,
            integrality=integral,
            bounds=Bounds(lo, hi),
            options={"time_limit": left, "disp": False},
        )
        if res.status == 2:  # infeasible: no order keeps every precedence on the finite arcs
            return None, math.inf, True
        if res.status != 0:  # the time limit: the solver's proved bound, and its incumbent if it is one path
            dual = getattr(res, "mip_dual_bound", None)
            bound = max(bound, dual if dual is not None and math.isfinite(dual) else -math.inf)
            if res.x is None or (not precedence and _cycles(arcs, res.x[: len(arcs)], size)):
                return None, bound, False
            return _order(arcs, res.x[: len(arcs)]), bound, False
        bound = max(bound, float(res.fun))
        cycles = [] if precedence else _cycles(arcs, res.x[: len(arcs)], size)
        if not cycles:
            return _order(arcs, res.x[: len(arcs)]), float(res.fun), True
        rows += [_cut(arcs, cyc, n_var) for cyc in cycles]
