"""Reading a large map file as topotrack writes it straight into columns (see :mod:`.scan`).

:func:`read_columns` gives the map's own keys (parsed by the full parser: they are a few lines) and
its nodes and edges as arrays, or ``None`` when the file is not in the layout the scanner reads —
then the caller reads it with the full parsers, which alone write messages about a file's text.
"""

from __future__ import annotations

import mmap
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MapFileError, MapValidationError
from . import scan
from .geojson import geojson_to_dict
from .parse import parse_text

__all__ = ["Scanned", "read_columns"]

DONE, FULL = scan.lex.DONE, scan.lex.FULL


@dataclass(frozen=True)
class Scanned:
    """A map file read into columns: ``header`` the map's own keys as the full parser reads them (for
    GeoJSON, as converted to the human format), then nodes and edges (see the field comments)."""

    header: dict[str, Any]
    names: list[str]  # node names, in file order
    xy: np.ndarray  # (n, 2) node coordinates [m]
    ids: list[str]  # edge ids
    rows: np.ndarray  # (E, 2) start and end node rows (-1: no such node)
    weights: np.ndarray  # (E, 2) forward and backward weight (backward 0 where one-way)
    one_way: np.ndarray  # (E,) bool
    offsets: np.ndarray  # (E + 1,) each edge's first control point
    points: np.ndarray  # (P, 2) control points [m]
    end_names: list[str] | None = None  # every edge's start and end name, where one is not a node's

    def ends_of(self, k: int) -> tuple[str, str]:
        """Edge ``k``'s start and end node names, as written."""
        a, b = self.rows[k].tolist()
        return (
            self.names[a] if a >= 0 else self.end_names[2 * k],  # type: ignore[index]
            self.names[b] if b >= 0 else self.end_names[2 * k + 1],
        )  # type: ignore[index]


_TOML_NODE = scan.lex.literals("    { name = ", ", x = ", ", y = ", " },\n")
_TOML_EDGE = scan.lex.literals(
    "[[edges]]\nid = ",
    "\n[[edges]]\nid = ",
    "\nstart = ",
    "\nend = ",
    "\nforward_weight = ",
    "\nbackward_weight = ",
    "\npoints = [\n",
    "\none_way = true\npoints = [\n",
    "    [\n        ",
    ",\n        ",
    ",\n    ],\n",
)
_GEOJSON = scan.lex.literals(
    '  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [',
    ", ",
    ']}, "properties": {"id": ',
    ', "frame": "map"',
    "}}",
    ', "metadata": {"name": ',
    "}}}",
    ",\n",
    "\n ]\n}",
    '  {"type": "Feature", "geometry": {"type": "LineString", "coordinates": [',
    "[",
    "]",
    ', "startid": ',
    ', "endid": ',
    ', "cost": ',
    ', "direction": "forward", "forward_weight": ',
    ', "direction": "backward", "forward_weight": ',
    ', "backward_weight": ',
    "null",
    "}}}",
)
_NODES_AT = b"nodes = [\n"
_EDGES_AT = b"[[edges]]\n"
_FEATURES_AT = b',\n "features": [\n'


class _Room:
    """Arrays a resumable scanner fills, by item: made larger (twice) when the scanner says it is full."""

    def __init__(self, size: int, **shapes: tuple[tuple[int, ...], type]) -> None:
        self.arrays = {name: np.zeros((size, *shape), dtype) for name, (shape, dtype) in shapes.items()}

    def grow(self) -> None:
        for name, a in self.arrays.items():
            bigger = np.zeros((2 * len(a), *a.shape[1:]), a.dtype)
            bigger[: len(a)] = a
            self.arrays[name] = bigger

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def cut(self, size: int) -> dict[str, np.ndarray]:
        return {name: a[:size] for name, a in self.arrays.items()}


def _run(room: _Room, step: Any, full: int) -> tuple:
    """Call ``step(room)`` until it is no longer full (its last value the status)."""
    while True:
        out = step(room)
        if out[-1] != full:
            return out
        room.grow()


def _texts(b: np.ndarray, s: np.ndarray, e: np.ndarray) -> list[str] | None:
    """The spans' texts (strict UTF-8), or ``None`` where the bytes are not UTF-8."""
    if len(s) == 0:
        return []
    try:
        return scan.lex.gather(b, s, e, 10).tobytes().decode("utf-8").split("\n")
    except UnicodeDecodeError:
        return None


