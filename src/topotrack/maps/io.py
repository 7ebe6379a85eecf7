"""Reading and writing maps: the human-editable TOML/YAML format and dispatch by file type.

The human format mirrors the thesis' annex E tables: a node list (table E.1: name, x, y),
and an edge list (tables E.2–E.3: id, start, end, forward and backward weight, control
points), plus the corrections made to the printed source. See ``topotrack/data/maps/``.

>>> m = load_map("factory")
>>> len(m.nodes), len(m.edges)
(13, 16)
"""

from __future__ import annotations

import difflib
import gc
import warnings
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
import yaml

from ..errors import MapFileError, MapValidationError, MapWarning
from ..names import is_bare, not_builtin
from ..outputs import atomic_text
from .geojson import dumps_geojson, geojson_to_dict
from .lif import is_lif, lif_to_dict
from .model import Correction, TopoMap
from .parse import parse_text as _parse
from .rmf import is_rmf, rmf_to_dict
from .tmap2 import is_tmap2, tmap2_to_dict
from .validate import Problem, check_map_columns

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = [
    "load_map",
    "read_map_file",
    "FORMATS",
    "check_map_file",
    "check_map_text",
    "map_from_dict",
    "map_to_dict",
    "save_map",
    "builtin_maps",
    "dumps_toml",
    "dumps_yaml",
]

#: Map files at least this large are read by the scanner first (:mod:`.fastload`; smaller ones parse in well
#: under a second, and need not load numba or compile the scanner).
FAST_FILE_BYTES = 1 << 20

_SUFFIXES = {
    ".toml": "toml",
    ".yaml": "yaml",
    ".yml": "yaml",
    ".tmap2": "yaml",
    ".geojson": "geojson",
    ".json": "geojson",
}

#: The map formats ``format=`` (``--format``) can force: our human TOML/YAML, Nav2 GeoJSON, Open-RMF (nav graph or
#: building), L-CAS tmap2, VDMA LIF. Unforced, the suffix says how to parse and the content which graph it is.
FORMATS = ("toml", "yaml", "geojson", "rmf", "tmap2", "lif")
_PARSED_AS = {"rmf": "yaml", "tmap2": "yaml", "lif": "geojson"}


#: The thesis' three environments (annex E); the other built-in maps are its test tracks (section 4.6).
ENVIRONMENTS = ("factory", "office", "piping")
TEST_TRACKS = ("straight", "curve", "composite")
#: Maps of our own that fit a table (a robot on a desk).
TABLE_MAPS = ("desk",)


