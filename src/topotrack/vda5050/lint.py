"""``topotrack vda5050 lint``: a message checked against its shape (:mod:`.messages`, what the official
schema of its release says) and the protocol (:mod:`.rules`), and an order against a map."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..maps.model import TopoMap
from .messages import VERSIONS, message_spec
from .model import check
from .rules import map_problems, protocol_problems, topic_of

__all__ = ["Finding", "lint", "release_of"]


@dataclass(frozen=True)
class Finding:
    """One thing a message breaks: ``level`` error or warning, ``rule`` schema or protocol or map, the field's
    ``path`` and the ``message``."""

    level: str
    rule: str
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.level}: {self.rule}: {self.path}: {self.message}"


def release_of(msg: Any, version: str | None) -> str:
    """The release to check against: ``version`` when given, else the message's own ``version`` where it names
    a declared release, else the newest."""
    if version:
        return version
    ver = msg.get("version") if isinstance(msg, dict) else None
    if isinstance(ver, str) and ".".join(ver.split(".")[:2]) in VERSIONS:
        return ".".join(ver.split(".")[:2])
    return VERSIONS[-1]


def lint(
    msg: Any, *, topic: str | None = None, version: str | None = None, m: TopoMap | None = None
) -> tuple[str, str, list[Finding]]:
    """``(topic, release, findings)`` of one message (``topic`` and ``version`` found from it when not given)."""
    topic = topic or topic_of(msg)
    release = release_of(msg, version)
    if topic is None:
        return (
            "unknown",
            release,
            [
                Finding(
                    "error",
                    "schema",
                    "message",
                    "not a VDA 5050 order, instantActions, state, connection, visualization or responses message",
                )
            ],
        )
    try:
        spec = message_spec(topic, release)
    except ValueError as err:  # a topic its release does not have (responses before 3.0)
        return topic, release, [Finding("error", "schema", "message", str(err))]
    out = [Finding("error", "schema", *line.split(": ", 1)) for line in check(spec, msg)]
    out += [Finding(level, "protocol", path, text) for level, path, text in protocol_problems(msg, topic, release)]
    if m is not None and topic == "order" and isinstance(msg, dict):
        out += [Finding(level, "map", path, text) for level, path, text in map_problems(msg, m)]
    return topic, release, out
