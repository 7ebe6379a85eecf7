"""Reading a map file's text — TOML, YAML or JSON — with the guards every reader needs: a key written
twice is refused in all three (JSON readers keep the last silently), nesting too deep to read and a
YAML "alias bomb" are one clear error, and the fast compiled parsers are used where installed
(libyaml for YAML, rtoml for TOML) without changing a message.
"""

from __future__ import annotations

import json
import tomllib
from typing import Any

import yaml

from ..errors import MapFileError

__all__ = ["parse_text", "MAX_DEPTH"]


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML loader that refuses duplicate keys instead of silently keeping the last one, and counts
    the aliases it meets (an alias repeats a value without repeating its text)."""

    aliases = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            self.aliases += 1
        return super().compose_node(parent, index)


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in mapping:
            raise yaml.constructor.ConstructorError(
                "while reading a table", node.start_mark, f"found duplicate key {key!r}", key_node.start_mark
            )
        mapping[key] = loader.construct_object(value_node, deep=deep)
    return mapping


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)

#: libyaml's parser where PyYAML has it (~10× faster), for documents without an alias (no ``*`` in the
#: text), which need no alias count; the same duplicate-key rule
def _fast_loader() -> Any:
    if not getattr(yaml, "__with_libyaml__", False):
        return None
    loader = type("_FastLoader", (yaml.CSafeLoader,), {})
    loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
    return loader


_FastLoader = _fast_loader()


#: how deeply a map document may nest (a map is four levels deep: map, edges, edge, points, point)
MAX_DEPTH = 32


def _check_shape(data: Any, text: str, source: str) -> None:
    """Refuse a YAML document with aliases that is nested deeper than ``MAX_DEPTH`` or holds more items
    than its text could spell out (an alias repeats a value without repeating its text: a few hundred
    bytes can hold billions of items). Walks without recursion and stops at the first excess; TOML
    and JSON spell every item out, so their size is bounded by their text already."""
    budget = 2 * len(text) + 64
    stack = [(data, 1)]
    while stack:
        v, depth = stack.pop()
        if isinstance(v, dict):
            children = list(v.values())
        elif isinstance(v, list):
            children = v
        else:
            continue
        if depth > MAX_DEPTH:
            raise MapFileError(f"{source}: nested more than {MAX_DEPTH} levels deep; a map is a few levels deep")
        budget -= len(children)
        if budget < 0:
            raise MapFileError(f"{source}: holds far more items than its text spells out (YAML aliases "
                               "repeating a value?); write the values out")
        stack.extend((c, depth + 1) for c in children)


def _unique_pairs(pairs: list[tuple[str, Any]], source: str) -> dict[str, Any]:
    """A JSON object whose keys are all different: JSON readers keep the last of a repeated key and drop
    the other silently (an edited cost or name lost), so a repeated key is an error here, as in TOML and
    YAML."""
    out = dict(pairs)
    if len(out) == len(pairs):  # the common case, at C speed
        return out
    seen: dict[str, Any] = {}
    for key, value in pairs:
        if key in seen:
            raise MapFileError(f"{source}: key {key!r} appears twice in one JSON object (values {seen[key]!r:.60} "
                               f"and {value!r:.60}); keep one")
        seen[key] = value
    return out  # pragma: no cover - a repeated key always raises above


def _fast_toml() -> Any:
    """rtoml (the ``fast`` extra) where installed: a compiled TOML parser, ~5× faster than tomllib."""
    try:
        import rtoml
    except ImportError:
        return None
    return rtoml


_RTOML = _fast_toml()


def _toml(text: str) -> Any:
    """TOML by rtoml when installed; a text it refuses is read again by the standard library, whose
    messages (and whose reading of integers beyond float range, which the map checks then name) are the
    ones the rest of topotrack quotes."""
    if _RTOML is not None:
        try:
            return _RTOML.loads(text)
        except Exception:  # rtoml's error types vary by version; tomllib decides and explains
            pass
    return tomllib.loads(text)


def parse_text(text: str, kind: str, source: str) -> Any:
    """The data of a map file's text of ``kind`` (toml, yaml, geojson); ``MapFileError`` naming ``source``."""
    try:
        if kind == "toml":
            data = _toml(text)
        elif kind == "yaml":
            fast = _FastLoader is not None and "*" not in text
            loader = (_FastLoader if fast else _UniqueKeyLoader)(text)  # safe loader subclasses
            try:
                data = loader.get_single_data()
            finally:
                loader.dispose()
            if not fast and loader.aliases:
                _check_shape(data, text, source)
        else:
            data = json.loads(text, object_pairs_hook=lambda pairs: _unique_pairs(pairs, source))
    except RecursionError:
        raise MapFileError(f"{source}: nested too deeply to read; a map is a few levels deep") from None
    except tomllib.TOMLDecodeError as err:
        raise MapFileError(f"{source}: not valid TOML: {err}") from err
    except yaml.YAMLError as err:
        if "maximum nesting depth" in str(err):  # libyaml's own depth limit
            raise MapFileError(f"{source}: nested too deeply to read; a map is a few levels deep") from None
        raise MapFileError(f"{source}: not valid YAML: {err}") from err
    except json.JSONDecodeError as err:
        raise MapFileError(f"{source}: not valid JSON: {err.msg} (line {err.lineno}, column {err.colno})") from err
    return data
