"""Multi-stop routes: the least-cost route from a start through every via node to a goal, and the
cheapest order of one robot's pickup-and-delivery jobs.

The thesis' Dijkstra "finds the best path only for a single goal" (ch. 5). Here the stops are
joined by their least-cost routes (one Dijkstra tree per stop over the map's directed weights),
and the order of the via nodes is chosen to make the sum least: exactly, by Held–Karp dynamic
programming over the subsets of stops visited (``EXACT_STOPS`` via nodes or fewer), or, above
that, by a nearest-neighbour order improved by local search (2-opt and stretch moves, iterated from
random kicks: :mod:`~topotrack.planning.stop_search`), then proved optimal (or bettered) by an
integer programme within a time limit (:mod:`~topotrack.planning.atsp`), with its bound or the
assignment relaxation's as the proved lower bound when the time runs out.
Jobs (a pickup node, then its drop node) are ordered the same way with each drop kept after its
pickup (:func:`plan_jobs`; exact up to ``EXACT_STOPS`` / 2 jobs).

>>> from topotrack.maps import load_map
>>> route, order = plan_via(load_map("factory"), "B", "K", ["G", "D"])
>>> order.via, order.optimal, route.nodes[0], route.nodes[-1]
(('D', 'G'), True, 'B', 'K')
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..errors import NoRouteError
from .atsp import exact_order
from .graph import blocked_set
from .routes import Route, plan_route, shortest_costs
from .stop_search import search_order

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = [
    "StopOrder",
    "JobPlan",
    "EXACT_STOPS",
    "TIME_LIMIT_S",
    "order_cost",
    "stop_costs",
    "order_stops",
    "plan_via",
    "plan_jobs",
]

#: via nodes up to which the order is proved optimal by Held–Karp (2^n · n² work: 0.1 s at 12)
EXACT_STOPS = 12
#: seconds the search and the integer programme may take for an order of more stops
TIME_LIMIT_S = 10.0
#: the share of the time limit the local search has before the integer programme starts: without
#: precedences the programme proves most orders of 50 stops in a second; with them (its order
#: variables make a weak relaxation) it seldom does, and the search does better with the time
SEARCH_SHARE = 0.2
SEARCH_SHARE_PRECEDENCE = 0.8


@dataclass(frozen=True)
class StopOrder:
    """The order the via nodes are visited in, its cost (the sum of the least-cost legs), a proved lower
    bound on the cost of any order, and how it was found (``held-karp``, ``given``, ``heuristic``)."""

    via: tuple[str, ...]
    cost: float
    lower_bound: float
    optimal: bool
    method: str


def stop_costs(m: TopoMap, stops: Sequence[str], *, blocked: Iterable[str] = ()) -> np.ndarray:
    """``c[i, j]``: the least cost from ``stops[i]`` to ``stops[j]`` (``inf`` where no route joins them)."""
    blocked = tuple(blocked)
    c = np.full((len(stops), len(stops)), math.inf)
    for i, s in enumerate(stops):
        reach = shortest_costs(m, s, blocked=blocked)
        c[i] = [reach.get(t, math.inf) for t in stops]
    return c


def _held_karp(c: np.ndarray, before: np.ndarray) -> tuple[list[int], float]:
    """The exact order of stops 1 … n for the open path 0 → (1 … n in some order) → n + 1 on costs ``c``;
    ``before[k]``: the bit mask of stops (bit j: stop j + 1) that must come before stop k + 1."""
    n = c.shape[0] - 2
    if n == 0:
        return [], float(c[0, 1])
    w = c[1:-1, 1:-1]
    dp = np.full((1 << n, n), math.inf)
    parent = np.full((1 << n, n), -1, dtype=np.int64)
    ar = np.arange(n)
    bits = 1 << ar
    first = before == 0
    dp[bits[first], ar[first]] = c[0, 1:-1][first]
    for mask in range(1, 1 << n):
        row = dp[mask]
        if not np.isfinite(row).any():
            continue
        cand = row[:, None] + w  # from stop j (in mask) on to stop k
        best_j = np.argmin(cand, axis=0)
        best = cand[best_j, ar]
        nm = mask | bits
        better = ((mask & bits) == 0) & ((mask & before) == before) & (best < dp[nm, ar])
        dp[nm[better], ar[better]] = best[better]
        parent[nm[better], ar[better]] = best_j[better]
    full = (1 << n) - 1
    total = dp[full] + c[1:-1, -1]
    j = int(np.argmin(total))
    cost, order, mask = float(total[j]), [], full
    while j >= 0:
        order.append(j + 1)
        j, mask = int(parent[mask, j]), mask & ~(1 << j)
    return order[::-1], cost


def order_cost(c: np.ndarray, order: Sequence[int]) -> float:
    """The cost of visiting stops ``order`` from the start (row 0 of ``c``) to the goal (its last row)."""
    seq = [0, *order, c.shape[0] - 1]
    return float(sum(c[a, b] for a, b in itertools.pairwise(seq)))


def _nearest_first(c: np.ndarray, before: np.ndarray) -> list[int]:
    """The nearest stop next, among those whose predecessors (``before``) have been visited."""
    n, left, at, order, seen = c.shape[0] - 2, set(range(1, c.shape[0] - 1)), 0, [], 0
    for _ in range(n):
        at = min((k for k in left if seen & before[k - 1] == before[k - 1]), key=lambda k: (c[at, k], k))
        order.append(at)
        left.discard(at)
        seen |= 1 << (at - 1)
    return order


def _assignment_bound(c: np.ndarray) -> float:
    """A lower bound on every order's cost: the assignment relaxation of the path closed by a free
    arc from the goal back to the start (each stop left once and entered once, no subtour rule)."""

    a = c.copy()
    a[-1, :] = math.inf
    a[-1, 0] = 0.0  # the closing arc
    np.fill_diagonal(a, math.inf)
    finite = np.isfinite(a)
    big = (a[finite].max() if finite.any() else 1.0) * (a.shape[0] + 1) + 1.0
    rows, cols = linear_sum_assignment(np.where(finite, a, big))
    total = a[rows, cols].sum()
    return float(total) if np.isfinite(total) else math.inf


def order_stops(
    c: np.ndarray,
    *,
    keep_order: bool = False,
    exact_stops: int = EXACT_STOPS,
    before: Sequence[Sequence[int]] | None = None,
    time_limit_s: float = TIME_LIMIT_S,
) -> tuple[list[int], float, float, str]:
    """The order of stops 1 … n (rows of ``c`` between the start, row 0, and the goal, the last row):
    (order, its cost, a lower bound on any order's cost, method). ``before[k - 1]``: the stops that
    must come before stop k (default none). With ``keep_order`` the order is 1 … n as given (its
    cost is then its own bound). Up to ``exact_stops`` Held–Karp; above, the heuristic's order, then
    the integer programme (``atsp.exact_order``) within ``time_limit_s`` [s] — ``integer-programme``
    when it proves its order optimal, else the better order found and the best bound proved."""
    n = c.shape[0] - 2
    if before is not None and any(before) and n > 62:
        raise ValueError(f"stops that must come before others: at most 62 stops (31 jobs) [got {n}]")
    req = np.zeros(n, dtype=np.int64)
    for k, earlier in enumerate(before or [()] * n):
        for j in earlier:
            req[k] |= 1 << (j - 1)
    if keep_order:
        order = list(range(1, n + 1))
        cost = order_cost(c, order)
        return order, cost, cost, "given"
    if n <= exact_stops:
        order, cost = _held_karp(c, req)
        return order, cost, cost, "held-karp"
    t0 = time.perf_counter()
    share = SEARCH_SHARE_PRECEDENCE if req.any() else SEARCH_SHARE
    order = search_order(c, _nearest_first(c, req), req, share * time_limit_s)
    cost, bound = order_cost(c, order), _assignment_bound(c)
    if time_limit_s > 0 and cost > bound + 1e-9 * max(1.0, abs(bound)):
        exact, ip_bound, proved = exact_order(c, req, time_limit_s - (time.perf_counter() - t0))
        bound = max(bound, ip_bound)
        if exact is not None and order_cost(c, exact) <= cost:
            order, cost = exact, order_cost(c, exact)
            if proved:
                return order, cost, cost, "integer-programme"
    return order, cost, min(bound, cost), "heuristic"


def _stop_costs_checked(m: TopoMap, stops: Sequence[str], blocked: tuple[str, ...]) -> np.ndarray:
    """:func:`stop_costs`, the stops and the blocked edges checked against the map first."""
    for s in stops:
        m.node(s)
    blocked_set(m, blocked)
    return stop_costs(m, stops, blocked=blocked)


def _joined(
    m: TopoMap, stops: Sequence[str], seq: Sequence[int], c: np.ndarray, blocked: tuple[str, ...], tie_break: str
) -> Route:
    """The route visiting ``stops[k]`` for k in ``seq``, each leg its least-cost route; ``NoRouteError``
    naming the first two stops no route joins (``c[a, b]`` infinite)."""
    for a, b in itertools.pairwise(seq):
        if math.isinf(c[a, b]):
            raise NoRouteError(m.name, stops[a], stops[b], blocked)
    legs = [plan_route(m, stops[a], stops[b], blocked=blocked, tie_break=tie_break) for a, b in itertools.pairwise(seq)]
    nodes = [stops[seq[0]]] + [n for leg in legs for n in leg.nodes[1:]]
    return Route(
        m.name,
        tuple(nodes),
        tuple(e for leg in legs for e in leg.edges),
        float(sum(leg.cost for leg in legs)),
        blocked=tuple(sorted(blocked)),
    )


def plan_via(
    m: TopoMap,
    start: str,
    goal: str,
    via: Sequence[str],
    *,
    keep_order: bool = False,
    blocked: Iterable[str] = (),
    tie_break: str = "default",
) -> tuple[Route, StopOrder]:
    """The least-cost route from ``start`` through every node of ``via`` to ``goal`` (in ``via``'s order
    with ``keep_order``), and the order chosen. Raises ``UnknownNodeError`` for a stop that is not a
    node, ``NoRouteError`` naming two stops no route joins."""
    blocked = tuple(blocked)
    stops = [start, *via, goal]
    c = _stop_costs_checked(m, stops, blocked)
    order, cost, bound, method = order_stops(c, keep_order=keep_order)
    route = _joined(m, stops, [0, *order, len(stops) - 1], c, blocked, tie_break)
    return route, StopOrder(tuple(stops[k] for k in order), cost, bound, method != "heuristic" or cost <= bound, method)


@dataclass(frozen=True)
class JobPlan:
    """One robot's jobs in the order driven: ``stops`` = (node, ``"pickup"`` or ``"drop"``, job index)
    after the start; its cost, a proved lower bound, and how it was found (as :class:`StopOrder`)."""

    stops: tuple[tuple[str, str, int], ...]
    cost: float
    lower_bound: float
    optimal: bool
    method: str


def plan_jobs(
    m: TopoMap,
    start: str,
    jobs: Sequence[tuple[str, str]],
    *,
    goal: str | None = None,
    blocked: Iterable[str] = (),
    tie_break: str = "default",
) -> tuple[Route, JobPlan]:
    """The cheapest route from ``start`` that does every job (pickup node, drop node) with each drop after
    its pickup, ending at ``goal`` (default: at the last drop). Exact up to ``EXACT_STOPS`` / 2 jobs.
    Raises ``UnknownNodeError`` for a node that is not on the map, ``NoRouteError`` naming two stops no
    route joins."""
    blocked = tuple(blocked)
    points = [n for job in jobs for n in job]
    if any(len(job) != 2 for job in jobs):
        raise ValueError(f"a job is a (pickup, drop) pair of nodes [got {list(jobs)!r}]")
    stops = [start, *points, goal if goal is not None else start]
    c = _stop_costs_checked(m, stops, blocked)
    if goal is None:
        c[:, -1] = 0.0  # the route ends wherever the last drop is: the way on to the goal is free
        c[0, -1] = 0.0 if not jobs else math.inf
    before = [[] if k % 2 == 0 else [k] for k in range(len(points))]  # a drop (odd) after its pickup
    order, cost, bound, method = order_stops(c, exact_stops=EXACT_STOPS, before=before)
    route = _joined(m, stops, [0, *order] + ([len(stops) - 1] if goal is not None else []), c, blocked, tie_break)
    done = tuple((stops[k], "pickup" if (k - 1) % 2 == 0 else "drop", (k - 1) // 2) for k in order)
    return route, JobPlan(done, cost, bound, method != "heuristic" or cost <= bound, method)
