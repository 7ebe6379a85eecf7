"""A campaign file: missions × a grid of options × seeds, checked as a whole before anything runs.

```toml
name = "gains"
seeds = 20                      # seeds 1..20, or a list [7, 8, 9]
[[missions]]                    # a transport ...
map = "piping"
start = "L"
goal = "C"
[[missions]]                    # ... or an inspection tour
map = "factory"
tour = ["B", "C", "M", "J", "K"]
[grid]                          # every combination, for every mission and seed
k_r = [5, 10]
weights = [[0.8, 0.2], [0.5, 0.5]]
faults = ["light", "severe"]
mode = ["kinematic", "dynamic"]
```

Every problem is reported at once, each naming the file, the key and the value (unknown keys
with their close names). A grid axis not given takes the missions' default
(:class:`~topotrack.missions.MissionOptions`).
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import TopotrackError, shown
from ..maps.io import load_map
from ..missions.options import number_in, one_of, option_problem
from ..robot import DEFAULT_PROFILE, load_profile
from ..simulation.params import LINE_LAWS, MODES, OFFSET_SOURCES
from .cases import case_map, map_label
from .fleets import fleet_cases, fleet_checks

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["CampaignError", "Mission", "Campaign", "AXES", "load_campaign", "parse_campaign"]


class CampaignError(TopotrackError, ValueError):
    """A campaign file that cannot be run; the message lists every problem."""


@dataclass(frozen=True)
class Mission:
    """A transport (``start`` → ``goal``) or an inspection ``tour`` on ``map`` (a built-in name or a path)."""

    map: str
    start: str
    goal: str
    tour: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        name = map_label(self.map)
        return f"{name}:tour" if self.tour else f"{name}:{self.start}->{self.goal}"


def _flag(v: Any) -> str | None:
    return None if isinstance(v, bool) else "expected true or false"


def _obstacles(v: Any) -> str | None:
    if not isinstance(v, list) or not all(isinstance(x, str) and "@" in x for x in v):
        return 'expected a list of "EDGE@FRACTION" strings, e.g. ["T5@0.5"]'
    return None


def _robot(v: Any) -> str | None:
    return None if isinstance(v, str) and v else "expected a robot profile name or .toml path"


def _axes() -> dict[str, Callable[[Any], str | None]]:

    # the mission options' own rules (missions.options.option_problem), as the command line and the web API
    # apply them; the campaign's own axes (fault_scale, robot, obstacles) and SimConfig's choices beside them
    def own(key: str) -> Callable[[Any], str | None]:
        return lambda v: option_problem(key, v)

    return {
        "k_r": own("k_r"),
        "weights": own("weights"),
        "faults": own("faults"),
        "fault_scale": number_in(0.0, 1e3),
        "mode": one_of(MODES),
        "line_law": one_of(LINE_LAWS),
        "offset": one_of(OFFSET_SOURCES),
        "recovery": _flag,
        "close_rotations": _flag,
        "precision": own("precision"),
        "corners": own("corners"),
        "tau_m": own("tau_m"),
        "spacing_m": own("spacing_m"),
        "max_turn_deg": own("max_turn_deg"),
        "obstacles": _obstacles,
        "robot": _robot,
        "back_off": own("back_off"),
    }  # in the order of AXES


#: Grid axes and the check of one value; every other key of ``[grid]`` is an error.
AXES = tuple(_axes())
#: axes whose values are numbers: read as floats, so 5 and 5.0 are one value and a column has one type
NUMBER_AXES = ("k_r", "fault_scale", "tau_m", "spacing_m", "max_turn_deg")
#: the largest grid [cells] and campaign [runs] accepted (a 10⁶-cell grid takes days to run already)
MAX_CELLS, MAX_RUNS = 1_000_000, 100_000_000
_TOP = ("name", "seeds", "missions", "fleets", "grid")


@dataclass(frozen=True)
class Campaign:
    """A checked campaign: its missions, the grid's cells (axis → value, in file order) and the seeds."""

    name: str
    source: Path | None
    missions: tuple[Mission, ...]
    axes: tuple[str, ...]
    cells: tuple[dict[str, Any], ...]
    seeds: tuple[int, ...]
    canonical: str
    #: what the runs read besides the file: each map's and robot profile's content hash, by reference
    inputs: tuple[tuple[str, str], ...] = ()
    #: a fleet campaign's shifts (:mod:`.fleets`); such a campaign has no missions
    fleets: tuple = ()

    @property
    def cases(self) -> tuple:
        """What each batch runs: the missions, or a fleet campaign's shifts."""
        return self.fleets or self.missions

    @property
    def runs(self) -> int:
        return len(self.cases) * len(self.cells) * len(self.seeds)

    def digest(self) -> str:
        """A hash of what the campaign runs (not of its file's layout or comments)."""
        return hashlib.sha256(self.canonical.encode()).hexdigest()[:16]


