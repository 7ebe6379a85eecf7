"""The Nav2 Route Server graph format (GeoJSON), both ways.

A map is written as a ``FeatureCollection``: one ``Point`` feature per node (integer ``id``,
our node name in ``metadata.name``) and one directed ``LineString`` feature per direction
of travel (``id``, ``startid``, ``endid``, ``cost``) whose coordinates are the track's
control points in that direction; ``metadata`` carries our edge name, the direction and both
weights, so that export then import gives back an equal map. Map-level data (description,
corrections) travel in a foreign member ``"topotrack"``, which Nav2 ignores.

Graphs written by Nav2's own tools import as well:

- nodes with no ``metadata.name`` are named by their id (``"0"``, ``"1"``, ...);
- an edge feature a→b is paired with a feature b→a over the reversed geometry into one
  two-way edge named by the first feature's id; a feature with no partner is a one-way edge
  (not traversable backwards);
- an edge with no coordinates runs straight between its nodes;
- ``cost`` 0 or absent means "the track length";
- ``frame``, ``metadata``, ``operations`` and any other property are kept per node and per
  direction (and ids that differ from the positional ones), and written back on export.

Nav2 ignores edge geometry and does not check ids, so files in the wild need reading as Nav2
reads them. Each of these is loaded with one warning naming the item and what was done:

- an edge id used again: the edge is named ``<id>_2`` (``_3``, …); the way back of a two-way
  pair may repeat its partner's id;
- a ``LineString`` whose coordinates are nested like a ``MultiLineString``: read as one line;
- an out-and-back self-loop (a → a): dropped — it lies on no least-cost route, and a robot
  cannot follow a line back onto itself;
- geometry drawn end → start: reversed;
- geometry that does not reach its nodes (stale after the nodes moved): the track is the
  straight line between its nodes.
"""

from __future__ import annotations

from typing import Any

from ..errors import MapValidationError, shown
from .geojson_write import DEFAULT_FRAME, dumps_geojson, map_to_geojson
from .nav2_quirks import feature_ids, fit_to_nodes, nested, our_directions, track_length, unique_name
from .validate import Problem

#: the edge metadata keys that are ours (name, direction, weights), not the file's own
_OUR_EDGE_META = ("name", "direction", "forward_weight", "backward_weight")

__all__ = [
    "map_to_geojson",
    "dumps_geojson",
    "geojson_to_dict",
    "feature_ids",
]  # the writers: .geojson_write; feature_ids: .nav2_quirks


def _coords(geom: dict[str, Any]) -> list[Any] | None:
    """The coordinate list of a LineString, or of a MultiLineString (or a LineString nested like one)
    joined end to end."""
    coords = geom.get("coordinates")
    if coords is None or coords == []:
        return None
    if geom.get("type") == "MultiLineString" or nested(coords):
        flat: list[Any] = []
        for line in coords if isinstance(coords, list) else []:
            for p in line if isinstance(line, list) else []:
                if not flat or flat[-1] != p:
                    flat.append(p)
        return flat
    return coords if isinstance(coords, list) else [coords]


def geojson_to_dict(data: Any, source: str, notes: list[Problem] | None = None) -> dict[str, Any]:
    """Convert a Nav2 GeoJSON graph to the human-format data that ``map_from_dict`` checks.

    Raises ``MapValidationError`` listing every structural problem of the GeoJSON itself; what had to
    be interpreted (see the module docstring) is appended to ``notes`` as warnings.
    """
    problems: list[Problem] = []

    def err(item: str, msg: str) -> None:
        problems.append(Problem("error", source, item, msg))

    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        got = data.get("type") if isinstance(data, dict) else type(data).__name__
        err("file", f"a Nav2 route graph is a GeoJSON FeatureCollection [got {got!r}]")
        raise MapValidationError(source, problems)
    features = data.get("features")
    if not isinstance(features, list):
        err("file", "'features' must be a list")
        raise MapValidationError(source, problems)
    crs = _geographic_crs(data.get("crs"))
    if crs:
        err(
            "crs",
            f"{shown(crs)} gives longitude/latitude in degrees; a route graph's coordinates are metres in "
            "its frame (Nav2 writes EPSG::3857): convert the file to a metric frame first",
        )
        raise MapValidationError(source, problems)

    def note(item: str, msg: str) -> None:
        if notes is not None:
            notes.append(Problem("warning", source, item, msg))

    nodes, raw_edges, id_to_name = _read_features(features, err, note)
    directed = _directed_edges(raw_edges, nodes, id_to_name, err, note)
    if problems:
        raise MapValidationError(source, problems)
    return _map_data(data, source, nodes, _pair_edges(directed, len(nodes), note))


