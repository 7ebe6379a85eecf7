"""A compiled byte scanner for the layouts of the map files topotrack writes, reading them as columns.

Parsing a million-node map file into Python dicts and lists takes about a minute and 15 GB (every
node, edge and point an object). A file in exactly the layout :func:`~topotrack.maps.save_map`
writes — TOML from ``tomli_w`` (:mod:`.toml`) or GeoJSON from
:func:`~topotrack.maps.geojson.dumps_geojson` (:mod:`.geojson`) — is read here by a strict scanner
straight into arrays: name spans, numbers, node rows. The grammar is narrow on purpose (strings
without escapes or control characters, floats as JSON writes them, keys in the writer's order and
spacing): on anything else the scanner stops, and :mod:`topotrack.maps.fastload` hands the file to
the full parsers, so a file gives the same map and the same messages either way.

The compiled functions are cached under a hash of this package's sources
(:mod:`topotrack.numba_cache`): an edit to :mod:`.lex` recompiles the layouts that call it.
"""

from pathlib import Path

from ...numba_cache import keyed_cache

with keyed_cache(Path(__file__).parent) as CACHE_DIR:
    from . import geojson, lex, toml

__all__ = ["CACHE_DIR", "geojson", "lex", "toml"]
