"""The exceptions topotrack raises at its boundaries.

Every error subclasses a built-in, so callers can catch either ours or the
built-in one: ``MapError`` is a ``ValueError``, ``NoRouteError`` a
``LookupError``.
"""

from __future__ import annotations

import reprlib
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = [
    "shown",
    "TopotrackError",
    "MapError",
    "MapFileError",
    "MapValidationError",
    "ProfileError",
    "UnknownNodeError",
    "UnknownEdgeError",
    "NoRouteError",
    "RouteMemoryError",
    "WaypointError",
    "FirmwareError",
    "MapWarning",
]


class TopotrackError(Exception):
    """Base class of every topotrack error."""


class MapError(TopotrackError, ValueError):
    """A topological map is inconsistent or cannot be used as asked."""


class MapFileError(MapError):
    """A map file cannot be read or parsed (names the file, and the line where known)."""


class MapValidationError(MapError):
    """A map file was read but breaks one or more rules.

    ``problems`` holds every problem found (errors and warnings), not only the first.
    """

    def __init__(self, source: str, problems: Sequence[object]):
        self.source = source
        self.problems = tuple(problems)
        errors = [p for p in self.problems if getattr(p, "severity", "error") == "error"]
        lines = "\n".join(f"  {p}" for p in errors)
        super().__init__(f"{source}: {len(errors)} error(s) in map:\n{lines}")


class ProfileError(TopotrackError, ValueError):
    """A robot profile file is missing, unreadable or has a bad value."""


def _suggest(name: str, known: Iterable[str]) -> str:
    import difflib

    by_lower: dict[str, str] = {}
    for k in known:
        by_lower.setdefault(k.lower(), k)
    matches = difflib.get_close_matches(name.lower(), list(by_lower), n=3, cutoff=0.5)
    if name.lower() in by_lower and name.lower() in matches:  # a case slip first
        matches.remove(name.lower())
        matches.insert(0, name.lower())
    close = [by_lower[c] for c in matches]
    return f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""


class UnknownNodeError(TopotrackError, LookupError):
    """A node name that the map does not have; the message suggests close names."""

    def __init__(self, map_name: str, node: str, known: Iterable[str]):
        self.node = node
        super().__init__(f"map {map_name!r} has no node {node!r}{_suggest(node, known)}")

    def __str__(self) -> str:  # LookupError would quote the whole message
        return str(self.args[0])


class UnknownEdgeError(TopotrackError, LookupError):
    """An edge id that the map does not have; the message suggests close ids."""

    def __init__(self, map_name: str, edge: str, known: Iterable[str]):
        self.edge = edge
        super().__init__(f"map {map_name!r} has no edge {edge!r}{_suggest(edge, known)}")

    def __str__(self) -> str:
        return str(self.args[0])


class NoRouteError(TopotrackError, LookupError):
    """No route joins ``start`` to ``goal`` (with ``blocked`` edges removed)."""

    def __init__(self, map_name: str, start: str, goal: str, blocked: Iterable[str] = ()):
        self.map_name = map_name
        self.start = start
        self.goal = goal
        self.blocked = tuple(sorted(blocked))
        why = f" with edges {', '.join(self.blocked)} blocked" if self.blocked else ""
        super().__init__(f"map {map_name!r}: no route from {start!r} to {goal!r}{why}")

    def __str__(self) -> str:
        return str(self.args[0])


class RouteMemoryError(TopotrackError, OSError):
    """The route memory file is corrupt, foreign or cannot be opened."""


class WaypointError(TopotrackError, ValueError):
    """Waypoints cannot be made as asked (for example an edge shorter than the aid-point distance)."""


class FirmwareError(TopotrackError, RuntimeError):
    """Firmware cannot be generated for a mission, or cannot be built or run (names the tool or the limit)."""


class MapWarning(UserWarning):
    """A map is usable but something in it is probably not what the author meant."""


_SHOWN = reprlib.Repr()
_SHOWN.maxstring, _SHOWN.maxother, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxlevel = 80, 80, 6, 6, 3
_SHOWN.maxlong = 40


def shown(v: Any) -> str:
    """A value as an error message quotes it: its repr, cut short (a file can hold huge or deeply
    nested values, e.g. a YAML alias bomb, whose full repr would not fit in memory).

    >>> shown(10**100)
    '1000000000000000...0000000000000000'
    """
    return _SHOWN.repr(v)