#: coordinate systems in degrees (GeoJSON's old ``crs`` member): read as metres they would be nonsense
_GEOGRAPHIC = (
    "CRS84",
    "CRS83",
    "CRS27",
    "EPSG::4326",
    "EPSG:4326",
    "EPSG::4269",
    "EPSG:4269",
    "EPSG::4258",
    "EPSG:4258",
)


def _geographic_crs(crs: Any) -> str | None:
    """The name of a ``crs`` member that is a longitude/latitude system, else None."""
    name = (
        crs.get("properties", {}).get("name")
        if isinstance(crs, dict) and isinstance(crs.get("properties"), dict)
        else None
    )
    if isinstance(name, str) and any(name.upper().replace("/", ":").endswith(g) for g in _GEOGRAPHIC):
        return name
    return None


def _metadata(props: dict[str, Any], item: str, note: Any) -> dict[str, Any]:
    """A feature's ``metadata`` object (a copy); anything else is said and read as none."""
    meta = props.get("metadata", {})
    if not isinstance(meta, dict):
        note(item, f"metadata must be an object [got {shown(meta)}]; ignored")
        return {}
    if "name" in meta and not isinstance(meta["name"], str):
        note(item, f"metadata.name must be a string [got {shown(meta['name'])}]; not used as the name")
    return dict(meta)


def _node_of(
    fid: int, props: dict[str, Any], geom: dict[str, Any], id_to_name: dict[int, str], n_nodes: int, err: Any, note: Any
) -> dict[str, Any] | None:
    """A Point feature as a node (name from ``metadata.name``, else the id); ``None`` if it is wrong."""
    c = geom.get("coordinates")
    item = f"node feature id {fid}"
    if not (
        isinstance(c, list)
        and len(c) >= 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in c[:2])
    ):
        err(item, f"Point coordinates must be [x, y] numbers [got {c!r}]")
        return None
    if fid in id_to_name:
        err(item, f"duplicate node id {fid}")
        return None
    meta = _metadata(props, item, note)
    name = meta.pop("name") if isinstance(meta.get("name"), str) else str(fid)
    kept = {k2: v for k2, v in props.items() if k2 not in ("id", "metadata")}
    if kept.get("frame") == DEFAULT_FRAME:
        del kept["frame"]
    if meta:
        kept["metadata"] = meta
    extra: dict[str, Any] = {}
    if kept:
        extra["nav2"] = kept
    if fid != n_nodes:
        extra["nav2_id"] = fid
    id_to_name[fid] = name
    return {"name": name, "x": c[0], "y": c[1]} | ({"extra": extra} if extra else {})


