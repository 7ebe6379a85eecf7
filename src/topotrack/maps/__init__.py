"""Topological maps: model, file formats (TOML/YAML, Nav2 GeoJSON, Open-RMF, tmap2, LIF), checks and the painted
track."""

from .exports import dumps_lif, dumps_rmf, dumps_tmap2
from .geojson import dumps_geojson, map_to_geojson
from .io import (
    build_map,
    builtin_maps,
    check_map_file,
    dumps_toml,
    dumps_yaml,
    load_map,
    map_from_dict,
    map_to_dict,
    save_map,
)
from .model import Correction, Edge, Node, TopoMap, weight_from_difficulty
from .validate import Problem, check_map_data

# Imported inside the functions that use them: for start-up time, scipy loads only when those functions run.

__all__ = [
    "Correction",
    "Edge",
    "Node",
    "TopoMap",
    "weight_from_difficulty",
    "EdgeTrack",
    "TrackNetwork",
    "track_network",
    "build_map",
    "Problem",
    "check_map_data",
    "builtin_maps",
    "check_map_file",
    "dumps_toml",
    "dumps_yaml",
    "dumps_geojson",
    "map_to_geojson",
    "dumps_rmf",
    "dumps_tmap2",
    "dumps_lif",
    "load_map",
    "map_from_dict",
    "map_to_dict",
    "save_map",
]


def __getattr__(name: str):
    # The track geometry pulls in scipy.interpolate (~0.5 s); load it only when asked for.
    if name in ("EdgeTrack", "TrackNetwork", "track_network"):
        from . import track

        return getattr(track, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
