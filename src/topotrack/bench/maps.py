"""The map and planner figures of ``topotrack bench``: a grid map loaded as data and from its files, and
path queries on the office map and on the grid against rustworkx, networkx and scipy.sparse.csgraph
(the 1 M-node map files: :mod:`.map_files`).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..maps import io, load_map, map_from_dict, save_map
from ..planning.routes import plan_route

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run; the
# optional extras topotrack[bench] (networkx), topotrack[bench] (rustworkx) only where used.

__all__ = ["median_time", "subprocess_json", "grid_map", "map_files", "scanner_vs_parsers", "planner"]


def median_time(fn, repeat: int = 7, number: int = 1) -> float:
    """The median wall time of ``fn()`` [s] over ``repeat`` rounds of ``number`` calls."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t) / number)
    return statistics.median(times)


def subprocess_json(code: str, env: dict[str, str] | None = None, args: tuple[str, ...] = ()) -> dict:
    """Run ``python -c code *args`` in a fresh process (``env`` added to this one's) and return the JSON object
    its last line of output holds."""
    p = subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        timeout=900,
    )
    if p.returncode != 0:
        raise RuntimeError(f"benchmark subprocess failed: {p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def grid_map(n: int):
    """An n × n grid map built from plain data (random weights, seed 0): the map, the seconds
    ``map_from_dict`` took, and its edges as data."""

    rng = np.random.default_rng(0)
    nodes = [{"name": f"{i}_{j}", "x": float(i), "y": float(j)} for i in range(n) for j in range(n)]
    edges = []
    w = rng.uniform(0.5, 1.5, size=4 * n * n)
    k = 0
    for i in range(n):
        for j in range(n):
            for a, b in (((i, j), (i + 1, j)), ((i, j), (i, j + 1))):
                if b[0] < n and b[1] < n:
                    edges.append(
                        {
                            "id": f"E{k}",
                            "start": f"{a[0]}_{a[1]}",
                            "end": f"{b[0]}_{b[1]}",
                            "forward_weight": float(w[2 * k]),
                            "backward_weight": float(w[2 * k + 1]),
                        }
                    )
                    k += 1
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = map_from_dict({"name": f"grid{n}x{n}", "nodes": nodes, "edges": edges})
    return m, time.perf_counter() - t, edges


def map_files(quick: bool) -> dict[str, Any]:
    """Loading a grid map's file in each format (40 000 nodes, 200 × 200; 3 600 with ``quick``): the parse,
    the Nav2 conversion for GeoJSON, the checks and the map; and TOML and GeoJSON through the scanner and
    through the full parsers only."""

    n = 60 if quick else 200
    m, _, _ = grid_map(n)
    out: dict[str, Any] = {"map_file_nodes": n * n}
    with tempfile.TemporaryDirectory() as folder:
        paths = {kind: save_map(m, Path(folder) / f"grid.{kind}") for kind in ("toml", "yaml", "geojson")}
        for kind, path in paths.items():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out[f"map_{kind}_load_s"] = median_time(lambda path=path: load_map(path), repeat=3)
        out.update(scanner_vs_parsers({kind: paths[kind] for kind in ("toml", "geojson")}))
    out["map_yaml_vs_toml"] = out["map_yaml_load_s"] / out["map_toml_load_s"]
    return out


def scanner_vs_parsers(paths: dict[str, Path]) -> dict[str, Any]:
    """Loading the grid files through the scanner and through the full parsers only, side by side."""

    out: dict[str, Any] = {}
    old = io.FAST_FILE_BYTES
    try:
        for kind, path in paths.items():
            for way, limit in (("scanner", 0), ("parsers", 1 << 62)):
                io.FAST_FILE_BYTES = limit
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    out[f"map_{kind}_{way}_s"] = median_time(lambda path=path: load_map(path), repeat=3)
            out[f"map_{kind}_scanner_vs_parsers"] = out[f"map_{kind}_scanner_s"] / out[f"map_{kind}_parsers_s"]
    finally:
        io.FAST_FILE_BYTES = old
    return out


def planner(quick: bool) -> dict[str, Any]:
    import networkx as nx
    import rustworkx as rx
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    out: dict[str, Any] = {}
    m = load_map("office")
    names = [nd.name for nd in m.nodes]
    rng = np.random.default_rng(1)
    pairs = [tuple(rng.choice(names, 2, replace=False)) for _ in range(50)]
    g_rx = rx.PyDiGraph()
    idx = {nm: g_rx.add_node(nm) for nm in names}
    g_nx = nx.DiGraph()
    for e in m.edges:
        for a, b, w in ((e.start, e.end, e.forward_weight), (e.end, e.start, e.backward_weight)):
            if w is not None:
                g_rx.add_edge(idx[a], idx[b], w)
                g_nx.add_edge(a, b, weight=w)
    plan_route(m, *pairs[0])

    def ours(engine: str = "compiled"):
        for a, b in pairs:
            plan_route(m, a, b, engine=engine)

    def rust():
        for a, b in pairs:
            rx.dijkstra_shortest_paths(g_rx, idx[a], idx[b], weight_fn=float)

    def netx():
        for a, b in pairs:
            nx.dijkstra_path(g_nx, a, b)

    t_ours, t_rx, t_nx = (median_time(f) / len(pairs) for f in (ours, rust, netx))
    t_py = median_time(lambda: ours("python")) / len(pairs)
    out.update(
        {
            "planner_small_query_s": t_ours,
            "planner_small_python_query_s": t_py,
            "planner_compiled_speedup_vs_python": t_py / t_ours,
            "rustworkx_small_query_s": t_rx,
            "networkx_small_query_s": t_nx,
            "planner_small_vs_rustworkx": t_ours / t_rx,
            "planner_small_vs_networkx": t_ours / t_nx,
        }
    )

    n = 200 if quick else 1000
    big, load_s, edges = grid_map(n)
    src, dst = "0_0", f"{n - 1}_{n - 1}"
    tracemalloc.start()
    t = time.perf_counter()
    plan_route(big, src, dst)  # builds the CSR once (kept on the map)
    first = time.perf_counter() - t
    _, peak_ours = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    t_ours = median_time(lambda: plan_route(big, src, dst), repeat=5)
    index = {nd.name: k for k, nd in enumerate(big.nodes)}
    rows = [index[e["start"]] for e in edges] + [index[e["end"]] for e in edges]
    cols = [index[e["end"]] for e in edges] + [index[e["start"]] for e in edges]
    vals = [e["forward_weight"] for e in edges] + [e["backward_weight"] for e in edges]
    tracemalloc.start()
    t = time.perf_counter()
    csr = coo_matrix((vals, (rows, cols)), shape=(n * n, n * n)).tocsr()
    build_scipy = time.perf_counter() - t
    dijkstra(csr, directed=True, indices=index[src], return_predecessors=True)
    _, peak_scipy = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    t_scipy = median_time(lambda: dijkstra(csr, directed=True, indices=index[src], return_predecessors=True), 5)
    out.update(
        {
            "graph_nodes": n * n,
            "graph_directed_edges": 2 * len(edges),
            "map_load_s": load_s,
            "planner_large_first_query_s": first,
            "planner_large_query_s": t_ours,
            "scipy_csr_build_s": build_scipy,
            "scipy_query_s": t_scipy,
            "planner_1m_vs_scipy": t_ours / t_scipy,
            "planner_memory_vs_scipy": peak_ours / max(peak_scipy, 1),
        }
    )
    return out
