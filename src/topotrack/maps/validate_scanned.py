"""The map checks for a file read in columns (:mod:`.fastload`): the same checks, at numpy speed.

A map file as topotrack writes it is almost all plain items: nodes ``{name, x, y}`` and straight
two-way edges of two points. Those are checked here as whole columns, in :func:`.validate.in_runs`'
runs; an edge that is not (a curved track, a one-way edge, an unknown node, a value to look at
closely, an id given twice) is handed, as the very dict the full parser would have made, to the
per-item checks of :mod:`.validate`, which alone write messages. Where the nodes cannot be taken
at once — a node that is not plain or a name given twice — both lists go through :mod:`.validate`'s
own list checks, as dicts, as they do from the full parser. So a map file gives
the same map and the same problems on either path, a million-node file with a typo included.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .bulk import clear_of, fresh
from .checks import END_TOLERANCE_M, MAX_COORDINATE_M, MAX_WEIGHT, MIN_STEP_M, Collector, Problem, is_table
from .columns import EdgeColumns, NodeColumns
from .fastload import Scanned
from .validate import Recorder, check_edges, check_header, check_nodes, finish, record_edges

__all__ = ["check_scanned"]


def _nodes(s: Scanned) -> NodeColumns | None:
    """Every node, when all are plain and valid (a name, coordinates in range, no name twice); else ``None``."""
    if not len(s.names) or not min(map(len, s.names)) or not (np.abs(s.xy) <= MAX_COORDINATE_M).all():
        return None
    nodes = NodeColumns(len(s.names))
    nodes.extend(s.names, s.xy[:, 0].tolist(), s.xy[:, 1].tolist())
    return nodes.done() if len(nodes.rows) == len(s.names) else None


def _plain_edges(s: Scanned, xy_nodes: np.ndarray) -> np.ndarray:
    """By edge: a straight two-way track of two points within reach of its nodes, weights in range, none
    too close to a limit to call."""
    counts = np.diff(s.offsets)
    plain = (counts == 2) & ~s.one_way & ((s.weights >= 0) & (s.weights <= MAX_WEIGHT)).all(axis=1)
    first = np.minimum(s.offsets[:-1], max(len(s.points) - 2, 0))
    if len(s.points) >= 2:
        track = np.stack((s.points[first], s.points[first + 1]), axis=1)  # (E, 2 ends, 2 coordinates)
        ends = xy_nodes[s.rows]  # the same shape: each edge's start and end node
        gap = np.hypot(*np.moveaxis(track - ends, 2, 0)).max(axis=1)
        step = np.hypot(*(track[:, 1] - track[:, 0]).T)
        plain &= (
            (np.abs(track) <= MAX_COORDINATE_M).all(axis=(1, 2))
            & clear_of(gap, END_TOLERANCE_M, below=True)
            & clear_of(step, MIN_STEP_M, below=False)
        )
    return plain


def _node_dicts(s: Scanned) -> list[dict[str, Any]]:
    return [{"name": n, "x": x, "y": y} for n, (x, y) in zip(s.names, s.xy.tolist())]


def _edge_dict(s: Scanned, k: int) -> dict[str, Any]:
    """Edge ``k`` as the full parser gives it to the checks."""
    wf, wb = s.weights[k].tolist()
    start, end = s.ends_of(k)
    edge: dict[str, Any] = {"id": s.ids[k], "start": start, "end": end, "forward_weight": wf}
    edge |= {"one_way": True} if s.one_way[k] else {"backward_weight": wb}
    edge["points"] = s.points[s.offsets[k] : s.offsets[k + 1]].tolist()
    return edge


def _edges(c: Collector, s: Scanned, nodes: NodeColumns, by_row: bool) -> EdgeColumns:
    """Every edge, runs of plain ones with new ids as columns (where the nodes' rows are the file's,
    ``by_row``) and the others through the per-item checks (which name an id given twice)."""
    n_edges, names = len(s.ids), nodes.names
    if not by_row:  # the nodes' rows are the list checks': the edges as the full parser gives them
        return check_edges(c, [_edge_dict(s, k) for k in range(n_edges)], nodes)
    named = np.fromiter(map(len, s.ids), dtype=np.int64, count=n_edges) > 0
    plain = _plain_edges(s, nodes.coordinates()) & (s.rows >= 0).all(axis=1) & named

    def check_run(first: int, last: int, edges: EdgeColumns, seen: set[str]) -> tuple[list[bool], Recorder]:
        ids = s.ids[first:last]
        ok = (plain[first:last] & np.array(fresh(ids, seen), dtype=bool)).tolist()

        def record(a: int, b: int) -> None:
            lo, hi = first + a, first + b
            rows = s.rows[lo:hi]
            starts, ends = (list(map(names.__getitem__, rows[:, j].tolist())) for j in (0, 1))
            xy = np.concatenate((s.points[s.offsets[lo:hi]], s.points[s.offsets[lo:hi] + 1]), axis=1)
            edges.extend(
                ids[a:b],
                starts,
                ends,
                s.weights[lo:hi, 0].tolist(),
                s.weights[lo:hi, 1].tolist(),
                xy.reshape(-1, 2),
                np.ascontiguousarray(rows.T),
            )
            seen.update(ids[a:b])

        return ok, record

    return record_edges(c, n_edges, nodes, check_run, lambda k: _edge_dict(s, k))


def check_scanned(
    s: Scanned, source: str
) -> tuple[list[Problem], tuple[dict[str, Any], NodeColumns, EdgeColumns] | None]:
    """Every problem of a map read in columns and, when none is an error, its normalised keys, nodes and
    edges: what :func:`~topotrack.maps.validate.check_map_columns` gives for the parsed file."""
    c = Collector(source)
    out = check_header(c, s.header if is_table(s.header) else {})
    nodes = _nodes(s)
    by_row = nodes is not None
    if nodes is None:  # a node to check closely, or a name twice: the list checks, rows as they record them
        nodes = check_nodes(c, _node_dicts(s))
    return finish(c, out, nodes, _edges(c, s, nodes, by_row))
