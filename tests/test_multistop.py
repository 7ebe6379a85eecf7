"""Multi-stop routes: Held–Karp against every order, the heuristic against its bound, the route checked
by an independent verifier, and ``plan --via`` as a user runs it."""

import itertools
import json
import math
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topotrack.errors import NoRouteError, UnknownNodeError
from topotrack.maps import load_map
from topotrack.planning.multistop import order_stops, plan_jobs, plan_via, stop_costs
from topotrack.planning.routes import Route, RouteEdge, plan_route
from topotrack.planning.stop_search import search_order

from _cli import EXE, run_cli


def _best_by_enumeration(c: np.ndarray) -> float:
    n = c.shape[0] - 2
    return min(
        sum(c[a, b] for a, b in itertools.pairwise([0, *p, n + 1])) for p in itertools.permutations(range(1, n + 1))
    )


def _cost(c: np.ndarray, order) -> float:
    return float(sum(c[a, b] for a, b in itertools.pairwise([0, *order, c.shape[0] - 1])))


matrices = st.integers(0, 7).flatmap(
    lambda n: st.lists(st.floats(0.0, 100.0, allow_nan=False), min_size=(n + 2) ** 2, max_size=(n + 2) ** 2).map(
        lambda v: np.array(v).reshape(n + 2, n + 2)
    )
)


@settings(max_examples=150, deadline=None)
@given(c=matrices)
def test_held_karp_finds_the_best_order_of_all(c):
    order, cost, bound, method = order_stops(c)
    assert method == "held-karp" and sorted(order) == list(range(1, c.shape[0] - 1))
    assert cost == pytest.approx(_cost(c, order), abs=1e-9) and bound == cost
    assert cost == pytest.approx(_best_by_enumeration(c), abs=1e-9)


@settings(max_examples=80, deadline=None)
@given(c=matrices)
def test_the_heuristic_order_is_a_permutation_and_its_bound_holds(c):
    order, cost, bound, method = order_stops(c, exact_stops=0)
    assert method in (("heuristic", "integer-programme") if c.shape[0] > 2 else ("held-karp",))
    assert sorted(order) == list(range(1, c.shape[0] - 1))
    best = _best_by_enumeration(c)
    assert bound <= best + 1e-9 and cost >= best - 1e-9 and cost == pytest.approx(_cost(c, order), abs=1e-9)
    if method == "integer-programme":
        assert cost == pytest.approx(best, abs=1e-9)
    # the local search alone (no time for kicks, no integer programme): a permutation, never worse than its start
    alone = order_stops(c, exact_stops=0, time_limit_s=0.0)
    assert sorted(alone[0]) == list(range(1, c.shape[0] - 1)) and alone[1] >= best - 1e-9


def test_the_local_search_finds_the_optimum_on_random_instances():
    rng = np.random.default_rng(1)
    gaps = []
    for _ in range(20):
        pts = rng.uniform(0, 10, (12, 2))
        c = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)) * rng.uniform(1.0, 1.3, (12, 12))
        z = np.zeros(10, dtype=np.int64)
        alone = search_order(c, list(range(1, 11)), z, 0.2)  # the local search with kicks, nothing else
        gaps.append(_cost(c, alone) / order_stops(c)[1] - 1)
    assert max(gaps) < 0.02 and np.median(gaps) < 1e-9, gaps


def _on_the_grid(seed: int, n: int, jobs: bool = False) -> np.ndarray:
    from topotrack.bench.missions import order_instances

    return order_instances(1, n, n, seed, jobs=jobs)[0]


@pytest.mark.parametrize("seed", range(3))
def test_more_stops_than_held_karp_takes_are_proved_optimal_by_the_integer_programme(seed):
    c = _on_the_grid(100 + seed, 14)  # Held–Karp still answers at 14: the two must agree
    order, cost, bound, method = order_stops(c)
    exact = order_stops(c, exact_stops=14)
    assert exact[3] == "held-karp" and method in ("integer-programme", "heuristic")
    assert sorted(order) == list(range(1, 15)) and cost == pytest.approx(_cost(c, order), abs=1e-9)
    assert cost == pytest.approx(exact[1], abs=1e-9) and bound <= exact[1] + 1e-9