def _unknown(where: str, key: str, known: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(key, known, n=3, cutoff=0.6)
    return f"{where}: unknown key {key!r}" + (
        f" (did you mean {', '.join(close)}?)" if close else f" (known: {', '.join(known)})"
    )


def _seeds(v: Any, problems: list[str]) -> tuple[int, ...]:
    if isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 1_000_000:
        return tuple(range(1, v + 1))
    if (
        isinstance(v, list)
        and v
        and all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**63 for s in v)
        and len(set(v)) == len(v)
    ):
        return tuple(v)
    problems.append(f"seeds: expected a count from 1 to 1000000 or a list of distinct whole numbers ≥ 0 [got {v!r}]")
    return ()


def _missions(v: Any, base: Path | None, problems: list[str]) -> tuple[Mission, ...]:

    if not isinstance(v, list) or not v or not all(isinstance(x, dict) for x in v):
        problems.append(f"missions: expected one or more [[missions]] tables [got {v!r}]")
        return ()
    out = []
    for i, t in enumerate(v, 1):
        where = f"missions[{i}]"
        for k in t:
            if k not in ("map", "start", "goal", "tour"):
                problems.append(_unknown(where, k, ("map", "start", "goal", "tour")))
        got = case_map(t, where, base, problems)
        if got is None:
            continue
        ref, m = got
        tour = t.get("tour")
        if tour is not None and ("start" in t or "goal" in t):
            problems.append(f"{where}: give either start and goal (a transport) or tour (an inspection), not both")
            continue
        nodes = {n.name for n in m.nodes}
        if tour is not None:
            if not isinstance(tour, list) or len(tour) < 2 or not all(isinstance(n, str) for n in tour):
                problems.append(f"{where}.tour: expected a list of two or more node names [got {tour!r}]")
                continue
            bad = [n for n in tour if n not in nodes]
            if bad:
                problems.append(f"{where}.tour: {', '.join(map(repr, bad))} not on map {m.name!r}")
                continue
            out.append(Mission(ref, tour[0], tour[-1], tuple(tour)))
            continue
        ok = True
        for key in ("start", "goal"):
            n = t.get(key)
            if not isinstance(n, str) or n not in nodes:
                close = difflib.get_close_matches(str(n), sorted(nodes), n=3)
                problems.append(
                    f"{where}.{key}: node {n!r} is not on map {m.name!r}"
                    + (f" (close: {', '.join(close)})" if close else "")
                )
                ok = False
        if ok:
            out.append(Mission(ref, t["start"], t["goal"]))
    return tuple(out)


def _grid(
    v: Any, problems: list[str], checks: dict[str, Callable[[Any], str | None]] | None = None
) -> tuple[tuple[str, ...], tuple[dict[str, Any], ...]]:
    if v is None:
        return (), ({},)
    if not isinstance(v, dict):
        problems.append(f"grid: expected a table of option → list of values [got {v!r}]")
        return (), ()
    checks = checks or _axes()
    axes, values = [], []
    for k, vals in v.items():
        if k not in checks:
            problems.append(_unknown("grid", k, tuple(checks)))
            continue
        if not isinstance(vals, list) or not vals:
            problems.append(f"grid.{k}: expected a list of one or more values [got {vals!r}]")
            continue
        for j, x in enumerate(vals):
            err = checks[k](x)
            if err:
                problems.append(f"grid.{k}[{j + 1}]: {err} [got {shown(x)}]")
        vals = [_plain_value(k, x) for x in vals]
        if len({json.dumps(x) for x in vals}) != len(vals):
            problems.append(f"grid.{k}: a value is repeated [got {vals!r}]")
        axes.append(k)
        values.append(vals)
    size = math.prod(len(v) for v in values)
    if size > MAX_CELLS:
        problems.append(
            f"grid: {size:,} cells (the product of the axes' lengths) is over the limit of "
            f"{MAX_CELLS:,}; split the campaign"
        )
        return tuple(axes), ()
    cells = tuple(dict(zip(axes, combo)) for combo in itertools.product(*values))
    return tuple(axes), cells


