"""Fleet campaigns: ``[[fleets]]`` shifts × a grid of fleet options × seeds, one table row per shift.

```toml
name = "fleet-knee"
seeds = 10
[[fleets]]
map = "factory"
hours = 1
[grid]
robots = [1, 2, 3, 4, 5, 6, 7, 8]
traffic = ["node-locks", "reservations"]
nu = ["on", "off"]
job_rate = [240]         # jobs per hour, as --job-rate (default 60 per robot: more than a robot carries)
```

Grid axes: ``robots``, ``traffic``, ``nu``, ``job_rate``, ``faults``, ``mode``, ``delays`` (random
stops per robot and hour). A campaign holds missions or fleets, not both. A batch is one fleet ×
one cell × every seed, each seed one shift (:func:`~topotrack.fleet.runner.run_fleet`); its rows
carry the ``topotrack fleet --json`` figures as columns. The summary adds, per traffic policy and
the other axes, the **knee**: the K past which one robot more adds less than 10 % to the jobs per
hour (:func:`~topotrack.experiments.fleet_flow.knee`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import TopotrackError
from ..fleet.jobs import generate_jobs
from ..fleet.options import JOBS_PER_ROBOT_HOUR, FleetOptions
from ..fleet.traffic import POLICIES
from ..missions.options import number_in, one_of
from ..simulation.params import FAULTS, MODES
from .cases import case_map, map_label

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = [
    "FleetCase",
    "FLEET_AXES",
    "FLEET_FIGURES",
    "fleet_cases",
    "fleet_checks",
    "run_fleet_batch",
    "fleet_groups",
    "fleet_summary_lines",
]

#: the fleet figures each row carries (the ``topotrack fleet --json`` keys)
FLEET_FIGURES = (
    "jobs_released",
    "jobs_done",
    "jobs_per_hour",
    "collisions",
    "deadlocks_detected",
    "deadlocks_resolved",
    "deadlocks_unresolved",
    "wait_s_mean",
    "wait_s_p95",
    "wait_s_max",
    "distance_m",
    "wall_s",
)
_KEYS = ("map", "hours", "homes")


@dataclass(frozen=True)
class FleetCase:
    """A shift of ``hours`` on ``map`` (a built-in name or a path), robots parked at ``homes`` or spread."""

    map: str
    hours: float
    homes: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        return f"{map_label(self.map)}:fleet:{self.hours:g}h"

    # the batch runner and the table take a campaign's cases alike: a fleet has no tour
    tour: tuple[str, ...] = ()


def fleet_checks():
    """Grid axis → the check of one value (``None`` when it is good)."""

    def robots(v: Any) -> str | None:
        return (
            None
            if isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 64
            else "expected a whole number of robots from 1 to 64"
        )

    return {
        "robots": robots,
        "traffic": one_of(POLICIES),
        "nu": one_of(("on", "off")),
        "job_rate": number_in(0.0, 1e4, lo_open=True),
        "faults": one_of(tuple(FAULTS)),
        "mode": one_of(MODES),
        "delays": number_in(0.0, 1e4),
    }


#: Fleet grid axes, in the order of the table's columns.
FLEET_AXES = ("robots", "traffic", "nu", "job_rate", "faults", "mode", "delays")


def fleet_cases(v: Any, base: Path | None, problems: list[str]) -> tuple[FleetCase, ...]:
    """The ``[[fleets]]`` tables checked: a map that loads, a shift length, homes on it."""
    if not isinstance(v, list) or not v or not all(isinstance(x, dict) for x in v):
        problems.append(f"fleets: expected one or more [[fleets]] tables [got {v!r}]")
        return ()
    out = []
    for i, t in enumerate(v, 1):
        where = f"fleets[{i}]"
        for k in t:
            if k not in _KEYS:
                problems.append(f"{where}: unknown key {k!r} (known: {', '.join(_KEYS)})")
        got = case_map(t, where, base, problems)
        if got is None:
            continue
        ref, m = got
        hours = t.get("hours", 1.0)
        if isinstance(hours, bool) or not isinstance(hours, (int, float)) or not (0 < hours <= 168):
            problems.append(f"{where}.hours: expected a shift length in (0, 168] h [got {hours!r}]")
            continue
        homes = t.get("homes", [])
        if not isinstance(homes, list) or not all(isinstance(h, str) and m.has_node(h) for h in homes):
            problems.append(f"{where}.homes: expected a list of node names of map {m.name!r} [got {homes!r}]")
            continue
        out.append(FleetCase(ref, float(hours), tuple(homes)))
    return tuple(out)


def run_fleet_batch(b: Any, load_map: Any) -> list[dict[str, Any]]:
    """One fleet × one grid cell × every seed: a row per shift, the fleet's figures as columns
    (``load_map``: the worker's map reader, which keeps each map once)."""
    from ..fleet.runner import run_fleet

    f, cell = b.mission, b.cell
    m = load_map(f.map)
    k = int(cell.get("robots", 4))
    rate = float(cell.get("job_rate", JOBS_PER_ROBOT_HOUR * k))  # jobs per hour, the fleet's
    if f.homes and len(f.homes) < k:
        raise TopotrackError(f"fleet {f.label}: {len(f.homes)} homes for {k} robots")
    rows = []
    for seed in b.seeds:
        o = FleetOptions(
            robots=k,
            hours=f.hours,
            seed=int(seed),
            traffic=cell.get("traffic", "reservations"),
            nu=cell.get("nu", "on") == "on",
            mode=cell.get("mode", "kinematic"),
            faults=cell.get("faults", "light"),
            delays_per_h=float(cell.get("delays", 0.0)),
            homes=tuple(f.homes[:k]) or None,
        )
        d = run_fleet(m, o, generate_jobs(m, rate, f.hours, int(seed))).to_dict()
        # the cell's rate as given, or the default named: a derived number would make each K a cell of its own
        given = float(cell["job_rate"]) if "job_rate" in cell else f"{JOBS_PER_ROBOT_HOUR:g} per robot"
        rows.append(
            {
                "fleet": f.label,
                "map": m.name,
                "hours": f.hours,
                "robots": k,
                "traffic": o.traffic,
                "nu": d["nu"],
                "job_rate": given,
                "jobs_per_hour_asked": rate,
                "faults": o.faults,
                "mode": o.mode,
                "delays": o.delays_per_h,
                "seed": int(seed),
                **{key: d[key] for key in FLEET_FIGURES},
                "mission_index": b.mission_index,
                "cell_index": b.cell_index,
            }
        )
    return rows


def fleet_groups(t: dict[str, list]) -> list[dict[str, Any]]:
    """Per fleet × cell (a table read as columns): runs, jobs per hour (mean, min, max), collisions and
    unresolved deadlocks (sums), mean wait; then the knee per fleet and the cell's other axes."""
    from ..experiments.fleet_flow import knee

    groups: dict[tuple, dict[str, Any]] = {}
    for i in range(len(t["seed"])):
        g = groups.setdefault(
            (t["mission_index"][i], t["cell_index"][i]),
            {**{k: t[k][i] for k in ("fleet", *FLEET_AXES)}, "jph": [], "coll": 0, "unres": 0, "wait": []},
        )
        g["jph"].append(float(t["jobs_per_hour"][i]))
        g["coll"] += int(t["collisions"][i])
        g["unres"] += int(t["deadlocks_unresolved"][i])
        g["wait"].append(float(t["wait_s_mean"][i]))
    out = []
    for _, g in sorted(groups.items()):
        j = np.asarray(g.pop("jph"))
        out.append(
            g
            | {
                "runs": len(j),
                "jobs_per_hour_mean": float(j.mean()),
                "jobs_per_hour_min": float(j.min()),
                "jobs_per_hour_max": float(j.max()),
                "collisions": g.pop("coll"),
                "deadlocks_unresolved": g.pop("unres"),
                "wait_s_mean": float(np.mean(g.pop("wait"))),
            }
        )
    lines: dict[tuple, list[dict[str, Any]]] = {}
    for g in out:
        lines.setdefault(tuple(g[k] for k in ("fleet", *FLEET_AXES) if k != "robots"), []).append(g)
    for gs in lines.values():
        gs.sort(key=lambda g: g["robots"])
        k = knee([g["robots"] for g in gs], [g["jobs_per_hour_mean"] for g in gs]) if len(gs) > 1 else None
        for g in gs:
            g["knee"] = k
    return out


def fleet_summary_lines(groups: list[dict[str, Any]]) -> list[str]:
    """The summary table of a fleet campaign (Markdown lines)."""
    head = [
        "fleet",
        *FLEET_AXES,
        "runs",
        "jobs/h mean",
        "min",
        "max",
        "collisions",
        "unresolved deadlocks",
        "wait mean [s]",
        "knee K",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for g in groups:
        cells = [
            g["fleet"],
            *(f"{g[a]:g}" if isinstance(g[a], float) else str(g[a]) for a in FLEET_AXES),
            str(g["runs"]),
            f"{g['jobs_per_hour_mean']:.1f}",
            f"{g['jobs_per_hour_min']:.1f}",
            f"{g['jobs_per_hour_max']:.1f}",
            str(g["collisions"]),
            str(g["deadlocks_unresolved"]),
            f"{g['wait_s_mean']:.1f}",
            "—" if g["knee"] is None else str(g["knee"]),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines
