"""A map's items as the checks record them: column builders for nodes and edges.

The checks of :mod:`.validate` write every accepted node and edge here, one at a time (the per-item
checks) or a run of thousands at once (:mod:`.bulk`); :func:`topotrack.maps.io.map_from_dict` hands
the columns to the map's :class:`~topotrack.maps.model.NodeTable` and
:class:`~topotrack.maps.model.EdgeTable` without making an object per item.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .model import EdgeTable, NodeTable

__all__ = ["NodeColumns", "EdgeColumns"]


class _Columns:
    """Lists of a known largest length, written an item or a whole run at a time into place. Growing
    million-item lists run by run (each growth a copy) or joining them at the end (touching every item
    again, long after it left the cache) cost more than the checks themselves."""

    def __init__(self, width: int, capacity: int) -> None:
        self.cols = tuple([None] * capacity for _ in range(width))
        self.length = 0

    def put(self, values: tuple[Any, ...]) -> None:
        k = self.length
        for col, v in zip(self.cols, values):
            col[k] = v
        self.length = k + 1

    def put_run(self, columns: tuple[list[Any], ...]) -> None:
        k, n = self.length, len(columns[0])
        for col, part in zip(self.cols, columns):
            col[k : k + n] = part
        self.length = k + n

    def done(self) -> tuple[list[Any], ...]:
        """The columns, cut to the items written (fewer than the capacity when some were refused)."""
        for col in self.cols:
            del col[self.length :]
        return self.cols


class NodeColumns:
    """The nodes recorded so far: ``rows`` (name → row, in file order), per row the name, ``x``, ``y``
    [m] (``None`` where a coordinate is wrong), and the non-empty ``extra`` tables by row."""

    def __init__(self, capacity: int) -> None:
        self.rows: dict[str, int] = {}
        self.extra: dict[int, dict[str, Any]] = {}
        self._cols = _Columns(3, capacity)
        self.names, self.x, self.y = self._cols.cols

    def add(self, name: str, x: float | None, y: float | None, extra: dict[str, Any]) -> None:
        row = self._cols.length
        self.rows[name] = row
        self._cols.put((name, x, y))
        if extra:
            self.extra[row] = extra

    def extend(self, names: list[str], x: list[float], y: list[float]) -> None:
        """A run of nodes without extra tables (their names new and distinct, which the caller checks
        once for all runs: a repeated name leaves ``len(rows)`` short of the nodes recorded)."""
        base = self._cols.length
        self.rows.update(zip(names, range(base, base + len(names))))
        self._cols.put_run((names, x, y))

    def __len__(self) -> int:
        return self._cols.length

    def done(self) -> NodeColumns:
        """Every node recorded: the columns cut to their length."""
        self._cols.done()
        return self

    def position(self, name: str) -> tuple[float, float] | None:
        """The node's (x, y) [m]; ``None`` if there is no such node or a coordinate of it is wrong."""
        row = self.rows.get(name)
        if row is None:
            return None
        x, y = self.x[row], self.y[row]
        return None if x is None or y is None else (x, y)

    def coordinates(self) -> np.ndarray:
        """(x, y) by row as an (n, 2) float array [m] (NaN where a coordinate is wrong)."""
        return np.column_stack((np.array(self.x, dtype=float), np.array(self.y, dtype=float)))

    def table(self) -> NodeTable:
        return NodeTable(self.names, self.x, self.y, self.extra)  # type: ignore[arg-type]

    def as_dicts(self) -> list[dict[str, Any]]:
        return [
            {"name": n, "x": x, "y": y, "extra": self.extra.get(k, {})}
            for k, (n, x, y) in enumerate(zip(self.names, self.x, self.y))
        ]


class EdgeColumns:
    """The edges recorded so far: id, start, end, forward and backward weight, the start and end nodes'
    rows (-1: no such node), and their control points gathered into (P, 2) blocks [m]."""

    def __init__(self, capacity: int) -> None:
        self.extra: dict[int, dict[str, Any]] = {}
        self._cols = _Columns(5, capacity)
        self.ids, self.starts, self.ends, self.forward, self.backward = self._cols.cols
        self._rows = np.full((2, capacity), -1, dtype=np.int64)  # start and end node rows
        self._counts = np.zeros(capacity, dtype=np.int64)  # points per edge
        self._blocks: list[np.ndarray] = []
        self._pending: list[tuple[float, float]] = []  # points of single edges, not yet in a block

    def __len__(self) -> int:
        return self._cols.length

    def add(
        self,
        eid: str,
        start: Any,
        end: Any,
        forward: float | None,
        backward: float | None,
        points: list[tuple[float, float]] | None,
        extra: dict[str, Any],
        nodes: NodeColumns,
    ) -> None:
        row = self._cols.length
        pts = points or []
        if isinstance(start, str):
            self._rows[0, row] = nodes.rows.get(start, -1)
        if isinstance(end, str):
            self._rows[1, row] = nodes.rows.get(end, -1)
        self._counts[row] = len(pts)
        self._cols.put((eid, start, end, forward, backward))
        self._pending.extend(pts)
        if extra:
            self.extra[row] = extra

    def extend(
        self,
        ids: list[str],
        starts: list[str],
        ends: list[str],
        forward: list[float],
        backward: list[float],
        xy: np.ndarray,
        rows: np.ndarray,
    ) -> None:
        """A run of two-point edges without extra tables; ``xy`` holds their points, two rows each, and
        ``rows`` (2, n) their start and end nodes' rows."""
        self._flush()
        k, n = self._cols.length, len(ids)
        self._rows[:, k : k + n] = rows
        self._counts[k : k + n] = 2
        self._cols.put_run((ids, starts, ends, forward, backward))
        self._blocks.append(xy)

    def done(self) -> EdgeColumns:
        """Every edge recorded: the columns cut to their length."""
        self._cols.done()
        n = len(self)
        self._rows, self._counts = self._rows[:, :n], self._counts[:n]
        return self

    def _flush(self) -> None:
        if self._pending:
            self._blocks.append(np.array(self._pending, dtype=float).reshape(-1, 2))
            self._pending = []

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Every control point, (P, 2) [m], and each edge's first row (``offsets``, E + 1 long)."""
        self._flush()
        xy = np.concatenate(self._blocks) if self._blocks else np.zeros((0, 2))
        if len(self._blocks) > 1:
            self._blocks = [xy]
        offsets = np.zeros(len(self) + 1, dtype=np.int64)
        np.cumsum(self._counts[: len(self)], out=offsets[1:])
        return xy, offsets

    def node_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Each edge's start and end node row (int64 arrays; -1 where the node is unknown)."""
        n = len(self)
        return self._rows[0, :n], self._rows[1, :n]

    def table(self) -> EdgeTable:
        xy, offsets = self.points()
        return EdgeTable(self.ids, self.starts, self.ends, self.forward, self.backward, xy, offsets, self.extra)

    def as_dicts(self) -> list[dict[str, Any]]:
        xy, offsets = self.points()
        flat = list(map(tuple, xy.tolist()))
        o = offsets.tolist()
        return [
            {
                "id": self.ids[k],
                "start": self.starts[k],
                "end": self.ends[k],
                "forward_weight": self.forward[k],
                "backward_weight": self.backward[k],
                "points": flat[o[k] : o[k + 1]],
                "extra": self.extra.get(k, {}),
            }
            for k in range(len(self))
        ]
