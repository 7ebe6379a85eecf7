"""Value-level map checks: numbers, points, the track's shape, and the collector of problems.

The limits a map's values must keep are declared here, each with its reason; :mod:`.validate`
uses these checks on every table of a map.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import printable, shown
from ..kinematics import wrap_angle

__all__ = [
    "Problem",
    "Collector",
    "Keys",
    "is_number",
    "is_table",
    "finite",
    "number",
    "points",
    "check_track_shape",
    "extra_table",
    "fmt_point",
    "END_TOLERANCE_M",
    "MAX_TURN_AT_CONTROL_POINT_DEG",
    "MAX_DIFFICULTY",
    "MAX_COORDINATE_M",
    "MAX_WEIGHT",
    "MIN_STEP_M",
    "PLAIN_NODE_KEYS",
    "PLAIN_EDGE_KEYS",
    "PLAIN_NUMBER_TYPES",
]

#: A track's first/last control point may lie this far from its node [m] (printed-table rounding).
END_TOLERANCE_M = 1e-3
#: A smooth track turns less than this between consecutive control-point chords [deg];
#: more means points out of order, a mistyped point, or a corner that needs a node.
MAX_TURN_AT_CONTROL_POINT_DEG = 60.0
#: Largest difficulty φ of eq. 3.2 (thesis: φ ∈ [0, 0.5]); above it is a warning.
MAX_DIFFICULTY = 0.5
#: Coordinates lie within ± this [m]: a map is a building or a site (1000 km leaves room for any),
#: and the planners' and the simulator's arithmetic stays well inside float range.
MAX_COORDINATE_M = 1e6
#: Weights are at most this: a route's sum of a million weights stays finite and exact to 1e-9.
MAX_WEIGHT = 1e9
#: Consecutive control points (and an edge's two nodes, when it has no points) are at least this
#: far apart [m]; closer is a repeated point.
MIN_STEP_M = 1e-6
#: What a plain item is, for the checks of runs at once (:mod:`.bulk`): exactly these keys (an edge
#: may add ``points``: two [x, y]), numbers of exactly these types (bool and other int subclasses take
#: the full checks).
PLAIN_NODE_KEYS = ("name", "x", "y")
PLAIN_EDGE_KEYS = ("id", "start", "end", "forward_weight", "backward_weight")
PLAIN_NUMBER_TYPES = frozenset((float, int))


class Keys(tuple):
    """The keys a table may have, in order, and as a set (``.set``) for a quick check."""

    set: frozenset[str]

    def __new__(cls, *keys: str) -> Keys:
        self = super().__new__(cls, keys)
        self.set = frozenset(keys)
        return self


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a map: ``severity`` is ``"error"`` or ``"warning"``."""

    severity: str
    source: str
    item: str
    message: str

    def __str__(self) -> str:
        # names come from the file: escaped (a newline in one would forge a line) and cut short
        return (
            f"{self.severity}: {printable(self.source, 240)}: {printable(self.item, 100)}: "
            f"{printable(self.message, 4000)}"
        )


def is_number(v: Any) -> bool:
    t = type(v)
    return t is float or t is int or (isinstance(v, (int, float)) and not isinstance(v, bool))


def is_table(v: Any) -> bool:
    return type(v) is dict or isinstance(v, Mapping)


def finite(v: Any) -> bool:
    """A number that is a finite float (an integer beyond float range is not)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def extra_table(c: Collector, item: str, table: Mapping[str, Any]) -> dict[str, Any]:
    """A table's free-form ``extra`` table (``{}`` if absent; an error if it is not a table)."""
    extra = table.get("extra", {})
    if not is_table(extra):
        c.error(item, f"extra must be a table [got {shown(extra)}]")
        return {}
    return dict(extra)


def fmt_point(p: tuple[float, float]) -> str:
    return f"({p[0]:g}, {p[1]:g})"


