"""Writing a map as a Nav2 Route Server graph (GeoJSON); the format and its reading are :mod:`.geojson`."""

from __future__ import annotations

import json
from typing import Any

from .model import TopoMap
from .nav2_quirks import feature_ids

__all__ = ["map_to_geojson", "dumps_geojson", "DEFAULT_FRAME"]

#: the frame a node is written in when it names none (Nav2's own tools write "map")
DEFAULT_FRAME = "map"


def _node_props(name: str, node_id: int, kept: dict[str, Any]) -> dict[str, Any]:
    props: dict[str, Any] = {"id": node_id, "frame": kept.get("frame", DEFAULT_FRAME)}
    meta = dict(kept.get("metadata", {}))
    if name != str(node_id):
        meta["name"] = name
    if meta:
        props["metadata"] = meta
    for k, v in kept.items():
        if k not in ("frame", "metadata"):
            props[k] = v
    return props


def map_to_geojson(m: TopoMap) -> dict[str, Any]:
    """The map as a Nav2 Route Server GeoJSON graph (a dict ready for ``json.dump``)."""
    features: list[dict[str, Any]] = []
    node_ids: dict[str, int] = {}
    for k, n in enumerate(m.nodes):
        nid = int(n.extra.get("nav2_id", k))
        node_ids[n.name] = nid
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": [n.x, n.y]},
                "properties": _node_props(n.name, nid, dict(n.extra.get("nav2", {}))),
            }
        )
    fids = feature_ids(m)
    for e in m.edges:
        kept = dict(e.extra.get("nav2", {}))
        directions = [("forward", False)] + ([("backward", True)] if e.backward_weight is not None else [])
        for direction, rev in directions:
            fid = fids[(e.id, rev)]
            own = dict(kept.get(direction, {}))
            a, b = (e.end, e.start) if rev else (e.start, e.end)
            meta = dict(own.pop("metadata", {}))
            meta.update(
                {
                    "name": e.id,
                    "direction": direction,
                    "forward_weight": e.forward_weight,
                    "backward_weight": e.backward_weight,
                }
            )
            props = {
                "id": fid,
                "startid": node_ids[a],
                "endid": node_ids[b],
                "cost": e.weight(rev),
                "metadata": meta,
                **own,
            }
            features.append(
                {
                    "type": "Feature",
                    "geometry": {"type": "LineString", "coordinates": [list(p) for p in e.directed_points(rev)]},
                    "properties": props,
                }
            )
    out: dict[str, Any] = {"type": "FeatureCollection", "name": m.name}
    out.update(dict(m.extra.get("geojson", {})))
    info: dict[str, Any] = {"format": 1}
    if m.description:
        info["description"] = m.description
    if m.source:
        info["source"] = m.source
    if m.corrections:
        info["corrections"] = [vars(c) for c in m.corrections]
    rest = {k: v for k, v in m.extra.items() if k != "geojson"}
    if rest:
        info["extra"] = rest
    out["topotrack"] = info
    out["features"] = features
    return out


def dumps_geojson(m: TopoMap) -> str:
    """The map as Nav2 GeoJSON text: its own keys indented, then one feature a line by json's compiled encoder
    (an indented dump takes minutes at 1 M nodes), UTF-8 as it is: the layout :mod:`.scan` reads at once."""
    data = map_to_geojson(m)
    features = data.pop("features")
    for ascii_only in (False, True):  # \u escapes only where a name holds a lone surrogate (from a JSON escape)
        head = json.dumps(data, indent=1, allow_nan=False, ensure_ascii=ascii_only)
        lines = ",\n".join("  " + json.dumps(f, allow_nan=False, ensure_ascii=ascii_only) for f in features)
        text = f'{head[:-2]},\n "features": [\n{lines}\n ]\n}}\n'
        try:
            text.encode("utf-8")  # (the ASCII one always does)
            return text
        except UnicodeEncodeError:
            continue
    return text