def builtin_maps() -> list[str]:
    """Names of the maps shipped with topotrack: the three environments, the test tracks, the table maps."""
    folder = resources.files("topotrack") / "data" / "maps"
    names = {p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")}
    return [n for n in (*ENVIRONMENTS, *TEST_TRACKS, *TABLE_MAPS) if n in names] + sorted(
        names - set(ENVIRONMENTS) - set(TEST_TRACKS) - set(TABLE_MAPS)
    )


def read_map_file(path: str | Path, format: str | None = None) -> tuple[str, Any, str]:
    """Read and parse a map file (as ``format`` says, else by its suffix); returns ``(kind, data, source)``
    without checking the map (``kind``: how it was parsed)."""
    path = Path(path)
    kind = _PARSED_AS.get(format or "", format) if format else _SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise MapFileError(
            f"{path}: unknown map file type {path.suffix!r} (use .toml, .yaml/.yml, .geojson/.json for Nav2 graphs "
            "and LIF, .building.yaml and nav graph .yaml for Open-RMF, .tmap2/.tmap2.yaml; or say --format)"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise MapFileError(f"{path}: no such map file") from err
    except (OSError, UnicodeDecodeError) as err:
        raise MapFileError(f"{path}: cannot read map file: {err}") from err
    return kind, _parse(text, kind, str(path)), str(path)


def _resolve(name_or_path: str | Path, format: str | None = None) -> tuple[str, Any, str]:
    p = Path(name_or_path)
    if is_bare(name_or_path):  # a bare word is a built-in (topotrack.names: one rule for maps and profiles)
        known = builtin_maps()
        if name_or_path not in known:
            close = difflib.get_close_matches(str(name_or_path), known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise MapFileError(not_builtin("map", str(name_or_path), known, hint))
        text = (resources.files("topotrack") / "data" / "maps" / f"{name_or_path}.toml").read_text("utf-8")
        source = f"built-in map {name_or_path}"
        return "toml", _parse(text, "toml", source), source
    return read_map_file(p, format)


def _format_of(kind: str, data: Any, format: str | None) -> str:
    """Which graph parsed data is: ``format`` when forced (and the content fits it), else by the content — an RMF
    file has ``levels`` with ``vertices``/``lanes``, tmap2 ``nodes`` of ``node`` with ``pose``, LIF
    ``metaInformation`` and ``layouts``; the rest is ours (TOML/YAML) or Nav2 GeoJSON (JSON)."""

    found = (
        ("rmf" if is_rmf(data) else "tmap2" if is_tmap2(data) else kind)
        if kind in ("toml", "yaml")
        else ("lif" if is_lif(data) else "geojson")
    )
    if format in ("rmf", "tmap2", "lif") and found != format:
        looks = {
            "rmf": "levels holding vertices or lanes",
            "tmap2": "nodes, each a node with a pose",
            "lif": "metaInformation and layouts",
        }[format]
        raise MapFileError(f"not a {format} file: it has no {looks}")
    return format if format in ("rmf", "tmap2", "lif") else found


def _to_human(kind: str, data: Any, source: str, notes: list[Problem], options: dict[str, Any]) -> Any:
    """The human-format data of parsed data of any format (``options``: format, level, graph); interpreting
    notes appended to ``notes``."""
    fmt = _format_of(kind, data, options.get("format"))
    level, graph = options.get("level"), options.get("graph")
    if level is not None and fmt not in ("rmf", "lif"):
        raise MapFileError(f"{source}: --level picks an RMF level or a LIF layout; this is a {fmt} map")
    if graph is not None and fmt != "rmf":
        raise MapFileError(f"{source}: --graph picks an RMF lane graph; this is a {fmt} map")
    if fmt == "geojson":
        return geojson_to_dict(data, source, notes)
    if fmt == "rmf":
        return rmf_to_dict(data, source, notes, level=level, graph=graph)
    if fmt == "tmap2":
        return tmap2_to_dict(data, source, notes)
    if fmt == "lif":
        return lif_to_dict(data, source, notes, layout=level)
    return data


def _in_columns(name_or_path: str | Path) -> tuple[list[Problem], tuple[dict[str, Any], Any, Any] | None] | None:
    """A large map file in the layout topotrack writes, read and checked in columns (:mod:`.fastload`): its
    problems and, when none is an error, its checked items; ``None`` for any other file."""
    p = Path(name_or_path)
    try:
        if _SUFFIXES.get(p.suffix.lower()) not in ("toml", "geojson") or p.stat().st_size < FAST_FILE_BYTES:
            return None
    except OSError:
        return None  # the full path says what is wrong with the file
    from .fastload import read_columns
    from .validate_scanned import check_scanned

    scanned = read_columns(p, str(p))
    return None if scanned is None else check_scanned(scanned, str(p))


def check_map_file(name_or_path: str | Path, **options: Any) -> list[Problem]:
    """Every problem of a map file (errors and warnings); a file that cannot be parsed raises ``MapFileError``.
    ``options``: ``format``, ``level``, ``graph`` as :func:`load_map` takes them."""
    with _no_cyclic_gc():
        fast = None if any(v is not None for v in options.values()) else _in_columns(name_or_path)
        if fast is not None:
            return fast[0]
        return _check_parsed(*_resolve(name_or_path, options.get("format")), options)


def check_map_text(text: str, name: str) -> list[Problem]:
    """Every problem of a map file's text (its type by the suffix of ``name``), as :func:`check_map_file`
    gives for a file; a text that cannot be parsed is one error."""
    kind = _SUFFIXES.get(Path(name).suffix.lower())
    if kind is None:
        return [
            Problem(
                "error",
                name,
                "file",
                f"unknown map file type {Path(name).suffix!r} (use .toml, .yaml/.yml, "
                "or .geojson/.json for Nav2 graphs)",
            )
        ]
    try:
        data = _parse(text, kind, name)
    except MapFileError as err:
        return [Problem("error", name, "file", str(err).removeprefix(f"{name}: "))]
    return _check_parsed(kind, data, name)


def _check_parsed(kind: str, data: Any, source: str, options: dict[str, Any] | None = None) -> list[Problem]:
    """The problems of parsed map data: what another tool's file needed interpreting, then every check."""
    notes: list[Problem] = []
    try:
        data = _to_human(kind, data, source, notes, options or {})
    except MapValidationError as err:
        return notes + list(err.problems)
    except MapFileError as err:
        return notes + [Problem("error", source, "file", str(err).removeprefix(f"{source}: "))]
    problems, _ = check_map_columns(data, source)
    return notes + problems


def build_map(
    name: str,
    nodes: Iterable[tuple[str, float, float]],
    edges: Iterable[tuple[str, str, str, float | None, float | None, Sequence[tuple[float, float]]]],
    **kwargs: Any,
) -> TopoMap:
    """A map from plain tuples — nodes (name, x, y) [m], edges (id, start, end, forward weight,
    backward weight or ``None`` for one-way, control points) — checked like a map file
    (raises ``MapValidationError``); ``kwargs`` are further map keys (description, ...)."""
    data = {
        "name": name,
        "nodes": [{"name": n, "x": x, "y": y} for n, x, y in nodes],
        "edges": [
            {"id": i, "start": s, "end": e, "forward_weight": wf, "points": [list(p) for p in pts]}
            | ({"one_way": True} if wb is None else {"backward_weight": wb})
            for i, s, e, wf, wb, pts in edges
        ],
        **kwargs,
    }
    return map_from_dict(data, source=f"map {name!r}")


def map_from_dict(data: Any, source: str = "map") -> TopoMap:
    """Build a map from plain data (the human format); raises ``MapValidationError`` listing every error.

    Warnings (such as a node no edge reaches) are issued as :class:`~topotrack.errors.MapWarning`.
    """
    with _no_cyclic_gc():
        return _map_of(data, source)


def _map_of(data: Any, source: str) -> TopoMap:
    problems, checked = check_map_columns(data, source)
    if checked is None:
        raise MapValidationError(source, problems)
    return _checked_map(problems, checked)


def _checked_map(problems: list[Problem], checked: tuple[dict[str, Any], Any, Any]) -> TopoMap:
    """The map of checked items, its warnings issued as :class:`~topotrack.errors.MapWarning`."""
    for p in problems:
        warnings.warn(str(p), MapWarning, stacklevel=5)
    norm, nodes, edges = checked
    return TopoMap.with_indexes(
        TopoMap(
            name=norm["name"],
            description=norm["description"],
            source=norm["source"],
            corrections=tuple(Correction(**c) for c in norm["corrections"]),
            nodes=nodes.table(),
            edges=edges.table(),
            extra=norm["extra"],
        ),
        nodes.rows,  # the name → row index the checks made: the map's own
        edges.node_rows(),
    )


def load_map(
    name_or_path: str | Path, *, format: str | None = None, level: str | None = None, graph: int | None = None
) -> TopoMap:
    """Load a built-in map by name (``factory``, ``office``, ``piping``) or a map file.

    The file is parsed by its suffix (``.toml``; ``.yaml``/``.yml``/``.tmap2``; ``.geojson``/``.json``) and
    read by its content: our human format, an Open-RMF nav graph or ``.building.yaml`` (:mod:`.rmf`), an
    L-CAS tmap2 map (:mod:`.tmap2`), a Nav2 Route Server graph (:mod:`.geojson`) or a VDMA LIF layout
    (:mod:`.lif`); ``format`` (one of :data:`FORMATS`) forces it. ``level`` picks an RMF level or a LIF
    layout (default the first with lanes / the first), ``graph`` an RMF building's lane graph (default the
    lowest). Everything another tool's file needed interpreting is a :class:`~topotrack.errors.MapWarning`.

    Raises:
        MapFileError: the file is missing, of unknown type, or does not parse.
        MapValidationError: the map breaks a rule; ``err.problems`` lists them all.
    """
    if format is not None and format not in FORMATS:
        raise MapFileError(f"{name_or_path}: unknown map format {format!r}; choose from {', '.join(FORMATS)}")
    with _no_cyclic_gc():
        fast = None if (format, level, graph) != (None, None, None) else _in_columns(name_or_path)
        if fast is not None:
            if fast[1] is None:
                raise MapValidationError(str(name_or_path), fast[0])
            return _checked_map(*fast)  # type: ignore[arg-type]
        kind, data, source = _resolve(name_or_path, format)
        notes: list[Problem] = []
        try:
            data = _to_human(kind, data, source, notes, {"format": format, "level": level, "graph": graph})
        except MapFileError as err:
            raise MapFileError(str(err) if str(err).startswith(source) else f"{source}: {err}") from None
        for p in notes:  # what another tool's file needed interpreting, one line each
            warnings.warn(str(p), MapWarning, stacklevel=2)
        return map_from_dict(data, source)


@contextmanager
def _no_cyclic_gc() -> Iterator[None]:
    """Python's cycle collector paused while a map is read: reading makes millions of small dicts and
    lists, none of them cyclic, and the collector's passes over them made loading superlinear
    (a 40 000-node GeoJSON map: 3.1 s with it, 1.6 s without)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def map_to_dict(m: TopoMap) -> dict[str, Any]:
    """The human-format data of a map (what ``save_map`` writes as TOML or YAML)."""
    out: dict[str, Any] = {"name": m.name}
    if m.description:
        out["description"] = m.description
    if m.source:
        out["source"] = m.source
    if m.extra:
        out["extra"] = dict(m.extra)
    if m.corrections:
        out["corrections"] = [{k: v for k, v in vars(c).items() if v != "" or k != "table"} for c in m.corrections]
    out["nodes"] = [
        {"name": n.name, "x": n.x, "y": n.y} | ({"extra": dict(n.extra)} if n.extra else {}) for n in m.nodes
    ]
    edges = []
    for e in m.edges:
        d: dict[str, Any] = {"id": e.id, "start": e.start, "end": e.end, "forward_weight": e.forward_weight}
        if e.backward_weight is None:
            d["one_way"] = True
        else:
            d["backward_weight"] = e.backward_weight
        d["points"] = [list(p) for p in e.points]
        if e.extra:
            d["extra"] = dict(e.extra)
        edges.append(d)
    out["edges"] = edges
    return out


def dumps_toml(m: TopoMap) -> str:
    """The map as TOML text in the human format."""
    return tomli_w.dumps(map_to_dict(m))


def dumps_yaml(m: TopoMap) -> str:
    """The map as YAML text in the human format."""
    return yaml.safe_dump(map_to_dict(m), sort_keys=False, allow_unicode=True, default_flow_style=None)


def save_map(m: TopoMap, path: str | Path) -> Path:
    """Write ``m`` to ``path``; the format follows the suffix (.toml, .yaml/.yml, .geojson/.json)."""
    path = Path(path)
    kind = _SUFFIXES.get(path.suffix.lower())
    if kind == "toml":
        text = dumps_toml(m)
    elif kind == "yaml":
        text = dumps_yaml(m)
    elif kind == "geojson":
        text = dumps_geojson(m)
    else:
        raise MapFileError(f"{path}: unknown map file type {path.suffix!r} (use .toml, .yaml, .yml, .geojson or .json)")

    try:
        atomic_text(path, text)
    except OSError as err:
        raise MapFileError(f"{path}: cannot write map file: {err.strerror or err}") from err
    return path
