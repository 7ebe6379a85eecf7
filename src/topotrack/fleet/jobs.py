"""Transport jobs for a fleet: read from a file or drawn at a rate, and handed to robots.

A job is a load to carry from a pickup node to a drop node, released at a time [s] from the start
of the shift. A jobs file is TOML (an array of ``[[jobs]]`` tables) or CSV (a header row naming
the columns)::

    [[jobs]]                       pickup,drop,release_s,id
    pickup = "A"                   A,H,0,first
    drop = "H"                     K,C,30,
    release_s = 0    # optional, default 0
    id = "first"     # optional, default J1, J2, ... in file order

Generated jobs (:func:`generate_jobs`) arrive as a Poisson process at a rate per hour, each with a
pickup and a different drop drawn uniformly from the map's nodes (or from a list).
"""

from __future__ import annotations

import csv
import io
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import FleetError, printable, shown

if TYPE_CHECKING:
    from ..maps.model import TopoMap

__all__ = ["Job", "load_jobs", "generate_jobs", "JOB_KEYS"]

#: the keys of a job in a file: the two nodes, then the optional ones
JOB_KEYS = ("pickup", "drop", "release_s", "id")


@dataclass(frozen=True)
class Job:
    """A load to carry from ``pickup`` to ``drop`` (node names), available from ``release_s`` [s]."""

    id: str
    pickup: str
    drop: str
    release_s: float = 0.0


def _seconds(v: Any) -> float:
    """A release time as read from a file: empty or absent is 0; what is not a number is NaN."""
    if v is None or v == "":
        return 0.0
    if isinstance(v, bool):
        return math.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _job(source: str, where: str, row: dict[str, Any], k: int, m: TopoMap) -> Job:
    unknown = [key for key in row if key not in JOB_KEYS]
    if unknown:
        raise FleetError(f"{source}: {where} has unknown key {shown(unknown[0])} (known: {', '.join(JOB_KEYS)})")
    nodes = []
    for key in ("pickup", "drop"):
        v = row.get(key)
        if v is None or v == "":
            raise FleetError(f"{source}: {where} is missing {key!r}")
        if not isinstance(v, str) or not m.has_node(v):
            raise FleetError(f"{source}: {where} {key} {shown(v)} is not a node of map {printable(m.name)!r}")
        nodes.append(v)
    if nodes[0] == nodes[1]:
        raise FleetError(f"{source}: {where} picks up and drops at the same node {nodes[0]!r}")
    rel = row.get("release_s")
    release = _seconds(rel)
    if not (math.isfinite(release) and release >= 0):
        raise FleetError(f"{source}: {where} release_s must be a time [s] ≥ 0 [got {shown(rel)}]")
    jid = row.get("id") or f"J{k + 1}"
    return Job(str(jid), nodes[0], nodes[1], release)


def load_jobs(path: str | Path, m: TopoMap) -> list[Job]:
    """The jobs of a TOML or CSV file (by its suffix; ``.csv`` is CSV, anything else TOML), in
    release order (file order among equal times). ``FleetError`` names the file, the job and the
    value when a row does not read, a node is not on ``m``, or two jobs share an id."""
    p = Path(path)
    source = printable(str(p))
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise FleetError(f"{source}: cannot read the jobs file: {getattr(err, 'strerror', None) or err}") from None
    if p.suffix.lower() == ".csv":
        reader = csv.DictReader(io.StringIO(text))
        rows = [
            ({k.strip(): (v or "").strip() for k, v in r.items() if k is not None}, f"row {i + 2}")
            for i, r in enumerate(reader)
        ]
    else:
        try:
            doc = tomllib.loads(text)
        except (tomllib.TOMLDecodeError, RecursionError, ValueError) as err:
            raise FleetError(f"{source}: not valid TOML: {str(err)[:200]}") from None
        table = doc.get("jobs")
        if set(doc) - {"jobs"} or not isinstance(table, list) or not all(isinstance(r, dict) for r in table):
            raise FleetError(f"{source}: a jobs file holds an array of [[jobs]] tables and nothing else")
        rows = [(r, f"job {i + 1}") for i, r in enumerate(table)]
    if not rows:
        raise FleetError(f"{source}: holds no job")
    jobs = [_job(source, where, r, k, m) for k, (r, where) in enumerate(rows)]
    seen: set[str] = set()
    for j in jobs:
        if j.id in seen:
            raise FleetError(f"{source}: two jobs have the id {j.id!r}")
        seen.add(j.id)
    return sorted(jobs, key=lambda j: j.release_s)


def generate_jobs(
    m: TopoMap, rate_per_h: float, hours: float, seed: int, nodes: Sequence[str] | None = None
) -> list[Job]:
    """Jobs released as a Poisson process at ``rate_per_h`` per hour over ``hours``, pickup and
    drop two different nodes drawn uniformly from ``nodes`` (default all of ``m``'s).

    >>> from topotrack.maps import load_map
    >>> jobs = generate_jobs(load_map("factory"), 60.0, 1.0, seed=3)
    >>> 40 < len(jobs) < 80, all(j.pickup != j.drop for j in jobs), jobs[0].id
    (True, True, 'J1')
    """
    if not (math.isfinite(rate_per_h) and rate_per_h > 0):
        raise FleetError(f"the job rate must be a positive number of jobs per hour [got {rate_per_h!r}]")
    names = list(m.nodes.names) if nodes is None else list(nodes)
    for n in names:
        if not m.has_node(n):
            raise FleetError(f"job node {shown(n)} is not a node of map {printable(m.name)!r}")
    if len(set(names)) < 2:
        raise FleetError(f"jobs need two different nodes to carry between [got {names!r}]")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x10B5]))
    horizon_s = hours * 3600.0
    times, t = [], 0.0
    while True:
        t += float(rng.exponential(3600.0 / rate_per_h))
        if t >= horizon_s:
            break
        times.append(t)
    out = []
    for k, t in enumerate(times):
        a, b = rng.choice(len(names), size=2, replace=False)
        if names[a] == names[b]:  # a list may name a node twice
            b = next(i for i in range(len(names)) if names[i] != names[a])
        out.append(Job(f"J{k + 1}", names[a], names[b], t))
    return out
