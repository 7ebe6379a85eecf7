"""The map checks for a run of plain items at once, in columns (what a large map is made of).

A run of nodes ``{name, x, y}`` or of edges ``{id, start, end, forward_weight, backward_weight}``
(or with ``points`` = two [x, y] points, as :func:`~topotrack.maps.save_map` writes a straight
edge) is checked with a few passes at C speed and numpy: types, ranges, distinct names, known
nodes, ends within tolerance. A run that passes is exactly a run of items each of which the
per-item checks of :mod:`.validate` would accept without a word, so it is recorded at once; a run
with anything else in it — one odd item is enough — is left untouched, and :func:`.validate.in_runs`
halves it, down to single items (a run of one), the odd ones of which go through the per-item checks,
which alone write messages. So the messages, and the map, are the same either way.
"""

from __future__ import annotations

from itertools import chain
from operator import itemgetter
from typing import Any

import numpy as np

from .checks import (
    END_TOLERANCE_M,
    MAX_COORDINATE_M,
    MAX_WEIGHT,
    MIN_STEP_M,
    PLAIN_EDGE_KEYS,
    PLAIN_NODE_KEYS,
    PLAIN_NUMBER_TYPES,
)
from .columns import EdgeColumns, NodeColumns

__all__ = [
    "RUN",
    "node_shapes",
    "edge_shapes",
    "nodes_in_bulk",
    "edges_in_bulk",
    "fresh",
    "clear_of",
]

#: Items checked together: long enough that a pass costs little per item, short enough that the run stays
#: in the cache through its dozen passes and that one odd item sends only a few thousand others through
#: the per-item checks (a 1 M-node grid with its points, as data, best of three: 4.71 s in runs of 4 096, 4.63 s in
#: runs of 8 192, 4.77 s in runs of 16 384).
RUN = 8192

_NODE_KEYS = frozenset(PLAIN_NODE_KEYS)
_EDGE_KEYS = frozenset(PLAIN_EDGE_KEYS)
_EDGE_POINTS_KEYS = _EDGE_KEYS | {"points"}
_NODE = tuple(map(itemgetter, PLAIN_NODE_KEYS))
_EDGE = tuple(map(itemgetter, PLAIN_EDGE_KEYS))
_POINTS = itemgetter("points")
#: Runs this short have their numbers compared one by one, not in an array.
_SHORT = 8
#: A distance this close to a limit is decided by the per-item checks' own arithmetic (math.dist),
#: not numpy's: relative to the limit, far above both's rounding error.
_MARGIN = 1e-9


def _of_type(values: list[Any], kind: type) -> bool:
    return set(map(type, values)) == {kind}


def _numbers(values: list[Any], low: float, high: float) -> list[float] | None:
    """``values`` as floats if each is a float or int in [low, high] (NaN is not); else ``None``."""
    kinds = set(map(type, values))
    if not kinds <= PLAIN_NUMBER_TYPES:
        return None
    if len(values) <= _SHORT:  # a comparison each costs less than numpy's set-up (a NaN compares false)
        if not all(low <= v <= high for v in values):
            return None
    else:
        try:
            a = np.array(values, dtype=float)
        except OverflowError:  # an integer beyond float range
            return None
        if not ((a >= low) & (a <= high)).all():
            return None
    return values if kinds == {float} else [float(v) for v in values]


def node_shapes(run: list[Any]) -> list[bool]:
    """By item of ``run``: a table of exactly a plain node's keys (what :func:`nodes_in_bulk` may take)."""
    return [type(e) is dict and e.keys() == _NODE_KEYS for e in run]


def edge_shapes(run: list[Any]) -> list[bool]:
    """By item of ``run``: a table of exactly a plain edge's keys, or those and a list of two ``points``."""
    return [type(e) is dict and (e.keys() == _EDGE_KEYS or _two_point_keys(e)) for e in run]


def _two_point_keys(e: dict[str, Any]) -> bool:
    return e.keys() == _EDGE_POINTS_KEYS and type(e["points"]) is list and len(e["points"]) == 2


def fresh(keys: list[str], known: Any) -> bool:
    """No key of ``keys`` twice, none of them in ``known`` (a set or a dict's keys): a run that repeats a
    name or an id is left to the per-item checks, which say where (so nothing is read twice)."""
    return len(set(keys)) == len(keys) and known.isdisjoint(keys)


