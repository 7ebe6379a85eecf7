"""The exceptions topotrack raises at its boundaries.

Every error subclasses a built-in, so callers can catch either ours or the
built-in one: ``MapError`` is a ``ValueError``, ``NoRouteError`` a
``LookupError``.
"""

from __future__ import annotations

import difflib
import math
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
    "SimulationError",
    "FleetError",
    "OutputError",
    "MapWarning",
    "printable",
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

    by_lower: dict[str, str] = {}
    for k in known:
        by_lower.setdefault(k.lower(), k)
    matches = difflib.get_close_matches(name.lower(), list(by_lower), n=3, cutoff=0.5)
    if name.lower() in by_lower and name.lower() in matches:  # a case slip first
        matches.remove(name.lower())
        matches.insert(0, name.lower())
    close = [by_lower[c] for c in matches]
    return f"; did you mean {', '.join(shown(c) for c in close)}?" if close else ""


class UnknownNodeError(TopotrackError, LookupError):
    """A node name that the map does not have; the message suggests close names."""

    def __init__(self, map_name: str, node: str, known: Iterable[str]):
        self.node = node
        super().__init__(f"map {shown(map_name)} has no node {shown(node)}{_suggest(node, known)}")

    def __str__(self) -> str:  # LookupError would quote the whole message
        return str(self.args[0])


class UnknownEdgeError(TopotrackError, LookupError):
    """An edge id that the map does not have; the message suggests close ids."""

    def __init__(self, map_name: str, edge: str, known: Iterable[str]):
        self.edge = edge
        super().__init__(f"map {shown(map_name)} has no edge {shown(edge)}{_suggest(edge, known)}")

    def __str__(self) -> str:
        return str(self.args[0])


class NoRouteError(TopotrackError, LookupError):
    """No route joins ``start`` to ``goal`` (with ``blocked`` edges removed)."""

    def __init__(self, map_name: str, start: str, goal: str, blocked: Iterable[str] = ()):
        self.map_name = map_name
        self.start = start
        self.goal = goal
        self.blocked = tuple(sorted(blocked))
        why = f" with edges {', '.join(map(printable, self.blocked[:20]))} blocked" if self.blocked else ""
        super().__init__(f"map {shown(map_name)}: no route from {shown(start)} to {shown(goal)}{why}")

    def __str__(self) -> str:
        return str(self.args[0])


class RouteMemoryError(TopotrackError, OSError):
    """The route memory file is corrupt, foreign or cannot be opened."""


class WaypointError(TopotrackError, ValueError):
    """Waypoints cannot be made as asked (for example an edge shorter than the aid-point distance)."""


class SimulationError(TopotrackError, ValueError):
    """A simulation was asked with a bad argument (naming it and its value), or asked for what it
    cannot give yet (the result of a world whose robots are still running)."""


class FleetError(TopotrackError, ValueError):
    """A fleet run cannot be made as asked: a jobs file that does not read (naming the file, the row
    and the value), a home or a job node not on the map, more robots than the map has places."""


class FirmwareError(TopotrackError, RuntimeError):
    """Firmware cannot be generated for a mission, or cannot be built or run (names the tool or the limit)."""


class OutputError(TopotrackError, OSError):
    """An output cannot be written as asked: its folder holds files topotrack did not write, two
    outputs name one path, or the writing failed (the old file is then untouched)."""

    def __str__(self) -> str:  # OSError would format (errno, strerror)
        return str(self.args[0])


class MapWarning(UserWarning):
    """A map is usable but something in it is probably not what the author meant."""


_SHOWN = reprlib.Repr()
_SHOWN.maxstring, _SHOWN.maxother, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxlevel = 80, 80, 6, 6, 3
_SHOWN.maxlong = 40


def shown(v: Any) -> str:
    """A value as an error message quotes it: its repr, cut short (a file can hold huge or deeply
    nested values, e.g. a YAML alias bomb, whose full repr would not fit in memory); an integer too
    long for Python to print (over 4 300 digits) by its length.

    >>> shown(10**100)
    '1000000000000000...0000000000000000'
    >>> shown(10**5000)
    'an integer of 5001 digits'
    """
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 14_000:
        return f"an integer of {_digits(v)} digits"
    try:
        return _SHOWN.repr(v)
    except ValueError:  # an integer over the int-to-str limit, nested in a list or table
        return f"a value holding an integer too long to print ({type(v).__name__})"


def _digits(v: int) -> int:
    """The number of decimal digits of ``v`` (exact; ``str`` refuses past 4 300)."""

    n = abs(v)
    d = max(1, int(n.bit_length() * math.log10(2)))
    while 10**d <= n:
        d += 1
    while d > 1 and 10 ** (d - 1) > n:
        d -= 1
    return d


#: the longest name or value a message or a report quotes in full [characters]
PRINTABLE_MAX = 80


def printable(text: str, limit: int = PRINTABLE_MAX) -> str:
    r"""A name as a terminal, a log line or a message shows it: control characters (newlines,
    escape sequences, the C1 range, the bidirectional overrides) escaped as ``\n``, ``\x1b``,
    ``\u202e``; cut to ``limit`` characters with ``...`` in the middle. A name that comes from a
    file reaches a terminal only through here, so it can neither forge a line nor drive the terminal.

    >>> printable("A\nerror: forged")
    'A\\nerror: forged'
    >>> printable("x" * 200)[:10], len(printable("x" * 200))
    ('xxxxxxxxxx', 80)
    """
    text = str(text)
    if not text.isprintable():
        text = "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
    if len(text) > limit:
        half = (limit - 3) // 2
        text = text[:half] + "..." + text[len(text) - (limit - 3 - half) :]
    return text