class Collector:
    def __init__(self, source: str):
        self.source = source
        self.problems: list[Problem] = []

    def error(self, item: str, message: str) -> None:
        self.problems.append(Problem("error", self.source, item, message))

    def warning(self, item: str, message: str) -> None:
        self.problems.append(Problem("warning", self.source, item, message))

    def unknown_keys(self, item: str, table: Mapping[str, Any], known: Keys) -> None:
        if known.set.issuperset(table):
            return
        for key in table:
            if key not in known:
                close = difflib.get_close_matches(str(key), known, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else f" (known: {', '.join(known)})"
                self.error(item, f"unknown key {key!r}{hint}")


def number(
    c: Collector,
    item: str,
    table: Mapping[str, Any],
    key: str,
    *,
    nonneg: bool = False,
    limit: float = MAX_COORDINATE_M,
    unit: str = " m",
) -> float | None:
    v = table.get(key)
    if (type(v) is float or type(v) is int) and finite(v) and not (nonneg and v < 0) and -limit <= v <= limit:
        return float(v)  # the common case, decided at once
    if v is None:
        c.error(item, f"missing {key!r}")
        return None
    if not is_number(v):
        c.error(item, f"{key} must be a number [got {shown(v)}]")
        return None
    if not finite(v):
        c.error(
            item,
            f"{key} must be finite [got {shown(v)}]"
            if isinstance(v, float)
            else f"{key} must be within float range, about ±1.8e308 [got {shown(v)}]",
        )
        return None
    if nonneg and v < 0:
        c.error(item, f"{key} must not be negative [got {shown(v)}]")
        return None
    if abs(v) > limit:
        c.error(item, f"{key} must be within ±{limit:g}{unit} [got {shown(v)}]")
        return None
    return float(v)


def points(c: Collector, item: str, raw: Any) -> list[tuple[float, float]] | None:
    if not isinstance(raw, list):
        c.error(item, f"points must be a list of [x, y] pairs [got {type(raw).__name__}]")
        return None
    pts: list[tuple[float, float]] = []
    ok = True
    for k, p in enumerate(raw, start=1):
        if not (isinstance(p, (list, tuple)) and len(p) == 2 and all(is_number(v) for v in p)):
            c.error(f"{item} point {k}", f"must be an [x, y] pair of numbers [got {shown(p)}]")
            ok = False
        elif not all(finite(v) for v in p):
            c.error(f"{item} point {k}", f"coordinates must be finite and within float range [got {shown(p)}]")
            ok = False
        elif not all(abs(v) <= MAX_COORDINATE_M for v in p):
            c.error(f"{item} point {k}", f"coordinates must be within ±{MAX_COORDINATE_M:g} m [got {shown(p)}]")
            ok = False
        else:
            pts.append((float(p[0]), float(p[1])))
    if not ok:
        return None
    if len(pts) < 2:
        c.error(item, f"a track needs at least two control points [got {len(pts)}]")
        return None
    return pts


def check_track_shape(c: Collector, item: str, pts: list[tuple[float, float]]) -> None:
    if len(pts) == 2 and math.dist(pts[0], pts[1]) >= MIN_STEP_M:
        return  # one chord: nothing can turn
    headings: list[float | None] = []
    for k in range(len(pts) - 1):
        dx, dy = pts[k + 1][0] - pts[k][0], pts[k + 1][1] - pts[k][1]
        if math.hypot(dx, dy) < MIN_STEP_M:
            c.error(
                f"{item} point {k + 2}",
                f"repeats point {k + 1} {fmt_point(pts[k])} (a step shorter than {MIN_STEP_M * 1e6:g} µm)",
            )
            headings.append(None)
        else:
            headings.append(math.atan2(dy, dx))
    for k in range(1, len(headings)):
        h0, h1 = headings[k - 1], headings[k]
        if h0 is None or h1 is None:
            continue
        turn = math.degrees(wrap_angle(h1 - h0))
        if abs(turn) > MAX_TURN_AT_CONTROL_POINT_DEG:
            what = (
                "the track goes back on itself: points out of order or mistyped"
                if abs(turn) > 90
                else "a kink: a mistyped point, or a corner that should be a node"
            )
            c.error(
                f"{item} point {k + 1}",
                f"the track turns {turn:+.1f}° at {fmt_point(pts[k])} (more than "
                f"{MAX_TURN_AT_CONTROL_POINT_DEG:g}° between control points): {what}",
            )