def _read_features(
    features: list[Any], err: Any, note: Any
) -> tuple[list[dict[str, Any]], list[tuple[int, dict[str, Any], list[Any] | None]], dict[int, str]]:
    """The node features as nodes, the edge features as they are, and node names by feature id."""
    nodes: list[dict[str, Any]] = []
    raw_edges: list[tuple[int, dict[str, Any], list[Any] | None]] = []
    id_to_name: dict[int, str] = {}
    for k, f in enumerate(features, start=1):
        geom = f.get("geometry") if isinstance(f, dict) else None
        props = f.get("properties") if isinstance(f, dict) else None
        gtype = geom.get("type") if isinstance(geom, dict) else None
        if not isinstance(props, dict):
            err(f"feature #{k}", "has no 'properties' table")
            continue
        fid = props.get("id")
        if isinstance(fid, bool) or not isinstance(fid, int):
            err(f"feature #{k}", f"'id' must be an integer [got {fid!r}]")
            continue
        if gtype == "Point":
            node = _node_of(fid, props, geom, id_to_name, len(nodes), err, note)  # type: ignore[arg-type]
            if node is not None:
                nodes.append(node)
        elif gtype in ("LineString", "MultiLineString"):
            if gtype == "LineString" and nested(geom.get("coordinates")):
                note(f"edge feature id {fid}", "LineString coordinates nested like a MultiLineString; read as one line")
            raw_edges.append((k, props, _coords(geom)))
        else:
            err(f"feature #{k}", f"geometry must be Point, LineString or MultiLineString [got {gtype!r}]")
    return nodes, raw_edges, id_to_name


def _directed_edges(
    raw_edges: list[tuple[int, dict[str, Any], list[Any] | None]],
    nodes: list[dict[str, Any]],
    id_to_name: dict[int, str],
    err: Any,
    note: Any,
) -> list[dict[str, Any]]:
    """Each LineString feature as one directed edge between named nodes (straight where it has no
    coordinates), with its cost and the properties to keep."""
    positions = {n["name"]: (n["x"], n["y"]) for n in nodes}
    directed = []
    for pos, (_, props, coords) in enumerate(raw_edges):
        fid = props["id"]
        item = f"edge feature id {fid}"
        ends = []
        for key in ("startid", "endid"):
            v = props.get(key)
            if isinstance(v, bool) or not isinstance(v, int) or v not in id_to_name:
                err(item, f"{key} {v!r} is not the id of a node feature")
                ends.append(None)
            else:
                ends.append(id_to_name[v])
        if None in ends:
            continue
        a, b = ends
        meta = _metadata(props, item, note)
        ours = isinstance(meta.get("name"), str) and meta.get("direction") in ("forward", "backward")
        if a == b and not ours:
            note(item, f"an out-and-back self-loop at node {a!r}; dropped (it lies on no least-cost route)")
            continue
        pts = coords if coords is not None else [list(positions[a]), list(positions[b])]
        if coords is not None and not ours:
            pts = fit_to_nodes(pts, positions[a], positions[b], item, a, b, note)
        cost = props.get("cost")
        if cost is not None and (isinstance(cost, bool) or not isinstance(cost, (int, float))):
            err(item, f"cost must be a number [got {cost!r}]")
            continue
        kept = {k2: v for k2, v in props.items() if k2 not in ("id", "startid", "endid", "cost", "metadata")}
        other_meta = {k2: v for k2, v in meta.items() if not ours or k2 not in _OUR_EDGE_META}
        if other_meta:
            kept["metadata"] = other_meta
        directed.append(
            {
                "fid": fid,
                "pos": len(nodes) + pos,
                "a": a,
                "b": b,
                "points": pts,
                "cost": cost,
                "meta": meta if ours else None,
                "kept": kept,
                "used": False,
            }
        )
    return directed


def _our_edge(d: dict[str, Any], group: list[dict[str, Any]], note: Any) -> tuple[dict[str, Any], list[Any]]:
    """An edge topotrack wrote (named, with its directions in ``metadata``) from its directed features
    (what wins where an edit made them disagree: :func:`~topotrack.maps.nav2_quirks.our_directions`)."""
    fwd, bwd, wf, wb = our_directions(d["meta"]["name"], group, note)
    for g in group:
        g["used"] = True
    first = fwd or bwd
    start, end = (first["a"], first["b"]) if first is fwd else (first["b"], first["a"])
    points = fwd["points"] if fwd else list(reversed(bwd["points"]))
    meta = first["meta"]
    edge = {"id": meta["name"], "start": start, "end": end, "points": points}
    if wf is None and fwd is None and bwd is not None:  # only the backward direction exists
        edge.update({"start": bwd["a"], "end": bwd["b"], "points": bwd["points"]})
        wf, wb, fwd, bwd = wb, None, bwd, None
    edge["forward_weight"] = wf
    if wb is None or bwd is None:
        edge["one_way"] = True
    else:
        edge["backward_weight"] = wb
    return edge, [fwd, bwd]


