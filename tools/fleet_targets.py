"""Measure the fleet issue's targets: seeded shifts over robots, policies, maps and faults.

    .venv/bin/python tools/fleet_targets.py --out /tmp/fleet.jsonl > /tmp/fleet.md
    .venv/bin/python tools/fleet_targets.py --out /tmp/fleet.jsonl --quick   # 2 seeds, 1 h: a look

Every run is one ``topotrack fleet`` shift (the library call behind it) with jobs drawn at the
command's default rate (60 per robot and hour: more than the fleet carries). One JSON line per
run goes to ``--out`` (written whole at the end); a Markdown summary goes to stdout. Runs are spread
over two processes; each run is single-threaded, so its ``wall_s`` is one core's.

Seeds 0…9 (the fleet was developed on seeds 1001–1003, 5, 7 and 11).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def _one(case: dict) -> dict:
    from topotrack.fleet.jobs import generate_jobs
    from topotrack.fleet.options import JOBS_PER_ROBOT_HOUR, FleetOptions
    from topotrack.fleet.runner import run_fleet
    from topotrack.maps import load_map

    m = load_map(case["map"])
    kw = {k: v for k, v in case.items() if k not in ("map", "group")}
    o = FleetOptions(**kw)
    jobs = generate_jobs(m, JOBS_PER_ROBOT_HOUR * o.robots, o.hours, o.seed)
    d = run_fleet(m, o, jobs).to_dict()
    d.pop("collision_events")
    d["group"] = case["group"]
    d["per_robot_jobs"] = [r["jobs_done"] for r in d.pop("per_robot")]
    return d


def cases(quick: bool) -> list[dict]:
    seeds = range(2) if quick else range(10)
    long_h = 1.0 if quick else 8.0
    out = []
    for s in seeds:
        for k in range(1, 9):
            base = {"map": "factory", "robots": k, "seed": s}
            out.append(base | {"group": "reservations", "hours": long_h})
            out.append(base | {"group": "reservations, one severe", "hours": long_h, "faulty_robot": k - 1})
            out.append(base | {"group": "reservations, delays 10/h", "hours": long_h, "delays_per_h": 10.0})
            out.append(base | {"group": "none", "hours": 1.0, "traffic": "none"})
            out.append(base | {"group": "node-locks", "hours": 1.0, "traffic": "node-locks"})
            if k >= 2:
                out.append(base | {"group": "reservations, ν off", "hours": long_h, "nu": False})
        for k in range(1, 5):
            for name in ("office", "piping"):
                out.append({"map": name, "robots": k, "seed": s, "group": f"{name} reservations", "hours": long_h})
            out.append({"map": "factory", "robots": k, "seed": s, "group": "dynamic", "hours": 1.0,
                        "mode": "dynamic"})
    return out


def summary(rows: list[dict]) -> str:
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["group"], r["map"], r["robots"]), []).append(r)
    lines = ["| runs | map | K | h | jobs/h mean (min–max) | collisions | deadlocks found / resolved / unresolved "
             "| wait mean / p95 / max [s] | wall s mean (max) | traffic share |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (g, name, k), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2])):
        jph = np.array([r["jobs_per_hour"] for r in rs])
        lines.append(
            f"| {g} ×{len(rs)} | {name} | {k} | {rs[0]['hours']:g} | {jph.mean():.1f} ({jph.min():.0f}–{jph.max():.0f}) "
            f"| {sum(r['collisions'] for r in rs)} | {sum(r['deadlocks_detected'] for r in rs)} / "
            f"{sum(r['deadlocks_resolved'] for r in rs)} / {sum(r['deadlocks_unresolved'] for r in rs)} "
            f"| {np.mean([r['wait_s_mean'] for r in rs]):.1f} / {np.mean([r['wait_s_p95'] for r in rs]):.1f} / "
            f"{max(r['wait_s_max'] for r in rs):.0f} | {np.mean([r['wall_s'] for r in rs]):.1f} "
            f"({max(r['wall_s'] for r in rs):.1f}) | {np.mean([r['traffic_share'] for r in rs]):.2f} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="JSON lines, one per run")
    ap.add_argument("--quick", action="store_true", help="2 seeds and 1-hour shifts")
    ap.add_argument("--only", default=None, help="run only the groups whose name contains this")
    a = ap.parse_args()
    todo = [c for c in cases(a.quick) if a.only is None or a.only in c["group"]]
    todo.sort(key=lambda c: -c["robots"] * c["hours"])  # the long runs first: the two processes end together
    rows = []
    with ProcessPoolExecutor(2) as pool:
        for i, d in enumerate(pool.map(_one, todo)):
            rows.append(d)
            print(f"{i + 1}/{len(todo)} {d['group']} {d['map']} K={d['robots']} seed={d['seed']}: "
                  f"{d['jobs_per_hour']} jobs/h, {d['collisions']} collisions, {d['wall_s']} s", file=sys.stderr)
    fd, tmp = tempfile.mkstemp(dir=a.out.parent, prefix=".fleet-")
    with os.fdopen(fd, "w") as f:
        f.writelines(json.dumps(r) + "\n" for r in rows)
    os.replace(tmp, a.out)
    print(summary(rows))


if __name__ == "__main__":
    main()
