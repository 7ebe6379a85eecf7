"""What a campaign's missions and fleets share: the map a table names, read and checked, and its short name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import TopotrackError
from ..maps.io import load_map

__all__ = ["case_map", "map_label"]


def case_map(t: dict[str, Any], where: str, base: Path | None, problems: list[str]) -> tuple[str, Any] | None:
    """The map of table ``t`` (``where`` names it in messages): its reference (a file beside the campaign
    file, or the name as given) and the loaded map; ``None`` with the problem added when it does not load."""

    name = t.get("map")
    if not isinstance(name, str) or not name:
        problems.append(f"{where}.map: expected a built-in map name or a map file [got {name!r}]")
        return None
    ref = str(base / name) if base is not None and (base / name).is_file() else name
    try:
        return ref, load_map(ref)
    except TopotrackError as err:
        problems.append(f"{where}.map: {err}")
        return None


def map_label(ref: str) -> str:
    """A map reference as a table's labels show it: a file by its stem, a built-in by its name."""
    return Path(ref).stem if ref.endswith((".toml", ".yaml", ".yml", ".json", ".geojson")) else ref
