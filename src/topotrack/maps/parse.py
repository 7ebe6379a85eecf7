"""Reading a map file's text — TOML, YAML or JSON — with the guards every reader needs: a key written
twice is refused in all three (JSON readers keep the last silently), nesting too deep to read and a
YAML "alias bomb" are one clear error, and the fast compiled parsers are used where installed
(libyaml for YAML, rtoml for TOML) without changing a message.
"""

from __future__ import annotations

import json
import re
import tomllib
from typing import Any

import yaml

from ..errors import MapFileError

# Imported inside the functions that use them: the optional extra topotrack[fast] (rtoml) only where used.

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
        if isinstance(key, (list, dict)):  # a "? [1]" key: not a key any map table could have
            raise yaml.constructor.ConstructorError(
                "while reading a table", node.start_mark, f"found a {type(key).__name__} as a key", key_node.start_mark
            )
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


class _NotPlain(Exception):
    """The document has something :func:`_yaml_plain` leaves to PyYAML's own loader."""


_NO_KEY = object()  # an open map's state between a value and its next key


#: plain scalars PyYAML's safe loader reads as exactly ``float(text)`` or ``int(text)`` (a subset of its
#: float and int patterns; the float one comes first in its resolver list, before int and timestamp)
_PLAIN_FLOAT = re.compile(r"-?[0-9]+\.[0-9]*(?:[eE][-+][0-9]+)?\Z")
_PLAIN_INT = re.compile(r"-?(?:0|[1-9][0-9]*)\Z")
_TAG = "tag:yaml.org,2002:"
_SCALAR_TAGS = frozenset(_TAG + k for k in ("bool", "int", "float", "null", "timestamp"))
_SAFE = yaml.constructor.SafeConstructor()


def _plain_scalar(text: str) -> Any:
    """A plain (unquoted, untagged) scalar as PyYAML's safe loader reads it: its implicit resolvers for the
    first character, in their order, then its constructor for the tag they give."""
    resolvers = _UniqueKeyLoader.yaml_implicit_resolvers.get(text[0] if text else "")
    if not resolvers:  # no pattern starts with this character: text
        return text
    if _PLAIN_FLOAT.match(text):
        return float(text)
    if _PLAIN_INT.match(text):
        return int(text)
    for tag, pattern in resolvers:
        if pattern.match(text):
            if tag not in _SCALAR_TAGS:  # a merge key "<<" or "=": the loader's business
                raise _NotPlain
            return _SAFE.yaml_constructors[tag](_SAFE, yaml.ScalarNode(tag, text))
    return text


def _yaml_plain(text: str) -> Any:
    """A YAML document of untagged maps, lists and scalars, built from libyaml's events (~5× faster than
    composing nodes and constructing them); ``_NotPlain`` for anything else — a tag, an anchor or alias,
    a repeated or complex key, more than one document — which PyYAML's loader then reads (and explains).
    What it returns is what that loader returns."""
    ev = yaml.events
    parser = yaml._yaml.CParser(text)
    get = parser.get_event
    get()  # StreamStartEvent
    if type(get()) is not ev.DocumentStartEvent:
        raise _NotPlain  # an empty stream, or not a document
    root: Any = None
    stack: list[Any] = []  # the open maps and lists
    keys: list[Any] = []  # per open map, its key waiting for a value (_NO_KEY: none; lists too)
    known_keys: dict[str, Any] = {}  # plain keys read so far (a map file repeats a few thousand times over)
    while True:
        e = get()
        kind = type(e)
        if kind is ev.ScalarEvent:
            if e.tag is not None or e.anchor is not None:
                raise _NotPlain
            value = e.value
            if e.implicit[0]:
                if stack and keys[-1] is _NO_KEY and type(stack[-1]) is dict:  # a key
                    if value not in known_keys:
                        known_keys[value] = _plain_scalar(value)
                    value = known_keys[value]
                else:
                    value = _plain_scalar(value)
        elif kind is ev.MappingStartEvent or kind is ev.SequenceStartEvent:
            if e.tag is not None or e.anchor is not None or (stack and type(stack[-1]) is dict and keys[-1] is _NO_KEY):
                # tagged, anchored, or a map or list as a key
                raise _NotPlain
            value = {} if kind is ev.MappingStartEvent else []
        elif kind is ev.MappingEndEvent or kind is ev.SequenceEndEvent:
            stack.pop()
            keys.pop()
            if stack:
                continue
            break
        else:  # an alias (or anything unforeseen)
            raise _NotPlain
        if not stack:
            root = value
        elif type(stack[-1]) is list:
            stack[-1].append(value)
        elif keys[-1] is _NO_KEY:
            keys[-1] = value  # a scalar: maps and lists as keys were refused above
        else:
            table, key = stack[-1], keys[-1]
            if key in table:  # a repeated key: the loader says where
                raise _NotPlain
            table[key] = value
            keys[-1] = _NO_KEY
        if kind is not ev.ScalarEvent:
            stack.append(value)
            keys.append(_NO_KEY)
        elif not stack:
            break
    if type(get()) is not ev.DocumentEndEvent or type(get()) is not ev.StreamEndEvent:
        raise _NotPlain
    return root


def _yaml(text: str, source: str) -> Any:
    """YAML by the safe loader's rules: the event builder where libyaml is installed and the text has no
    alias (no ``*``), else the loader that counts aliases; a repeated key is an error in both, and so is a
    value its tag cannot take (``!!int 0_8``, ``!!float`` of nothing, the date 2001-13-45)."""
    fast = _FastLoader is not None and "*" not in text
    try:
        if fast:
            try:
                return _yaml_plain(text)
            except _NotPlain:
                pass
        loader = (_FastLoader if fast else _UniqueKeyLoader)(text)  # safe loader subclasses
        try:
            data = loader.get_single_data()
        finally:
            loader.dispose()
    except (ValueError, IndexError, ArithmeticError) as err:  # PyYAML's scalar constructors let these through
        if "integer string conversion" in str(err):
            raise
        raise MapFileError(
            f"{source}: not valid YAML: a value does not read as its tag says: {err or 'empty'}"
        ) from None
    if not fast and loader.aliases:
        _check_shape(data, text, source)
    return data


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
            raise MapFileError(
                f"{source}: holds far more items than its text spells out (YAML aliases "
                "repeating a value?); write the values out"
            )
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
            raise MapFileError(
                f"{source}: key {key!r} appears twice in one JSON object (values {seen[key]!r:.60} "
                f"and {value!r:.60}); keep one"
            )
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
            data = _yaml(text, source)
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
    except ValueError as err:
        if "integer string conversion" not in str(err):
            raise
        # Python reads no integer of over 4 300 digits (a guard against slow conversions)
        raise MapFileError(
            f"{source}: holds an integer of over 4 300 digits; a map's numbers are coordinates and weights"
        ) from None
    return data
