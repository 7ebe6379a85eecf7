"""A campaign's runs in batches, and the one table row each run gives.

A *batch* is one mission × one grid cell × every seed: the missions engine drives all its robots
together, one compiled ``simulate`` call per leg. A batch is the unit of work a backend ships and
of what is written to disk, so a batch either is in the results or is run again.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

from ..execution.weights import SchemaWeights
from ..maps.io import load_map
from ..missions import MISSION_SIM, MissionOptions
from ..robot import load_profile
from ..simulation.params import FAULTS
from .campaign import Campaign, Mission
from .fleets import FleetCase, run_fleet_batch

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["COLUMNS", "RUN_FIGURES", "Batch", "batches", "part_key", "mission_options", "run_batch"]

#: The table's columns, in order (grid axes beyond these follow, then the batch's indices).
COLUMNS = (
    "mission",
    "map",
    "k_r",
    "w_goal",
    "w_line",
    "faults",
    "mode",
    "seed",
    "reached",
    "outcome",
    "on_line",
    "max_error_m",
    "rms_error_m",
    "time_s",
    "distance_m",
    "replans",
    "event",
)
#: The columns that differ run by run within one cell (the rest name the mission and the cell).
RUN_FIGURES = (
    "seed",
    "reached",
    "outcome",
    "on_line",
    "max_error_m",
    "rms_error_m",
    "eq41_error_m",
    "lateral_rms_m",
    "time_s",
    "distance_m",
    "replans",
    "event",
    "mission_index",
    "cell_index",
)
#: Axes that have a column of their own in COLUMNS (weights as w_goal, w_line).
_IN_COLUMNS = ("k_r", "weights", "faults", "mode")


@dataclass(frozen=True)
class Batch:
    """Mission ``mission_index`` × grid cell ``cell_index`` × ``seeds``; ``key`` names its part on disk:
    ``base`` (what is run: the mission, the cell's values and the inputs' hashes — not where they stand in
    the campaign) and the seeds. A part is reused by any campaign that runs the same ``base`` on its seeds.
    (A fleet campaign's batch has a :class:`~.fleets.FleetCase` for ``mission``.)"""

    key: str
    mission_index: int
    cell_index: int
    mission: Mission
    cell: dict[str, Any]
    seeds: tuple[int, ...]
    axes: tuple[str, ...]
    base: str = ""

    def with_seeds(self, seeds: tuple[int, ...]) -> Batch:
        """The same runs on ``seeds`` only (those no part holds yet)."""
        return replace(self, seeds=seeds, key=part_key(self.base, seeds))


def part_key(base: str, seeds: tuple[int, ...]) -> str:
    """A part's file name: its runs' ``base`` and a hash of its seeds."""
    return f"{base}-s{hashlib.sha256(json.dumps(list(seeds)).encode()).hexdigest()[:8]}"


def batches(c: Campaign) -> list[Batch]:
    """Every batch of the campaign, missions outer, cells inner (the table's order)."""
    out = []
    for i, m in enumerate(c.cases):
        for j, cell in enumerate(c.cells):
            # the inputs' hashes too: a part made on an edited map or profile is never taken for this batch
            ident = json.dumps(
                {"mission": m.__dict__, "cell": cell, "inputs": dict(c.inputs)}, sort_keys=True, default=list
            )
            base = "b" + hashlib.sha256(ident.encode()).hexdigest()[:16]
            out.append(Batch(part_key(base, c.seeds), i, j, m, dict(cell), c.seeds, c.axes, base))
    return out


def mission_options(cell: dict[str, Any]):
    """The mission options, robot profile and obstacle specs of one grid cell (missions' defaults elsewhere)."""

    d = MissionOptions()
    faults: Any = cell.get("faults", d.faults)
    if "fault_scale" in cell:
        faults = FAULTS[str(faults)].scaled(float(cell["fault_scale"]))
    sim = replace(
        MISSION_SIM,
        record_every_s=None,  # the table needs no time series
        **{k: cell[a] for a, k in (("mode", "mode"), ("offset", "offset_source")) if a in cell},
    ).with_controller(**{k: cell[k] for k in ("line_law", "recovery", "close_rotations") if k in cell})
    kw = {k: cell[k] for k in ("precision", "corners", "tau_m", "spacing_m", "max_turn_deg", "back_off") if k in cell}
    if "k_r" in cell:
        kw["k_r"] = float(cell["k_r"])
    if "weights" in cell:
        kw["weights"] = SchemaWeights.free_path(float(cell["weights"][0]), float(cell["weights"][1]))
    opts = replace(d, sim=sim, faults=faults, **kw)
    return opts, load_profile(cell["robot"]) if "robot" in cell else None, list(cell.get("obstacles", []))


@lru_cache(maxsize=16)
def _map(ref: str):
    """A worker's maps, read once: the same map object also keeps its painted track's cache."""

    return load_map(ref)


def run_batch(b: Batch) -> list[dict[str, Any]]:
    """Run one batch; returns its rows (one per seed, in seed order)."""
    from ..missions import parse_obstacles, run_inspection, run_transport

    if isinstance(b.mission, FleetCase):
        return run_fleet_batch(b, _map)
    m = _map(b.mission.map)
    opts, profile, obstacle_specs = mission_options(b.cell)
    obstacles = parse_obstacles(m, obstacle_specs)
    if b.mission.tour:
        results = run_inspection(
            m, b.mission.tour, seeds=list(b.seeds), obstacles=obstacles, options=opts, profile=profile
        )
    else:
        results = run_transport(
            m, b.mission.start, b.mission.goal, seeds=list(b.seeds), obstacles=obstacles, options=opts, profile=profile
        )
    fixed = {
        "mission": b.mission.label,
        "map": m.name,
        "k_r": opts.k_r,
        "w_goal": opts.weights.free.goal,
        "w_line": opts.weights.free.line,
        "faults": str(b.cell.get("faults", opts.faults)),
        "mode": opts.sim.mode,
    }
    extra = {
        a: (json.dumps(b.cell[a]) if isinstance(b.cell[a], list) else b.cell[a]) for a in b.axes if a not in _IN_COLUMNS
    }
    # reached "on the line": never further from it than half its width (the thesis' "left the track")
    half_width_m = (profile or load_profile()).line_width_m / 2
    rows = []
    for r in results:
        d = r.to_dict()
        # why it ended: arrived, or the event the escalation could not get past (timeout, lost, stalled, …)
        ended = "arrived" if d["reached"] else (r.events[-1]["event"] if r.events else d["outcome"])
        rows.append(
            fixed
            | {
                "seed": r.seed,
                "reached": d["reached"],
                "outcome": d["outcome"],
                "event": ended,
                "on_line": bool(d["reached"] and d["max_error_m"] <= half_width_m),
                "max_error_m": d["max_error_m"],
                "rms_error_m": d["rms_error_m"],
                "eq41_error_m": d["eq41_error_m"],
                "lateral_rms_m": d["lateral_rms_m"],
                "time_s": d["time_s"],
                "distance_m": d["distance_m"],
                "replans": d["replans"],
                "line_half_width_m": half_width_m,
            }
            | extra
            | {"mission_index": b.mission_index, "cell_index": b.cell_index}
        )
    return rows