def nodes_in_bulk(run: list[Any], nodes: NodeColumns) -> bool:
    """Record ``run`` if it is all plain, valid nodes with new, distinct names (True); else False, untouched."""
    if not _of_type(run, dict) or set(map(len, run)) != {len(PLAIN_NODE_KEYS)}:
        return False
    try:
        names, xs, ys = (list(map(get, run)) for get in _NODE)
    except KeyError:  # as many keys, not these
        return False
    if not _of_type(names, str) or not all(names) or not fresh(names, nodes.rows.keys()):
        return False
    x = _numbers(xs, -MAX_COORDINATE_M, MAX_COORDINATE_M)
    y = _numbers(ys, -MAX_COORDINATE_M, MAX_COORDINATE_M)
    if x is None or y is None:
        return False
    nodes.extend(names, x, y)
    return True


def clear_of(d: np.ndarray, limit: float, below: bool) -> np.ndarray:
    """By distance in ``d``: on its side of ``limit`` (≤ it if ``below``, else ≥), not too close to call (and
    not NaN, as from a node whose coordinates are wrong)."""
    return d <= limit * (1 - _MARGIN) if below else d >= limit * (1 + _MARGIN)


def _clear_of(d: np.ndarray, limit: float, below: bool) -> bool:
    return bool(clear_of(d, limit, below).all())


def _two_points(raw: list[Any]) -> np.ndarray | None:
    """Tracks of two [x, y] points each, as an (E, 2, 2) array [m]; ``None`` unless every one is that."""
    if not _of_type(raw, list) or set(map(len, raw)) != {2}:
        return None
    pts = list(chain.from_iterable(raw))
    if not set(map(type, pts)) <= {list, tuple} or set(map(len, pts)) != {2}:
        return None
    vals = _numbers(list(chain.from_iterable(pts)), -MAX_COORDINATE_M, MAX_COORDINATE_M)
    return None if vals is None else np.array(vals, dtype=float).reshape(-1, 2, 2)


def edges_in_bulk(run: list[Any], nodes: NodeColumns, xy_nodes: np.ndarray, edges: EdgeColumns, seen: set[str]) -> bool:
    """Record ``run`` if it is all plain, valid edges between known nodes, with ids new (not in ``seen``,
    which then takes them) and distinct (True); else False, untouched. ``xy_nodes`` (n, 2) are the nodes'
    coordinates by row [m] (NaN where wrong)."""
    if not _of_type(run, dict):
        return False
    sizes, plain = set(map(len, run)), len(PLAIN_EDGE_KEYS)
    if sizes != {plain} and sizes != {plain + 1}:  # without or with points
        return False
    try:
        ids, starts, ends, wf, wb = (list(map(get, run)) for get in _EDGE)
        raw = list(map(_POINTS, run)) if sizes == {plain + 1} else None
    except KeyError:
        return False
    if not _of_type(ids, str) or not all(ids) or not _of_type(starts, str) or not _of_type(ends, str):
        return False
    if not fresh(ids, seen):
        return False
    forward, backward = _numbers(wf, 0.0, MAX_WEIGHT), _numbers(wb, 0.0, MAX_WEIGHT)
    rows_a, rows_b = list(map(nodes.rows.get, starts)), list(map(nodes.rows.get, ends))
    if forward is None or backward is None or None in rows_a or None in rows_b:
        return False
    rows = np.array((rows_a, rows_b), dtype=np.int64)
    ends_xy = np.stack((xy_nodes[rows[0]], xy_nodes[rows[1]]), axis=1)  # (E, 2 ends, 2 coordinates)
    if raw is None:
        track = ends_xy
    else:
        track = _two_points(raw)
        if track is None or not _clear_of(
            np.hypot(*np.moveaxis(track - ends_xy, 2, 0)).ravel(), END_TOLERANCE_M, below=True
        ):
            return False
    if not _clear_of(np.hypot(*(track[:, 1] - track[:, 0]).T), MIN_STEP_M, below=False):
        return False
    edges.extend(ids, starts, ends, forward, backward, track.reshape(-1, 2), rows)
    seen.update(ids)
    return True