def test_integer_programme_alone_agrees_with_held_karp_with_and_without_precedence():
    from topotrack.planning.atsp import exact_order

    rng = np.random.default_rng(7)
    for n in (3, 6, 9):
        c = rng.uniform(0.0, 10.0, (n + 2, n + 2))
        for before in (None, [[] if k % 2 == 0 else [k] for k in range(n - n % 2)] + [[]] * (n % 2)):
            hk = order_stops(c, before=before)
            req = np.array([sum(1 << (j - 1) for j in b) for b in (before or [[]] * n)], dtype=np.int64)
            order, bound, proved = exact_order(c, req, 30.0)
            assert proved and _cost(c, order) == pytest.approx(hk[1], abs=1e-9) and bound == pytest.approx(hk[1])


def test_a_short_time_limit_still_gives_a_whole_order_and_a_true_bound():
    c = _on_the_grid(200, 45)
    order, cost, bound, method = order_stops(c, time_limit_s=0.05)
    assert sorted(order) == list(range(1, 46)) and bound <= cost + 1e-9
    assert cost == pytest.approx(_cost(c, order), abs=1e-9)


def test_precedences_over_more_stops_than_the_masks_hold_are_refused():
    c = np.zeros((66, 66))
    with pytest.raises(ValueError, match="at most 62 stops"):
        order_stops(c, before=[[] if k % 2 == 0 else [k] for k in range(64)])


def test_keep_order_keeps_the_order_given():
    c = np.array([[0, 9, 1, 9], [9, 0, 1, 1], [9, 1, 0, 9], [9, 9, 9, 0]], dtype=float)
    assert order_stops(c, keep_order=True) == ([1, 2], 19.0, 19.0, "given")
    assert order_stops(c)[:2] == ([2, 1], 3.0)


def _verify(m, route, start, goal, via_order):
    """An independent check of a route: it starts and ends where asked, each edge joins the nodes before
    and after it in its direction of travel, the via nodes come in the order reported, and its cost is
    the sum of the edges' directed weights."""
    edges = {e.id: e for e in m.edges}
    assert route.nodes[0] == start and route.nodes[-1] == goal and len(route.edges) == len(route.nodes) - 1
    total = 0.0
    for a, b, e in zip(route.nodes, route.nodes[1:], route.edges):
        edge = edges[e.id]
        assert (edge.end, edge.start) == (a, b) if e.reversed else (edge.start, edge.end) == (a, b)
        total += edge.backward_weight if e.reversed else edge.forward_weight
    assert total == pytest.approx(route.cost, rel=1e-12)
    it = iter(route.nodes)
    assert all(v in it for v in via_order)  # a subsequence, in order


@pytest.mark.parametrize(
    "name,start,goal,via",
    [("factory", "B", "K", ["G", "D", "A", "L"]), ("office", "A", "A", ["M'", "B"]), ("piping", "L", "C", ["Q", "H"])],
)
def test_routes_through_the_via_nodes_are_the_least_cost_ones(name, start, goal, via):
    m = load_map(name)
    route, order = plan_via(m, start, goal, via)
    assert sorted(order.via) == sorted(via) and order.optimal
    _verify(m, route, start, goal, order.via)
    # no order of the stops joined by their least-cost legs costs less
    stops = [start, *via, goal]
    c = stop_costs(m, stops)
    assert route.cost == pytest.approx(_best_by_enumeration(c), rel=1e-12)
    assert route.cost >= plan_route(m, start, goal).cost - 1e-9


def test_stops_that_cannot_be_joined_or_do_not_exist_are_named():
    m = load_map("factory")
    with pytest.raises(UnknownNodeError, match="ZZ"):
        plan_via(m, "B", "K", ["G", "ZZ"])
    with pytest.raises(NoRouteError):
        plan_via(m, "B", "K", ["G"], blocked=["T9", "T10"])


