"""What the readers of other tools' graph formats share (Open-RMF, L-CAS tmap2, VDMA LIF): a collector of
the warnings (every item that needed interpreting) and errors (every item refused), node names made
unique, and directed edges paired into two-way edges.

Each reader turns its format into the human format's plain data (``map_from_dict`` checks it as it
checks any map), one node per graph vertex, and one edge per pair of opposite directed edges (a
two-way edge, each direction with its own weight) or per directed edge without a partner (one-way).
A graph edge's track is the straight line between its nodes unless the format draws it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import MapValidationError, shown
from .checks import Problem

__all__ = ["Reader", "Directed", "pair_directed", "merge_coincident", "is_finite_number"]


def is_finite_number(v: Any) -> bool:
    """A number a coordinate or weight can be: not a bool, finite as a float (an integer of 400 digits is not)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


@dataclass
class Reader:
    """The problems of one file being read: ``warn`` for an item interpreted, ``error`` for one refused."""

    source: str
    problems: list[Problem] = field(default_factory=list)

    def warn(self, item: str, message: str) -> None:
        self.problems.append(Problem("warning", self.source, item, message))

    def error(self, item: str, message: str) -> None:
        self.problems.append(Problem("error", self.source, item, message))

    @property
    def failed(self) -> bool:
        return any(p.severity == "error" for p in self.problems)

    def stop_if_failed(self) -> None:
        if self.failed:
            raise MapValidationError(self.source, self.problems)

    def table(self, v: Any, item: str, what: str) -> dict[str, Any] | None:
        """``v`` when it is a table, else an error (``None``)."""
        if isinstance(v, dict):
            return v
        self.error(item, f"{what} must be a table [got {shown(v)}]")
        return None

    def items(self, v: Any, item: str, what: str) -> list[Any]:
        """``v`` when it is a list (an absent one is empty), else an error (empty)."""
        if v is None:
            return []
        if isinstance(v, list):
            return v
        self.error(item, f"{what} must be a list [got {shown(v)}]")
        return []

    def unique(self, names: Sequence[str], what: str) -> list[str]:
        """The names with repeats renamed ``<name>_2``, ``_3``, … (one warning each)."""
        taken = set(names)
        seen: set[str] = set()
        out = []
        for k, name in enumerate(names):
            if name in seen:
                n = 2
                while f"{name}_{n}" in taken:
                    n += 1
                new = f"{name}_{n}"
                taken.add(new)
                self.warn(f"{what} #{k}", f"name {name!r} used again: named {new!r}")
                name = new
            seen.add(name)
            out.append(name)
        return out


@dataclass
class Directed:
    """One directed graph edge: its id, its nodes (names), its weight (``None``: the track's length),
    its drawn track (``None``: straight) and what the format says about it (kept in ``extra``)."""

    id: str
    a: str
    b: str
    weight: float | None = None
    points: list[list[float]] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    two_way: bool = False  # the format says it runs both ways (one record for two directions)
    back: bool = False  # topotrack wrote it as the way back of a two-way edge: never the edge's first way


def _length(points: list[list[float]] | None, pa: tuple[float, float], pb: tuple[float, float]) -> float:
    pts = points or [list(pa), list(pb)]
    return sum(math.dist(p, q) for p, q in zip(pts, pts[1:]))


def pair_directed(
    directed: Sequence[Directed],
    position: dict[str, tuple[float, float]],
    r: Reader,
    what: str = "edge",
    pair: bool = True,
    back_name=None,
) -> list[dict[str, Any]]:
    """Human-format edges: a directed edge a→b and the first unpaired b→a over the same track (reversed)
    become one two-way edge named by the first; the rest stay one-way. Self-loops are dropped (a robot
    cannot follow a line back onto itself) and a repeat of a direction already read is dropped, each
    with a warning. ``pair=False``: every edge stays as the format says (two-way or one-way). ``back_name(edge)``:
    the name the format's writer gives a two-way edge's way back, not kept (nor the edge's own name)."""
    out: list[dict[str, Any]] = []
    open_ways: dict[tuple[str, str], list[int]] = {}
    seen: dict[tuple[str, str, str], str] = {}
    firsts: list[bool] = []  # per edge of ``out``: was its first way written as a way back?
    for d in directed:
        item = f"{what} {d.id}"
        if d.a == d.b:
            r.warn(item, f"joins {d.a!r} to itself: dropped")
            continue
        key = (d.a, d.b, repr(d.points))
        if key in seen and not d.two_way:
            r.warn(
                item,
                f"runs {d.a!r} → {d.b!r} over the same track as {what} {seen[key]}: dropped (one track per "
                "way; what it says about vehicles is not kept)",
            )
            continue
        seen[key] = d.id
        mine = d.points or [list(position[d.a]), list(position[d.b])]
        w = _length(mine, position[d.a], position[d.b]) if d.weight is None else d.weight
        partner = (
            None
            if d.two_way or not pair
            else next((k for k in open_ways.get((d.b, d.a), []) if out[k]["points"] == list(reversed(mine))), None)
        )
        if partner is not None:
            e = out[partner]
            open_ways[(d.b, d.a)].remove(partner)
            del e["one_way"]
            if firsts[partner]:  # the way read first was written as the way back: this one leads
                first = Directed(e["id"], e["start"], e["end"], e["forward_weight"], e["points"], e["extra"])
                e.update(id=d.id, start=d.a, end=d.b, forward_weight=w, points=mine, extra=dict(d.extra))
                d, w = first, first.weight
            e["backward_weight"] = w
            plain = (e["id"], back_name(e)) if back_name else (e["id"],)
            back = d.extra if d.id in plain else {"id": d.id, **d.extra}
            if e["extra"] or back:
                e["extra"] = {"forward": e["extra"], "backward": back}
            continue
        e = {"id": d.id, "start": d.a, "end": d.b, "forward_weight": w, "points": mine, "extra": dict(d.extra)}
        firsts.append(d.back)
        if d.two_way:
            e["backward_weight"] = w
        else:
            e["one_way"] = True
            open_ways.setdefault((d.a, d.b), []).append(len(out))
        out.append(e)
    for e in out:
        if not e["extra"]:
            del e["extra"]
    return out


def merge_coincident(
    directed: list[Directed], nodes: list[dict[str, Any]], r: Reader, what: str = "edge"
) -> tuple[list[Directed], list[dict[str, Any]]]:
    """Nodes an edge joins at one point (a turn on the spot, as a LIF rotation station draws it) merged into the
    first of them, the edge dropped — a track has a length — with a warning each; the merged names are kept
    in the node's ``extra.merged``."""
    pos = {n["name"]: (n["x"], n["y"]) for n in nodes}
    into: dict[str, str] = {}

    def root(name: str) -> str:
        while name in into:
            name = into[name]
        return name

    kept = []
    for d in directed:
        a, b = root(d.a), root(d.b)
        if a != b and d.points is None and math.dist(pos[a], pos[b]) <= 1e-6:
            into[b] = a
            r.warn(
                f"{what} {d.id}",
                f"joins {d.a!r} and {d.b!r} at one point (a turn on the spot): {b!r} merged "
                f"into {a!r}, the edge dropped",
            )
            continue
        kept.append(d)
    if not into:
        return directed, nodes
    out_nodes = []
    for n in nodes:
        if n["name"] in into:
            continue
        merged = sorted(k for k in into if root(k) == n["name"])
        out_nodes.append(n | {"extra": {**n.get("extra", {}), "merged": merged}} if merged else n)
    return [Directed(d.id, root(d.a), root(d.b), d.weight, d.points, d.extra, d.two_way) for d in kept], out_nodes
