"""The map checks for a run of plain items at once, in columns (what a large map is made of).

Nodes ``{name, x, y}`` and edges ``{id, start, end, forward_weight, backward_weight}`` (or with
``points`` = two [x, y] points, as :func:`~topotrack.maps.save_map` writes a straight edge) are
checked a run at a time: one pass in Python over the run's items for keys, types, ranges, new and
distinct names and ids, known nodes; numpy for the distances (ends within tolerance, no zero-length
track). Each item so found plain and valid is exactly one the per-item checks of :mod:`.validate`
would accept without a word, and each stretch of them is recorded at once; every other item goes, in
its place, through the per-item checks, which alone write messages (:func:`.validate.in_runs`). So
the messages, and the map, are the same either way — a run of one item included: one path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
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

__all__ = ["RUN", "node_run", "edge_run", "fresh", "clear_of"]

#: Items checked together: long enough that numpy's part costs little per item, short enough that the
#: run's columns stay in the cache through the passes (a 1 M-node grid with its points, as data, best of
#: three: 4.71 s in runs of 4 096, 4.63 s in runs of 8 192, 4.77 s in runs of 16 384; measured when a run
#: was taken all or nothing).
RUN = 8192

_NODE_KEYS = frozenset(PLAIN_NODE_KEYS)
_EDGE_KEYS = frozenset(PLAIN_EDGE_KEYS)
_EDGE_POINTS_KEYS = _EDGE_KEYS | {"points"}
_NUMBERS = PLAIN_NUMBER_TYPES
_M = MAX_COORDINATE_M
_NO_POINTS = ((math.nan, math.nan), (math.nan, math.nan))  # an edge without points: its nodes' positions
_NODE = tuple(map(itemgetter, PLAIN_NODE_KEYS))
_EDGE = tuple(map(itemgetter, PLAIN_EDGE_KEYS))
_POINTS = itemgetter("points")
#: Runs this short have their numbers compared one by one, not in an array.
_SHORT = 8
#: A distance this close to a limit is decided by the per-item checks' own arithmetic (math.dist),
#: not numpy's: relative to the limit, far above both's rounding error.
_MARGIN = 1e-9


def fresh(keys: list[Any], known: Any) -> list[bool]:
    """By key of ``keys``: a non-empty string in neither ``known`` (a set or a dict's keys) nor earlier in
    ``keys`` — a name or id given again is the per-item checks' to report, where it repeats."""
    try:
        every_new = _all_fresh(keys, known)
    except TypeError:  # a key that is no string (a list, a table): item by item below
        every_new = False
    if every_new:  # the usual run
        return [type(key) is str and key != "" for key in keys]
    earlier: set[str] = set()
    out = []
    for key in keys:
        new = type(key) is str and key != "" and key not in known and key not in earlier
        out.append(new)
        if type(key) is str:
            earlier.add(key)
    return out


def _point(p: Any) -> bool:
    """An [x, y] point of plain numbers within range."""
    return (
        type(p) in (list, tuple)
        and len(p) == 2
        and type(p[0]) in _NUMBERS
        and type(p[1]) in _NUMBERS
        and -_M <= p[0] <= _M
        and -_M <= p[1] <= _M
    )


def _all_fresh(keys: list[str], known: Any) -> bool:
    """No key of ``keys`` twice, none of them in ``known``."""
    return len(set(keys)) == len(keys) and known.isdisjoint(keys)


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


def _clear_of(d: np.ndarray, limit: float, below: bool) -> bool:
    return bool(clear_of(d, limit, below).all())


def _whole_nodes(run: list[Any], nodes: NodeColumns) -> bool:
    """Record ``run`` if it is all plain, valid nodes with new, distinct names (True); else False, untouched:
    the whole run at once, in passes at C speed (a large map's runs are all plain)."""
    if not _of_type(run, dict) or set(map(len, run)) != {len(PLAIN_NODE_KEYS)}:
        return False
    try:
        names, xs, ys = (list(map(get, run)) for get in _NODE)
    except KeyError:  # as many keys, not these
        return False
    if not _of_type(names, str) or not all(names) or not _all_fresh(names, nodes.rows.keys()):
        return False
    x = _numbers(xs, -MAX_COORDINATE_M, MAX_COORDINATE_M)
    y = _numbers(ys, -MAX_COORDINATE_M, MAX_COORDINATE_M)
    if x is None or y is None:
        return False
    nodes.extend(names, x, y)
    return True


def _whole_edges(run: list[Any], nodes: NodeColumns, xy_nodes: np.ndarray, edges: EdgeColumns, seen: set[str]) -> bool:
    """Record ``run`` if it is all plain, valid edges between known nodes, with ids new (not in ``seen``,
    which then takes them) and distinct (True); else False, untouched: the whole run at once, in passes at
    C speed (a large map's runs are all plain). ``xy_nodes`` (n, 2) are the nodes' coordinates by row [m]
    (NaN where wrong)."""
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
    if not _all_fresh(ids, seen):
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
        track = _tracks(raw) if _of_type(raw, list) and set(map(len, raw)) == {2} else None
        if (
            track is None
            or not (np.abs(track) <= _M).all()
            or not _clear_of(np.hypot(*np.moveaxis(track - ends_xy, 2, 0)).ravel(), END_TOLERANCE_M, below=True)
        ):
            return False
    if not _clear_of(np.hypot(*(track[:, 1] - track[:, 0]).T), MIN_STEP_M, below=False):
        return False
    edges.extend(ids, starts, ends, forward, backward, track.reshape(-1, 2), rows)
    seen.update(ids)
    return True


def _recorded(a: int, b: int) -> None:
    """The recorder of a run recorded whole already."""


def node_run(run: list[Any], nodes: NodeColumns) -> tuple[list[bool], Callable[[int, int], None]]:
    """By item of ``run``: a plain, valid node with a new name (``ok``); and ``record(a, b)``, which records
    the stretch ``run[a:b]`` of ok items at once. A run that is all plain is recorded whole at once."""
    if _whole_nodes(run, nodes):
        return [True] * len(run), _recorded
    names = [e.get("name") if type(e) is dict else None for e in run]
    ok = [  # (a NaN fails the range: comparisons with it are false)
        new
        and e.keys() == _NODE_KEYS
        and type(e["x"]) in _NUMBERS
        and type(e["y"]) in _NUMBERS
        and -_M <= e["x"] <= _M
        and -_M <= e["y"] <= _M
        for e, new in zip(run, fresh(names, nodes.rows.keys()))
    ]

    def record(a: int, b: int) -> None:
        part = run[a:b]
        nodes.extend(names[a:b], [float(e["x"]) for e in part], [float(e["y"]) for e in part])

    return ok, record


def _edge_keys(e: Any) -> bool:
    """A table of exactly a plain edge's keys, or those and a list of two ``points``."""
    return type(e) is dict and (
        e.keys() == _EDGE_KEYS
        or (e.keys() == _EDGE_POINTS_KEYS and type(e["points"]) is list and len(e["points"]) == 2)
    )


def _tracks(points: list[Any]) -> np.ndarray | None:
    """``points`` (two [x, y] each) as an (E, 2, 2) float array, when every point is a list or tuple of two
    plain numbers (checked for the whole run at once); else ``None``."""
    pts = [q for p in points for q in p]
    if not set(map(type, pts)) <= {list, tuple} or set(map(len, pts)) != {2}:
        return None
    if not set(map(type, [c for q in pts for c in q])) <= _NUMBERS:
        return None
    try:
        return np.array(points, dtype=float).reshape(len(points), 2, 2)
    except OverflowError:  # an integer beyond float range
        return None


def edge_run(
    run: list[Any], nodes: NodeColumns, xy_nodes: np.ndarray, edges: EdgeColumns, seen: set[str]
) -> tuple[list[bool], Callable[[int, int], None]]:
    """By item of ``run``: a plain, valid edge between known nodes with a new id (``ok``: not in ``seen``,
    not earlier in the run); and ``record(a, b)``, which records the stretch ``run[a:b]`` of ok items at
    once and adds their ids to ``seen``. ``xy_nodes`` (n, 2) are the nodes' coordinates by row [m] (NaN
    where wrong). A run that is all plain is recorded whole at once."""
    if _whole_edges(run, nodes, xy_nodes, edges, seen):
        return [True] * len(run), _recorded
    ids = [e.get("id") if type(e) is dict else None for e in run]
    keyed = [new and _edge_keys(e) for e, new in zip(run, fresh(ids, seen))]
    known = nodes.rows
    starts = [known.get(e["start"]) if k and type(e["start"]) is str else None for e, k in zip(run, keyed)]
    ends = [known.get(e["end"]) if k and type(e["end"]) is str else None for e, k in zip(run, keyed)]
    weights = [  # (a NaN fails the range: comparisons with it are false)
        k
        and type(e["forward_weight"]) in _NUMBERS
        and type(e["backward_weight"]) in _NUMBERS
        and 0 <= e["forward_weight"] <= MAX_WEIGHT
        and 0 <= e["backward_weight"] <= MAX_WEIGHT
        for e, k in zip(run, keyed)
    ]
    points = [e.get("points", _NO_POINTS) if k else _NO_POINTS for e, k in zip(run, keyed)]
    good = [w and a is not None and b is not None for w, a, b in zip(weights, starts, ends)]
    track = _tracks(points)
    if track is None:  # some point is not two plain numbers: those edges are not plain
        good = [g and (p is _NO_POINTS or (_point(p[0]) and _point(p[1]))) for g, p in zip(good, points)]
        track = _tracks([p if g else _NO_POINTS for p, g in zip(points, good)])
    rows = np.array(([a if g else 0 for a, g in zip(starts, good)], [b if g else 0 for b, g in zip(ends, good)]))
    if not len(xy_nodes):  # no node at all: no edge is ok, row 0 stands for the nodes it names
        xy_nodes = np.full((1, 2), np.nan)
    ends_xy = np.stack((xy_nodes[rows[0]], xy_nodes[rows[1]]), axis=1)  # (E, 2 ends, 2 coordinates)
    given = np.array([p is not _NO_POINTS for p in points], dtype=bool)
    within = (np.abs(track) <= _M).all(axis=(1, 2))  # (a NaN is not)
    track[~given] = ends_xy[~given]
    near = clear_of(np.hypot(*np.moveaxis(track - ends_xy, 2, 0)), END_TOLERANCE_M, below=True).all(axis=1)
    long = clear_of(np.hypot(*(track[:, 1] - track[:, 0]).T), MIN_STEP_M, below=False)
    ok = (np.array(good, dtype=bool) & (~given | (within & near)) & long).tolist()

    def record(a: int, b: int) -> None:
        part = run[a:b]
        edges.extend(
            ids[a:b],
            [e["start"] for e in part],
            [e["end"] for e in part],
            [float(e["forward_weight"]) for e in part],
            [float(e["backward_weight"]) for e in part],
            track[a:b].reshape(-1, 2),
            rows[:, a:b],
        )
        seen.update(ids[a:b])

    return ok, record


def clear_of(d: np.ndarray, limit: float, below: bool) -> np.ndarray:
    """By distance in ``d``: on its side of ``limit`` (≤ it if ``below``, else ≥), not too close to call (and
    not NaN, as from a node whose coordinates are wrong)."""
    return d <= limit * (1 - _MARGIN) if below else d >= limit * (1 + _MARGIN)