def test_plan_via_on_the_command_line():
    p = run_cli("plan", "factory", "B", "K", "--via", "G,D", "--json", timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["via_order"] == ["D", "G"] and d["optimal"] is True and d["nodes"][0] == "B" and d["nodes"][-1] == "K"
    assert math.isclose(d["cost"], d["lower_bound"])
    p = run_cli("plan", "factory", "B", "K", "--via", "G,D", "--keep-order", "--json", timeout=120)
    assert json.loads(p.stdout)["via_order"] == ["G", "D"]
    p = run_cli("plan", "factory", "B", "K", "--via", "G,NOPE", timeout=120)
    assert p.returncode != 0 and "NOPE" in p.stderr and "Traceback" not in p.stderr


def test_plan_via_more_stops_than_held_karp_takes_on_the_command_line():
    office = load_map("office")
    via = [n.name for n in office.nodes][2:18]  # 16 via nodes
    args = [str(EXE), "plan", "office", "A", "B", "--via", ",".join(via)]
    p = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "optimal order, proved by integer programme" in p.stdout or "best order found" in p.stdout
    d = json.loads(subprocess.run([*args, "--json"], capture_output=True, text=True, timeout=300).stdout)
    assert d["via_method"] in ("integer-programme", "heuristic") and sorted(d["via_order"]) == sorted(via)
    route = Route("office", tuple(d["nodes"]), tuple(RouteEdge(e["id"], e["reversed"]) for e in d["edges"]), d["cost"])
    _verify(office, route, "A", "B", d["via_order"])
    assert d["lower_bound"] <= d["cost"] + 1e-9 and (d["optimal"] or d["via_method"] == "heuristic")


def _jobs_by_enumeration(c: np.ndarray, n_jobs: int) -> float:
    best = math.inf
    for p in itertools.permutations(range(1, 2 * n_jobs + 1)):
        pos = {k: i for i, k in enumerate(p)}
        if all(pos[2 * j + 1] < pos[2 * j + 2] for j in range(n_jobs)):
            best = min(best, _cost(c, p))
    return best


@settings(max_examples=60, deadline=None)
@given(n_jobs=st.integers(0, 3), seed=st.integers(0, 10**6))
def test_jobs_are_ordered_best_with_every_drop_after_its_pickup(n_jobs, seed):
    c = np.random.default_rng(seed).uniform(0.0, 10.0, (2 * n_jobs + 2, 2 * n_jobs + 2))
    before = [[] if k % 2 == 0 else [k] for k in range(2 * n_jobs)]
    for exact in (True, False):
        order, cost, bound, _ = order_stops(c, before=before, exact_stops=12 if exact else 0)
        pos = {k: i for i, k in enumerate(order)}
        assert sorted(order) == list(range(1, 2 * n_jobs + 1))
        assert all(pos[2 * j + 1] < pos[2 * j + 2] for j in range(n_jobs))
        best = _jobs_by_enumeration(c, n_jobs)
        assert cost == pytest.approx(best, abs=1e-9) if exact else cost >= best - 1e-9
        assert bound <= best + 1e-9


def test_plan_jobs_picks_up_before_it_drops_and_is_verified():
    m = load_map("factory")
    jobs = [("G", "D"), ("L", "A"), ("E", "I")]
    route, plan = plan_jobs(m, "B", jobs, goal="B")
    assert plan.optimal and plan.method == "held-karp"
    for j, (pickup, drop) in enumerate(jobs):
        kinds = [(node, kind) for node, kind, job in plan.stops if job == j]
        assert kinds == [(pickup, "pickup"), (drop, "drop")]
    _verify(m, route, "B", "B", [node for node, _, _ in plan.stops])
    # the cost is that of the best feasible order of the stops joined by their least-cost legs
    stops = ["B", *[n for job in jobs for n in job], "B"]
    assert route.cost == pytest.approx(_jobs_by_enumeration(stop_costs(m, stops), len(jobs)), rel=1e-12)
    # with no goal the route ends at the last drop
    route, plan = plan_jobs(m, "B", jobs)
    assert route.nodes[-1] == plan.stops[-1][0] and plan.stops[-1][1] == "drop"
    with pytest.raises(ValueError, match="pair"):
        plan_jobs(m, "B", [("G", "D", "E")])


def test_run_via_drives_through_the_via_nodes():
    p = run_cli("run", "factory", "B", "K", "--via", "G,D", "--no-memory", "--json", timeout=600)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["reached"] and d["via_order"] == ["D", "G"]
    it = iter(d["route"])
    assert d["route"][0] == "B" and d["route"][-1] == "K" and all(v in it for v in d["via_order"])
