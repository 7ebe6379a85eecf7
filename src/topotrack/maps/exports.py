"""Map text in other tools' formats: Open-RMF nav graph YAML, L-CAS tmap2 YAML, VDMA LIF JSON (the
writers of :mod:`.rmf`, :mod:`.tmap2` and :mod:`.lif`; Nav2 GeoJSON is :func:`.geojson.dumps_geojson`).
Each reads back through :func:`~topotrack.maps.load_map` as an equal map where the format can hold it:
nodes, edges, ways and weights always; a curved track only in our own formats and Nav2's.
"""

from __future__ import annotations

import json
from datetime import UTC, datetime

import yaml

from .lif import map_to_lif
from .model import TopoMap
from .rmf import map_to_rmf
from .tmap2 import map_to_tmap2

__all__ = ["dumps_rmf", "dumps_tmap2", "dumps_lif"]


def dumps_rmf(m: TopoMap) -> str:
    """The map as an Open-RMF nav graph (one level, ``L1``)."""

    return yaml.safe_dump(map_to_rmf(m), sort_keys=False, allow_unicode=True, default_flow_style=None)


def dumps_tmap2(m: TopoMap) -> str:
    """The map as an L-CAS tmap2 YAML."""

    return yaml.safe_dump(map_to_tmap2(m), sort_keys=False, allow_unicode=True)


def dumps_lif(m: TopoMap, timestamp: str | None = None) -> str:
    """The map as a VDMA LIF document of one layout (``timestamp``: its exportTimestamp, default now, UTC)."""

    stamp = timestamp or datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")
    return json.dumps(map_to_lif(m, stamp), indent=1, ensure_ascii=False) + "\n"