def _exact(b: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray | None:
    """``values`` with each NaN at a text position (``at`` ≥ 0) parsed from its literal, correctly rounded
    (numpy's text parser rounds as ``float()`` does); ``None`` if a literal does not parse."""
    flat, where = values.reshape(-1), np.ascontiguousarray(at).reshape(-1)
    hard = np.flatnonzero(np.isnan(flat) & (where >= 0))
    if hard.size:
        starts = where[hard]
        text = scan.lex.gather(b, starts, scan.lex.span_ends(b, starts), 32).tobytes()
        parsed = np.fromstring(text, dtype=float, sep=" ")
        if parsed.size != hard.size:
            return None
        flat[hard] = parsed
    return values


def _parse_head(text: bytes, kind: str, source: str) -> dict[str, Any] | None:
    """The map's own keys, parsed by the full parser; ``None`` where that fails or they hold nodes or edges."""

    try:
        data = parse_text(text.decode("utf-8"), kind, source)
    except (MapFileError, UnicodeDecodeError):
        return None
    return data if isinstance(data, dict) and "nodes" not in data and "edges" not in data else None


def _rows_guess(raw: mmap.mmap, per_item: int) -> int:
    return max(16, len(raw) // per_item)


def _toml(raw: mmap.mmap, b: np.ndarray, source: str) -> Scanned | None:
    at = raw.find(_NODES_AT)
    if at < 0 or (at > 0 and raw[at - 1] != 10):
        return None
    head = raw[:at]
    if any(line.lstrip().startswith(b"[") for line in head.split(b"\n")):
        return None  # a table header before the nodes: they would not be the map's own
    pow10, toml = scan.lex.POW10, scan.toml
    nodes = _Room(_rows_guess(raw, 600), s=((), np.int64), e=((), np.int64), xy=((2,), float), at=((2,), np.int64))
    n, p, status = _run(
        nodes,
        lambda r: toml.nodes(b, at + len(_NODES_AT), 0, r["s"], r["e"], r["xy"], r["at"], pow10, _TOML_NODE),
        FULL,
    )
    edges_at = raw.find(_EDGES_AT, p)
    if status != DONE or n == 0 or edges_at < 0 or raw[edges_at - 1] != 10:
        return None
    header = _parse_head(head + raw[p:edges_at], "toml", source)
    if header is None:
        return None
    guess = _rows_guess(raw, 240)
    edges = _Room(
        guess,
        ids=((2,), np.int64),
        ends=((4,), np.int64),
        w=((2,), float),
        w_at=((2,), np.int64),
        one_way=((), bool),
        offsets=((), np.int64),
    )
    points = _Room(2 * guess, xy=((2,), float), at=((2,), np.int64))
    m, k, p, status = 0, 0, edges_at, FULL
    while status == FULL:
        e, q = edges, points
        m, k, p, status = toml.edges(
            b,
            p,
            m,
            k,
            e["ids"],
            e["ends"],
            e["w"],
            e["w_at"],
            e["one_way"],
            e["offsets"],
            q["xy"],
            q["at"],
            pow10,
            _TOML_EDGE,
        )
        if status == FULL:
            (edges if m + 1 >= len(e["ids"]) else points).grow()
    if status != DONE or m == 0:
        return None
    node_cols, edge_cols = nodes.cut(n), edges.cut(m + 1)
    table, _ = scan.lex.name_table(b, node_cols["s"], node_cols["e"])  # (a name twice: the checks say which)
    ends = edge_cols["ends"][:m]
    rows = np.stack(
        [
            scan.lex.lookup(
                b,
                table,
                node_cols["s"],
                node_cols["e"],
                np.ascontiguousarray(ends[:, 2 * j]),
                np.ascontiguousarray(ends[:, 2 * j + 1]),
            )
            for j in (0, 1)
        ],
        axis=1,
    )
    end_names = None
    if (rows < 0).any():  # a node not in the list: the checks name it as written
        end_names = _texts(
            b, np.ascontiguousarray(ends[:, 0::2]).reshape(-1), np.ascontiguousarray(ends[:, 1::2]).reshape(-1)
        )
        if end_names is None:
            return None
    scanned = _scanned(b, header, node_cols, edge_cols["ids"][:m], rows, edge_cols, points.cut(k), m)
    return scanned if scanned is None or end_names is None else replace(scanned, end_names=end_names)


def _geojson(raw: mmap.mmap, b: np.ndarray, source: str) -> Scanned | None:
    at = raw.find(_FEATURES_AT)
    if at < 0:
        return None
    head = _parse_head(raw[:at] + b"\n}", "geojson", source)
    if head is None or "features" in head:
        return None

    notes: list[Any] = []
    try:
        header = geojson_to_dict(head | {"features": []}, source, notes)
    except MapValidationError:
        return None
    pow10, gj = scan.lex.POW10, scan.geojson
    nodes = _Room(_rows_guess(raw, 1500), s=((), np.int64), e=((), np.int64), xy=((2,), float), at=((2,), np.int64))
    n, p, last, status = _run(
        nodes, lambda r: gj.nodes(b, at + len(_FEATURES_AT), 0, r["s"], r["e"], r["xy"], r["at"], pow10, _GEOJSON), FULL
    )
    if status != DONE or n == 0 or notes:
        return None
    guess = _rows_guess(raw, 700)
    edges = _Room(
        guess,
        names=((2,), np.int64),
        rows=((2,), np.int64),
        w=((2,), float),
        w_at=((2,), np.int64),
        one_way=((), bool),
        offsets=((), np.int64),
    )
    points = _Room(2 * guess, xy=((2,), float), at=((2,), np.int64))
    m, k, fid, pending, status = 0, 0, n, False, DONE if last else FULL
    while status == FULL:
        e, q = edges, points
        m, k, p, fid, pending, status = gj.edges(
            b,
            p,
            n,
            m,
            k,
            fid,
            pending,
            e["names"],
            e["rows"],
            e["w"],
            e["w_at"],
            e["one_way"],
            e["offsets"],
            q["xy"],
            q["at"],
            pow10,
            _GEOJSON,
        )
        if status == FULL:
            (edges if m + 1 >= len(e["names"]) else points).grow()
    if status != DONE or p != len(raw):
        return None
    node_cols, edge_cols = nodes.cut(n), edges.cut(m + 1)
    return _scanned(
        b,
        {k2: v for k2, v in header.items() if k2 not in ("nodes", "edges")},
        node_cols,
        edge_cols["names"][:m],
        edge_cols["rows"][:m],
        edge_cols,
        points.cut(k),
        m,
    )


def _scanned(
    b: np.ndarray,
    header: dict[str, Any],
    nodes: dict[str, np.ndarray],
    id_spans: np.ndarray,
    rows: np.ndarray,
    edges: dict[str, np.ndarray],
    points: dict[str, np.ndarray],
    m: int,
) -> Scanned | None:
    names = _texts(b, nodes["s"], nodes["e"])
    ids = _texts(b, np.ascontiguousarray(id_spans[:, 0]), np.ascontiguousarray(id_spans[:, 1]))
    xy, w, pts = (
        _exact(b, nodes["xy"], nodes["at"]),
        _exact(b, edges["w"][:m], edges["w_at"][:m]),
        _exact(b, points["xy"], points["at"]),
    )
    if names is None or ids is None or xy is None or w is None or pts is None:
        return None
    return Scanned(header, names, xy, ids, rows, w, edges["one_way"][:m], edges["offsets"][: m + 1], pts)


def read_columns(path: str | Path, source: str) -> Scanned | None:
    """The map file at ``path`` (``.toml`` or ``.geojson``/``.json``) in columns, or ``None`` if it is not in
    the layout topotrack writes (or cannot be read: the full path says why).

    The file is mapped into memory, not copied (a 1.5 GB GeoJSON file: 0.06 s instead of 0.7 s, and
    one copy in memory instead of two); the map's columns are copies, and the mapping is closed."""
    kind = {".toml": "toml", ".geojson": "geojson", ".json": "geojson"}.get(Path(path).suffix.lower())
    try:
        with open(path, "rb") as f:
            if kind is None or os.fstat(f.fileno()).st_size == 0:
                return None
            if hasattr(mmap, "MAP_POPULATE"):  # read ahead at once, not a page fault at a time
                mm = mmap.mmap(f.fileno(), 0, flags=mmap.MAP_PRIVATE | mmap.MAP_POPULATE, prot=mmap.PROT_READ)
            else:
                mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    except (OSError, ValueError):
        return None
    try:
        b = np.frombuffer(mm, dtype=np.uint8)
        scanned = _toml(mm, b, source) if kind == "toml" else _geojson(mm, b, source)
        del b
        return scanned
    finally:
        try:
            mm.close()
        except BufferError:  # a view still open (on an error path): the mapping closes when it is collected
            pass
