"""Route planning, cross-checked against networkx and against the thesis' own MATLAB algorithm."""

import itertools
import math
import warnings

import networkx as nx
import pytest
from hypothesis import given
from hypothesis import strategies as st

from topotrack.errors import MapWarning, NoRouteError, UnknownEdgeError, UnknownNodeError
from topotrack.maps import TopoMap, build_map, load_map
from topotrack.planning.routes import RouteEdge, plan_route, route_cost, shortest_costs


def to_nx(m: TopoMap) -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(n.name for n in m.nodes)
    for e in m.edges:
        for a, b, w in ((e.start, e.end, e.forward_weight), (e.end, e.start, e.backward_weight)):
            if w is not None and (not g.has_edge(a, b) or g[a][b]["weight"] > w):
                g.add_edge(a, b, weight=w)
    return g


def assert_valid(m: TopoMap, route, start, goal):
    assert route.nodes[0] == start and route.nodes[-1] == goal
    assert len(route.edges) == len(route.nodes) - 1
    for (a, b), re_ in zip(itertools.pairwise(route.nodes), route.edges):
        e = m.edge(re_.id)
        assert (e.end, e.start) == (a, b) if re_.reversed else (e.start, e.end) == (a, b)
        assert e.weight(re_.reversed) is not None
    assert route.cost == pytest.approx(route_cost(m, route.edges), abs=1e-12)


def matlab_dijkstra(m: TopoMap, s: str, f: str):
    """Annex F.1 transcribed line by line (1-based indices, both directions of every edge)."""
    V = [n.name for n in m.nodes]
    E = [(V.index(e.start) + 1, V.index(e.end) + 1, e.forward_weight, e.backward_weight) for e in m.edges]
    s, f = V.index(s) + 1, V.index(f) + 1
    n = len(V)
    dist = {i: 1000 + i for i in range(1, n + 1)}
    pai = {i: 0 for i in range(1, n + 1)}
    dist[s] = 0
    S = []
    Q = list(range(1, n + 1))
    while Q:
        du = min(dist[q] for q in Q)
        posu = None
        for i in range(1, n + 1):
            if dist[i] == du:
                for j in Q:
                    if j == i:
                        posu = i
                        break
        S.append(posu)
        Q = [q for q in range(1, n + 1) if q not in S]
        for a, b, wf, wb in E:
            if a == posu and wf is not None and dist[b] > du + wf:
                dist[b] = du + wf
                pai[b] = posu
            if b == posu and wb is not None and dist[a] > du + wb:
                dist[a] = du + wb
                pai[a] = posu
    path = [f]
    while path[-1] != s:
        path.append(pai[path[-1]])
    return tuple(V[i - 1] for i in reversed(path)), dist[f]


@pytest.mark.parametrize("name", ["factory", "office", "piping"])
def test_every_pair_of_every_builtin_map_plans_at_least_cost(name):
    m = load_map(name)
    g = to_nx(m)
    lengths = dict(nx.all_pairs_dijkstra_path_length(g))
    for a, b in itertools.product([n.name for n in m.nodes], repeat=2):
        for tb in ("default", "thesis"):
            r = plan_route(m, a, b, tie_break=tb)
            assert_valid(m, r, a, b)
            assert r.cost == pytest.approx(lengths[a][b], abs=1e-9), (a, b, tb)


@pytest.mark.parametrize("name", ["factory", "office", "piping"])
def test_thesis_tie_break_reproduces_the_matlab_code_exactly(name):
    m = load_map(name)
    for a, b in itertools.product([n.name for n in m.nodes], repeat=2):
        nodes, cost = matlab_dijkstra(m, a, b)
        r = plan_route(m, a, b, tie_break="thesis")
        assert r.nodes == nodes and r.cost == cost, (a, b)


def test_figure_4_9_routes_on_the_piping_map():
    m = load_map("piping")
    got = {
        (a, b): [str(e) for e in plan_route(m, a, b, tie_break="thesis").edges]
        for a, b in [("Q", "H"), ("B", "U"), ("L", "J"), ("H", "K")]
    }
    assert got == {
        ("Q", "H"): ["T20", "T18", "T19", "T13", "T8"],
        ("B", "U"): ["T2", "T9", "-T7", "T22", "T25"],
        ("L", "J"): ["T16", "T18", "T19", "T13", "T8", "T11"],
        ("H", "K"): ["-T8", "-T13", "-T14", "-T15"],
    }


