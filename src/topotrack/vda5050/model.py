"""The shape of a VDA 5050 message, declared: a field is a type (``string``, ``integer``, ``number``,
``boolean``, ``array`` of one item shape, ``object`` with required and optional fields, or one of several
types), with the bounds and enumerations the specification gives. :func:`check` lists what a value breaks,
with JSON Schema's meaning of each word (an integer is any number without a fraction, a bool is no
number, fields not declared are allowed), so that a message passes exactly when the official schemas
pass it — the test suite holds the two to that on generated and hand-made messages. What no schema can
say (sequence numbering, edges joining their nodes, base before horizon) is :mod:`.rules`.

>>> order_id = obj(["orderId"], orderId=s(), orderUpdateId=i(minimum=0))
>>> check(order_id, {"orderId": "o1", "orderUpdateId": -1})
['orderUpdateId: -1 is less than the minimum 0']
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Spec", "s", "i", "n", "b", "arr", "obj", "anyof", "check"]


@dataclass(frozen=True)
class Spec:
    """One field's shape (see the module's doc)."""

    types: tuple[str, ...]
    required: tuple[str, ...] = ()
    fields: dict[str, Spec] = field(default_factory=dict)
    item: Spec | None = None
    enum: tuple[str, ...] = ()
    minimum: float | None = None
    maximum: float | None = None


def s(enum: Sequence[str] = ()) -> Spec:
    return Spec(("string",), enum=tuple(enum))


def i(minimum: float | None = None, maximum: float | None = None) -> Spec:
    return Spec(("integer",), minimum=minimum, maximum=maximum)


def n(minimum: float | None = None, maximum: float | None = None) -> Spec:
    return Spec(("number",), minimum=minimum, maximum=maximum)


def b() -> Spec:
    return Spec(("boolean",))


def arr(item: Spec | None = None) -> Spec:
    return Spec(("array",), item=item)


def obj(required: Sequence[str] = (), **fields: Spec) -> Spec:
    return Spec(("object",), required=tuple(required), fields=fields)


def anyof(*types: str) -> Spec:
    return Spec(tuple(types))


def _is(kind: str, v: Any) -> bool:
    if kind == "string":
        return isinstance(v, str)
    if kind == "boolean":
        return isinstance(v, bool)
    if kind == "number":
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    if kind == "integer":
        return (isinstance(v, int) and not isinstance(v, bool)) or (isinstance(v, float) and v.is_integer())
    if kind == "array":
        return isinstance(v, list)
    if kind == "object":
        return isinstance(v, dict)
    raise ValueError(f"unknown type {kind!r}")


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def check(spec: Spec, v: Any, path: str = "") -> list[str]:
    """What ``v`` breaks of ``spec``, one line per problem naming the field's path (empty: it fits)."""
    where = path or "message"
    if not any(_is(t, v) for t in spec.types):
        return [f"{where}: {_short(v)} is not of type {' or '.join(spec.types)}"]
    out: list[str] = []
    if spec.enum and v not in spec.enum:
        out.append(f"{where}: {_short(v)} is not one of {', '.join(spec.enum)}")
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        # as JSON Schema compares (NaN, which JSON does not have but Python's parser reads, breaks neither bound)
        if spec.minimum is not None and v < spec.minimum:
            out.append(f"{where}: {_short(v)} is less than the minimum {spec.minimum:g}")
        if spec.maximum is not None and v > spec.maximum:
            out.append(f"{where}: {_short(v)} is greater than the maximum {spec.maximum:g}")
    if isinstance(v, dict) and "object" in spec.types:
        out += [f"{path + '.' if path else ''}{k}: required but missing" for k in spec.required if k not in v]
        for k, sub in spec.fields.items():
            if k in v:
                out += check(sub, v[k], f"{path}.{k}" if path else k)
    if isinstance(v, list) and spec.item is not None:
        for k, x in enumerate(v):
            out += check(spec.item, x, f"{path}[{k}]")
    return out