def _nav2_edge(
    d: dict[str, Any], by_ends: dict[tuple[Any, Any], list[dict[str, Any]]]
) -> tuple[dict[str, Any], list[Any]]:
    """An edge from Nav2's own tools: a→b, paired with the first unused b→a over the reversed geometry
    (``by_ends``: Nav2's features by their (start, end) nodes, in file order)."""
    partner = next(
        (g for g in by_ends.get((d["b"], d["a"]), ()) if not g["used"] and g["points"] == list(reversed(d["points"]))),
        None,
    )

    def cost_of(g: dict[str, Any]) -> float:
        return g["cost"] if g["cost"] else track_length(g["points"])

    edge = {"id": str(d["fid"]), "start": d["a"], "end": d["b"], "points": d["points"], "forward_weight": cost_of(d)}
    if partner is None:
        edge["one_way"] = True
    else:
        partner["used"] = True
        edge["backward_weight"] = cost_of(partner)
    return edge, [d, partner]


def _pair_edges(directed: list[dict[str, Any]], n_nodes: int, note: Any) -> list[dict[str, Any]]:
    """The directed features paired into two-way edges, keeping what must be written back."""
    edges: list[dict[str, Any]] = []
    taken: set[str] = set()
    by_name: dict[str, list[dict[str, Any]]] = {}
    by_ends: dict[tuple[Any, Any], list[dict[str, Any]]] = {}
    for d in directed:
        if d["meta"] is not None:
            by_name.setdefault(d["meta"]["name"], []).append(d)
        else:
            by_ends.setdefault((d["a"], d["b"]), []).append(d)
    positional = n_nodes  # Nav2's id of the next directed edge when ids are positional
    for d in directed:
        if d["used"]:
            continue
        d["used"] = True
        edge, parts = (
            _our_edge(d, by_name[d["meta"]["name"]], note) if d["meta"] is not None else _nav2_edge(d, by_ends)
        )
        unique_name(edge, taken, note)
        extra: dict[str, Any] = {}
        kept = {name: g["kept"] for name, g in zip(("forward", "backward"), parts) if g is not None and g["kept"]}
        if kept:
            extra["nav2"] = kept
        live = [g for g in parts if g is not None]
        ids = [g["fid"] for g in live]
        if ids != list(range(positional, positional + len(ids))):
            extra["nav2_ids"] = ids
        if extra:
            edge["extra"] = extra
        edges.append(edge)
        positional += 1 + (edge.get("backward_weight") is not None)
    return edges


def _map_data(
    data: dict[str, Any], source: str, nodes: list[dict[str, Any]], edges: list[dict[str, Any]]
) -> dict[str, Any]:
    """The human-format map: name, nodes, edges, and what the file carried besides (kept in ``extra``)."""
    info = data.get("topotrack", {}) if isinstance(data.get("topotrack"), dict) else {}
    top = {k: v for k, v in data.items() if k not in ("type", "features", "name", "topotrack")}
    map_extra = dict(info.get("extra", {}))
    if top:
        map_extra["geojson"] = top
    out: dict[str, Any] = {
        "name": data.get("name") if isinstance(data.get("name"), str) and data.get("name") else source,
        "nodes": nodes,
        "edges": edges,
    }
    for key in ("description", "source", "corrections"):
        if key in info:
            out[key] = info[key]
    if map_extra:
        out["extra"] = map_extra
    return out