@st.composite
def random_maps(draw, weights=st.sampled_from([0.0, 0.1, 0.5, 1.0, 2.0, 3.0])):  # noqa: B008 -- hypothesis' way
    """Random multigraphs with many ties: nodes on the x axis, straight tracks, some one-way edges."""
    n = draw(st.integers(2, 9))
    names = [f"N{i}" for i in range(n)]
    edges = []
    for j in range(draw(st.integers(0, 18))):
        a, b = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        if a != b:
            wf, wb = draw(weights), draw(st.one_of(st.none(), weights))
            edges.append((f"T{j}", names[a], names[b], wf, wb, [(float(a), 0.0), (float(b), 0.0)]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)  # isolated nodes are fine here
        return build_map("rand", [(nm, float(i), 0.0) for i, nm in enumerate(names)], edges)


@given(m=random_maps(), data=st.data())
def test_dijkstra_matches_networkx_on_random_graphs(m, data):
    names = [n.name for n in m.nodes]
    a, b = data.draw(st.sampled_from(names)), data.draw(st.sampled_from(names))
    g = to_nx(m)
    try:
        expected = nx.dijkstra_path_length(g, a, b)
    except nx.NetworkXNoPath:
        with pytest.raises(NoRouteError):
            plan_route(m, a, b)
        return
    for tb in ("default", "thesis"):
        r = plan_route(m, a, b, tie_break=tb)
        assert_valid(m, r, a, b)
        assert r.cost == pytest.approx(expected, abs=1e-9)
    # default tie-break: the fewest edges among all least-cost routes
    fewest = (
        0
        if a == b
        else min(
            len(p) - 1
            for p in nx.all_simple_paths(g, a, b)
            if math.isclose(nx.path_weight(g, p, "weight"), expected, rel_tol=1e-9, abs_tol=1e-12)
        )
    )
    assert len(plan_route(m, a, b).edges) == fewest
    nodes, cost = matlab_dijkstra(m, a, b)
    r = plan_route(m, a, b, tie_break="thesis")
    assert r.nodes == nodes and r.cost == cost


def test_zero_weights_are_legal():
    m = load_map("office")
    r = plan_route(m, "H", "C")  # preferred direction all the way: every weight 0
    assert r.cost == 0.0 and r.nodes == ("H", "G", "F", "E", "D", "C")


def test_blocked_edges_and_no_route():
    m = load_map("factory")
    r = plan_route(m, "B", "K")
    assert "T13" in [e.id for e in r.edges]
    r2 = plan_route(m, "B", "K", blocked=["T13"])
    assert "T13" not in [e.id for e in r2.edges] and r2.cost > r.cost
    with pytest.raises(NoRouteError) as err:
        plan_route(m, "B", "K", blocked=["T13", "T16"])
    assert err.value.blocked == ("T13", "T16")
    assert str(err.value) == "map 'factory': no route from 'B' to 'K' with edges T13, T16 blocked"
    with pytest.raises(UnknownEdgeError, match="no edge 'T99'"):
        plan_route(m, "B", "K", blocked=["T99"])


def test_a_weight_function_may_hide_an_edge():
    m = load_map("factory")

    def hide(e, rev):
        return None if e.id == "T13" else e.weight(rev)

    a, b = plan_route(m, "B", "K", weight=hide), plan_route(m, "B", "K", blocked=["T13"])
    assert (a.nodes, a.edges, a.cost) == (b.nodes, b.edges, b.cost)
    with pytest.raises(ValueError, match="must be finite and non-negative"):
        plan_route(m, "B", "K", weight=lambda e, rev: -1.0)


def test_unknown_node_suggests_close_names():
    m = load_map("office")
    with pytest.raises(UnknownNodeError) as err:
        plan_route(m, "A6", "B")
    assert "map 'office' has no node 'A6'; did you mean" in str(err.value)
    assert "'A5'" in str(err.value)
    with pytest.raises(UnknownNodeError, match="""did you mean "M'"""):
        plan_route(load_map("office"), "B", "m'")


def test_start_equals_goal():
    r = plan_route(load_map("factory"), "M", "M")
    assert r.nodes == ("M",) and r.edges == () and r.cost == 0.0


def test_reversed_edges_walk_their_points_backwards():
    m = load_map("piping")
    r = plan_route(m, "H", "K")
    assert r.edges[0] == RouteEdge("T8", True)
    assert m.edge("T8").directed_points(True)[0] == m.node("H").xy


def test_shortest_costs_agree_with_networkx():
    m = load_map("piping")
    assert shortest_costs(m, "A") == pytest.approx(nx.single_source_dijkstra_path_length(to_nx(m), "A"))


def test_unknown_tie_break():
    with pytest.raises(ValueError, match="unknown tie_break 'first'"):
        plan_route(load_map("factory"), "B", "K", tie_break="first")


def _both_engines(m, *args, **kw):
    out = []
    for engine in ("python", "compiled"):
        try:
            out.append(plan_route(m, *args, engine=engine, **kw))
        except NoRouteError as err:
            out.append(str(err))
    return out


@pytest.mark.parametrize("name", ["factory", "office", "piping"])
def test_compiled_and_pure_python_engines_plan_the_same_routes(name):
    m = load_map(name)
    for a, b in itertools.product([n.name for n in m.nodes], repeat=2):
        for tb in ("default", "thesis"):
            py, nb = _both_engines(m, a, b, tie_break=tb)
            assert py == nb, (a, b, tb)
    for a in [n.name for n in m.nodes]:
        assert shortest_costs(m, a, engine="python") == shortest_costs(m, a, engine="compiled")


@given(m=random_maps(), data=st.data())
def test_compiled_engine_matches_pure_python_on_random_graphs(m, data):
    names = [n.name for n in m.nodes]
    a, b = data.draw(st.sampled_from(names)), data.draw(st.sampled_from(names))
    blocked = data.draw(st.lists(st.sampled_from([e.id for e in m.edges]), max_size=3)) if m.edges else []
    tb = data.draw(st.sampled_from(["default", "thesis"]))
    py, nb = _both_engines(m, a, b, blocked=blocked, tie_break=tb)
    assert py == nb
    assert shortest_costs(m, a, blocked=blocked, engine="python") == shortest_costs(
        m, a, blocked=blocked, engine="compiled"
    )


def test_unknown_engine():
    with pytest.raises(ValueError, match="unknown engine 'fast'"):
        plan_route(load_map("factory"), "B", "K", engine="fast")


def test_a_single_query_does_not_import_numba_and_auto_compiles_once_numba_is_loaded():
    import subprocess
    import sys

    code = (
        "import sys; from topotrack.maps import load_map; from topotrack.planning.routes import plan_route; "
        "m = load_map('office'); r1 = plan_route(m, 'A', 'A5'); a = 'numba' in sys.modules; "
        "import numba; r2 = plan_route(m, 'A', 'A5'); "
        "print(a, 'topotrack.planning._compiled' in sys.modules, r1 == r2)"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["False", "True", "True"]


@given(m=random_maps(), data=st.data())
def test_the_large_map_engine_plans_least_cost_routes_too(m, data):
    """Maps over LARGE_MAP_NODES go through scipy.sparse.csgraph; forced here on small random maps."""
    from topotrack.planning import large

    names = [n.name for n in m.nodes]
    a, b = data.draw(st.sampled_from(names)), data.draw(st.sampled_from(names))
    blocked = data.draw(st.lists(st.sampled_from([e.id for e in m.edges]), max_size=2)) if m.edges else []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MapWarning)  # nodes left isolated
        g = (
            to_nx(
                build_map(
                    "rest",
                    [(n.name, n.x, n.y) for n in m.nodes],
                    [
                        (e.id, e.start, e.end, e.forward_weight, e.backward_weight, e.points)
                        for e in m.edges
                        if e.id not in blocked
                    ],
                )
            )
            if blocked
            else to_nx(m)
        )
    original = large.LARGE_MAP_NODES
    large.LARGE_MAP_NODES = 0
    try:
        try:
            expected = nx.dijkstra_path_length(g, a, b)
        except nx.NetworkXNoPath:
            with pytest.raises(NoRouteError):
                plan_route(m, a, b, blocked=blocked)
            return
        r = plan_route(m, a, b, blocked=blocked)
    finally:
        large.LARGE_MAP_NODES = original
    assert_valid(m, r, a, b)
    assert not set(str(e).lstrip("-") for e in r.edges) & set(blocked)
    assert r.cost == pytest.approx(expected, abs=1e-9)
