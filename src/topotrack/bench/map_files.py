"""The large map file figures of ``topotrack bench``: a grid map's TOML and GeoJSON files (1 M nodes in a full
run) validated and planned on by the installed command, each in its own process, with its wall time and
peak memory.

The grid files are written here line by line in exactly the layout ``save_map`` gives the grid of
:func:`~topotrack.bench.maps.grid_map` (a test holds the two byte for byte): the writer
would take minutes at 1 M nodes, the measured commands seconds.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .maps import subprocess_json

__all__ = ["grid_toml_lines", "grid_geojson_lines", "write_grid_files", "map_file_commands"]


def _grid(n: int) -> Iterator[tuple[int, str, str, tuple[int, int], tuple[int, int], float, float]]:
    """The edges of ``grid_map(n)``: (k, start, end, start's (i, j), end's (i, j), forward, backward weight)."""
    w = np.random.default_rng(0).uniform(0.5, 1.5, size=4 * n * n).tolist()
    k = 0
    for i in range(n):
        for j in range(n):
            for b in ((i + 1, j), (i, j + 1)):
                if b[0] < n and b[1] < n:
                    yield k, f"{i}_{j}", f"{b[0]}_{b[1]}", (i, j), b, w[2 * k], w[2 * k + 1]
                    k += 1


def grid_toml_lines(n: int) -> Iterator[str]:
    """The TOML text of ``save_map(grid_map(n))``, in pieces."""
    yield f'name = "grid{n}x{n}"\nnodes = [\n'
    yield from (
        f'    {{ name = "{i}_{j}", x = {float(i)!r}, y = {float(j)!r} }},\n' for i in range(n) for j in range(n)
    )
    yield "]\n"
    for k, a, b, (ai, aj), (bi, bj), wf, wb in _grid(n):
        yield (
            f'\n[[edges]]\nid = "E{k}"\nstart = "{a}"\nend = "{b}"\nforward_weight = {wf!r}\n'
            f"backward_weight = {wb!r}\npoints = [\n    [\n        {float(ai)!r},\n        {float(aj)!r},\n    ],\n"
            f"    [\n        {float(bi)!r},\n        {float(bj)!r},\n    ],\n]\n"
        )


def grid_geojson_lines(n: int) -> Iterator[str]:
    """The Nav2 GeoJSON text of ``save_map(grid_map(n))``, in pieces."""
    yield f'{{\n "type": "FeatureCollection",\n "name": "grid{n}x{n}",\n "topotrack": {{\n  "format": 1\n }},\n'
    yield ' "features": [\n'
    point = (
        '  {{"type": "Feature", "geometry": {{"type": "Point", "coordinates": [{}, {}]}}, "properties": '
        '{{"id": {}, "frame": "map", "metadata": {{"name": "{}"}}}}}}'
    )
    line = (
        '  {{"type": "Feature", "geometry": {{"type": "LineString", "coordinates": [[{}, {}], [{}, {}]]}}, '
        '"properties": {{"id": {}, "startid": {}, "endid": {}, "cost": {!r}, "metadata": {{"name": "E{}", '
        '"direction": "{}", "forward_weight": {!r}, "backward_weight": {!r}}}}}}}'
    )
    parts = [point.format(float(i), float(j), i * n + j, f"{i}_{j}") for i in range(n) for j in range(n)]
    yield ",\n".join(parts)
    del parts
    fid = n * n
    for k, _, _, (ai, aj), (bi, bj), wf, wb in _grid(n):
        a, b = ai * n + aj, bi * n + bj
        yield ",\n" + line.format(float(ai), float(aj), float(bi), float(bj), fid, a, b, wf, k, "forward", wf, wb)
        yield ",\n" + line.format(float(bi), float(bj), float(ai), float(aj), fid + 1, b, a, wb, k, "backward", wf, wb)
        fid += 2
    yield "\n ]\n}\n"


def write_grid_files(n: int, folder: Path) -> dict[str, Path]:
    """``grid.toml`` and ``grid.geojson`` of ``grid_map(n)`` in ``folder``."""
    paths = {"toml": folder / "grid.toml", "geojson": folder / "grid.geojson"}
    for kind, lines in (("toml", grid_toml_lines(n)), ("geojson", grid_geojson_lines(n))):
        with open(paths[kind], "w", encoding="utf-8") as f:
            for piece in lines:
                f.write(piece)
    return paths


#: Runs a command and prints its wall time and peak memory. A child's peak (``ru_maxrss``) counts the memory of
#: the process it was forked from until it starts the command, so the bench — holding a 1 M-node map by then —
#: forks this small process to fork the command.
_MEASURE = """import json, os, subprocess, sys, time
t = time.perf_counter()
p = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
err = p.stderr.read().decode(errors="replace")
_, status, usage = os.wait4(p.pid, 0)
print(json.dumps({"wall_s": time.perf_counter() - t, "peak_kib": usage.ru_maxrss,
                  "rc": os.waitstatus_to_exitcode(status), "err": err[-2000:]}))
"""


def _measured(args: list[str]) -> tuple[float, float]:
    """Wall time [s] and peak resident memory [GB] of one run of ``args`` in a process of its own."""
    r = subprocess_json(_MEASURE, args=tuple(args))
    if r["rc"] != 0:
        raise RuntimeError(f"{' '.join(args)} failed: {r['err']}")
    return r["wall_s"], r["peak_kib"] * 1024 / 1e9  # ru_maxrss is in KiB on Linux


def map_file_commands(quick: bool) -> dict[str, Any]:
    """``topotrack map validate FILE`` and ``topotrack plan FILE 0_0 far-corner --no-memory`` on an n × n grid's
    files (n = 1000: 1 M nodes; 150 with ``quick``): the best of two runs after one that compiles or loads the
    scanner, each in its own process (one with ``quick``)."""
    n = 150 if quick else 1000
    exe = shutil.which("topotrack", path=str(Path(sys.executable).parent)) or "topotrack"
    out: dict[str, Any] = {"map_file_big_nodes": n * n}
    with tempfile.TemporaryDirectory() as folder:
        paths = write_grid_files(n, Path(folder))
        for kind, path in paths.items():
            out[f"map_file_big_{kind}_mb"] = path.stat().st_size / 1e6
            for name, args in (
                ("validate", [exe, "map", "validate", str(path)]),
                ("plan", [exe, "plan", str(path), "0_0", f"{n - 1}_{n - 1}", "--no-memory"]),
            ):
                _measured(args)
                runs = [_measured(args) for _ in range(1 if quick else 2)]
                out[f"map_{name}_{kind}_s"] = min(r[0] for r in runs)
                out[f"map_{name}_{kind}_peak_gb"] = max(r[1] for r in runs)
    return out