def _plain_value(axis: str, v: Any) -> Any:
    """One grid value as the runs use it: numbers as floats (``5`` and ``5.0`` are one value)."""
    if axis in NUMBER_AXES and isinstance(v, int) and not isinstance(v, bool):
        return float(v)
    if axis == "weights" and isinstance(v, list):
        return [float(x) if isinstance(x, int) and not isinstance(x, bool) else x for x in v]
    return v


def _cross_check(missions: tuple[Mission, ...], grid: dict[str, Any], problems: list[str]) -> dict[str, str]:
    """What only the maps and profiles can tell: obstacle edges on every mission's map, robot profiles.
    Returns the content hash of each map and profile the runs read (``map:REF``, ``robot:NAME``)."""
    from ..missions import parse_obstacles

    inputs = {f"map:{m.map}": load_map(m.map).fingerprint for m in missions}
    for j, specs in enumerate(grid.get("obstacles", [])):
        for i, mission in enumerate(missions, 1):
            try:
                parse_obstacles(load_map(mission.map), specs)
            except TopotrackError as err:
                problems.append(f"grid.obstacles[{j + 1}] on missions[{i}]: {err}")
    for j, name in enumerate(grid.get("robot", [DEFAULT_PROFILE])):
        try:
            inputs[f"robot:{name}"] = hashlib.sha256(repr(load_profile(name)).encode()).hexdigest()[:16]
        except (TopotrackError, OSError) as err:
            problems.append(f"grid.robot[{j + 1}]: {err}")
    return inputs


def parse_campaign(doc: dict[str, Any], source: Path | None = None) -> Campaign:
    """Check a parsed campaign; raises :class:`CampaignError` listing every problem."""
    problems: list[str] = []
    for k in doc:
        if k not in _TOP:
            problems.append(_unknown("campaign", k, _TOP))
    name = doc.get("name", source.stem if source else "campaign")
    if not isinstance(name, str) or not name:
        problems.append(f"name: expected a non-empty string [got {name!r}]")
    seeds = _seeds(doc.get("seeds", 1), problems)
    base = source.parent if source is not None else None
    fleets: tuple = ()
    if "fleets" in doc:
        if "missions" in doc:
            problems.append("a campaign runs [[missions]] or [[fleets]], not both: split it in two files")
        fleets = fleet_cases(doc.get("fleets"), base, problems)
        missions: tuple[Mission, ...] = ()
        axes, cells = _grid(doc.get("grid"), problems, fleet_checks())
    else:
        missions = _missions(doc.get("missions"), base, problems)
        axes, cells = _grid(doc.get("grid"), problems)
    cases = fleets or missions
    if len(cases) * len(cells) * len(seeds) > MAX_RUNS:
        problems.append(
            f"{len(cases) * len(cells) * len(seeds):,} runs (missions × cells × seeds) is over the "
            f"limit of {MAX_RUNS:,}; split the campaign"
        )
    inputs: dict[str, str] = {}
    if not problems:
        inputs = (
            _cross_check(missions, doc.get("grid") or {}, problems)
            if not fleets
            else {f"map:{f.map}": _fingerprint(f.map) for f in fleets}
        )
    if problems:
        where = f"campaign {source}" if source else "campaign"
        raise CampaignError(f"{where}: {len(problems)} problem(s):\n  " + "\n  ".join(problems))
    what = {
        "missions": [m.__dict__ for m in missions],
        "axes": list(axes),
        "cells": list(cells),
        "seeds": list(seeds),
        "inputs": inputs,
    }
    if fleets:
        what["fleets"] = [f.__dict__ for f in fleets]
    canonical = json.dumps(what, sort_keys=True, default=list)
    return Campaign(str(name), source, missions, axes, cells, seeds, canonical, tuple(sorted(inputs.items())), fleets)


def _fingerprint(ref: str) -> str:

    return load_map(ref).fingerprint


def load_campaign(path: str | Path) -> Campaign:
    """Read and check a campaign TOML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise CampaignError(f"campaign {path}: cannot be read ({err})") from None
    try:
        doc = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as err:
        raise CampaignError(f"campaign {path}: not valid TOML ({err})") from None
    except ValueError as err:  # Python reads no integer of over 4 300 digits
        raise CampaignError(f"campaign {path}: holds a number too long to read ({str(err)[:60]}...)") from None
    return parse_campaign(doc, path)
