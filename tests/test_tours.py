"""Coverage tours (the windy postman): proved optimal on the built-in maps, checked by an independent
verifier, against networkx's Chinese postman where the weights are symmetric, and as a user runs it."""

import itertools
import json

import networkx as nx
import numpy as np
import pytest

from topotrack.errors import MapError, UnknownEdgeError
from topotrack.maps import build_map, load_map
from topotrack.planning.tours import cover_tour

from _cli import run_cli


def _verify(m, tour, start, required):
    """Independently: a closed walk from ``start`` whose edges join its nodes in their direction of travel
    (closed directions never used), every required edge driven, the cost the sum of the directed weights."""
    edges = {e.id: e for e in m.edges}
    assert tour.nodes[0] == tour.nodes[-1] == start and len(tour.edges) == len(tour.nodes) - 1
    total = 0.0
    for a, b, e in zip(tour.nodes, tour.nodes[1:], tour.edges):
        edge = edges[e.id]
        w = edge.backward_weight if e.reversed else edge.forward_weight
        assert w is not None and ((edge.end, edge.start) if e.reversed else (edge.start, edge.end)) == (a, b)
        total += w
    assert set(required) <= {e.id for e in tour.edges}
    assert total == pytest.approx(tour.cost, rel=1e-9, abs=1e-12)
    assert tour.lower_bound <= tour.cost + 1e-9


@pytest.mark.parametrize("name,start", [("factory", "B"), ("office", "A"), ("piping", "L")])
def test_covering_every_edge_of_the_built_in_maps_is_proved_optimal(name, start):
    m = load_map(name)
    t = cover_tour(m, start, time_limit_s=10.0)
    assert t.optimal and t.lower_bound == pytest.approx(t.cost)
    _verify(m, t, start, [e.id for e in m.edges])


def test_the_factory_tour_is_no_dearer_than_the_thesis_hand_tour():
    m = load_map("factory")
    hand = "B C M J K L M G H I M D E F M A B".split()
    from topotrack.missions.inspection import tour_route

    assert cover_tour(m, "B").cost <= tour_route(m, hand).cost + 1e-9


def _grid(n, seed, symmetric):
    rng = np.random.default_rng(seed)
    nodes = [(f"N{i}_{j}", 0.5 * i, 0.5 * j) for i in range(n) for j in range(n)]
    edges, k = [], 0
    for i, j in itertools.product(range(n), repeat=2):
        for di, dj in ((1, 0), (0, 1)):
            if i + di < n and j + dj < n and rng.random() < 0.8:
                fw = float(rng.uniform(0.5, 2.0))
                bw = fw if symmetric else float(rng.uniform(0.5, 2.0))
                a, b = f"N{i}_{j}", f"N{i + di}_{j + dj}"
                k += 1
                edges.append((f"T{k}", a, b, fw, bw, [(0.5 * i, 0.5 * j), (0.5 * (i + di), 0.5 * (j + dj))]))
    return build_map(f"grid{seed}", nodes, edges)


@pytest.mark.parametrize("seed", range(4))
def test_with_symmetric_weights_the_cost_is_networkx_chinese_postman(seed):
    m = _grid(4, seed, symmetric=True)
    g = nx.MultiGraph()
    g.add_weighted_edges_from([(e.start, e.end, e.forward_weight) for e in m.edges])
    giant = max(nx.connected_components(g), key=len)
    start = sorted(giant)[0]
    cover = [e.id for e in m.edges if e.start in giant]
    t = cover_tour(m, start, cover=cover)
    _verify(m, t, start, cover)
    # the Chinese postman by networkx: the edges once, plus a minimum matching of the odd nodes
    sub = g.subgraph(giant)
    odd = [v for v, d in sub.degree() if d % 2]
    dist = dict(nx.all_pairs_dijkstra_path_length(sub))
    k = nx.Graph()
    k.add_weighted_edges_from((a, b, -dist[a][b]) for a, b in itertools.combinations(odd, 2))
    match = nx.max_weight_matching(k, maxcardinality=True)
    expected = sum(w for _, _, w in sub.edges(data="weight")) + sum(dist[a][b] for a, b in match)
    assert t.cost == pytest.approx(expected, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_windy_tours_of_random_maps_cover_what_is_asked_from_far_away(seed):
    m = _grid(5, seed, symmetric=False)
    rng = np.random.default_rng(seed)
    cover = sorted(rng.choice([e.id for e in m.edges], size=4, replace=False).tolist())  # scattered: rural
    g = nx.Graph([(e.start, e.end) for e in m.edges])
    start = next(v for v in sorted(g) if all(nx.has_path(g, v, e.start) for e in m.edges if e.id in cover))
    t = cover_tour(m, start, cover=cover)
    assert t.optimal
    _verify(m, t, start, cover)


def test_bad_requests_are_named():
    m = load_map("factory")
    with pytest.raises(UnknownEdgeError):
        cover_tour(m, "B", cover=["T99"])
    with pytest.raises(MapError, match="blocked"):
        cover_tour(m, "B", cover=["T5"], blocked=["T5"])
    assert cover_tour(m, "B", cover=[]).nodes == ("B",)


def test_tour_on_the_command_line():
    p = run_cli("tour", "factory", "--start", "B", "--json", timeout=120)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert list(d) == [
        "map",
        "start",
        "nodes",
        "edges",
        "cost",
        "lower_bound",
        "optimal",
        "covered",
        "solver",
        "wall_s",
    ]
    assert d["optimal"] and d["nodes"][0] == d["nodes"][-1] == "B" and len(d["covered"]) == 16
    p = run_cli("tour", "factory", "--cover", "T2,T99", timeout=120)
    assert p.returncode != 0 and "T99" in p.stderr and "Traceback" not in p.stderr


def test_tour_png_is_checked_before_any_work_and_written_whole(tmp_path):
    p = run_cli("tour", "factory", "--png", str(tmp_path), timeout=120)
    assert p.returncode != 0 and "folder" in p.stderr and "Traceback" not in p.stderr
    p = run_cli("tour", "factory", "--png", str(tmp_path / "t.png"), timeout=120)
    assert p.returncode == 0 and (tmp_path / "t.png").read_bytes().startswith(b"\x89PNG")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["t.png"]  # no temporary file left


def test_inspect_tour_auto_drives_the_computed_tour():
    p = run_cli("inspect", "factory", "--tour", "auto", "--start", "B", "--json", timeout=600)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    m = load_map("factory")
    assert d["reached"] and d["route"] == list(cover_tour(m, "B").nodes)


def test_inspect_tour_auto_drives_a_tour_that_turns_back_at_dead_ends():
    p = run_cli("inspect", "piping", "--tour", "auto", "--json", timeout=600)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    tour = cover_tour(load_map("piping"), d["route"][0])
    assert any(a.id == b.id for a, b in zip(tour.edges, tour.edges[1:]))  # it does turn back
    assert d["reached"] and d["outcome"] == "done" and d["route"] == list(tour.nodes)
