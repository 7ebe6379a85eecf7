"""Measure the fleet issue's targets: seeded shifts over robots, policies, maps and faults.

    .venv/bin/python tools/fleet_targets.py --out /tmp/fleet.jsonl --md bench/FLEET.md   # about an hour
    .venv/bin/python tools/fleet_targets.py --out /tmp/fleet.jsonl --quick   # 2 seeds, 1 h: a look
    .venv/bin/python tools/fleet_targets.py --out /tmp/fleet.jsonl --summarise --md bench/FLEET.md

Every run is one ``topotrack fleet`` shift (the library call behind it) with jobs drawn at the
command's default rate (60 per robot and hour: more than the fleet carries). One JSON line per
run goes to ``--out`` (written whole at the end); a Markdown summary goes to stdout. Runs are spread
over two processes; each run is single-threaded, so its ``wall_s`` is one core's.

Seeds 10…19 (the fleet was developed on seeds 0–4, 5, 7, 11 and 1001–1003).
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
    """One shift, or the error it raised (a failing case is reported, the others go on)."""
    import traceback

    try:
        return _shift(case)
    except Exception as err:  # the table names the case that failed, with its traceback's last lines
        return {**case, "error": f"{type(err).__name__}: {err}", "trace": traceback.format_exc()[-1500:]}


def _shift(case: dict) -> dict:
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
    seeds = range(10, 12) if quick else range(10, 20)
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
            out.append({"map": "factory", "robots": k, "seed": s, "group": "dynamic", "hours": 1.0, "mode": "dynamic"})
    return out


def summary(rows: list[dict]) -> str:
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["group"], r["map"], r["robots"]), []).append(r)
    lines = [
        "| runs | map | K | h | jobs/h mean (min–max) | collisions | deadlocks found / resolved / unresolved "
        "| wait mean / p95 / max [s] | wall s mean (max) | traffic share |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (g, name, k), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2])):
        jph = np.array([r["jobs_per_hour"] for r in rs])
        lines.append(
            f"| {g} ×{len(rs)} | {name} | {k} | {rs[0]['hours']:g} | {jph.mean():.1f} "
            f"({jph.min():.0f}–{jph.max():.0f}) "
            f"| {sum(r['collisions'] for r in rs)} | {sum(r['deadlocks_detected'] for r in rs)} / "
            f"{sum(r['deadlocks_resolved'] for r in rs)} / {sum(r['deadlocks_unresolved'] for r in rs)} "
            f"| {np.mean([r['wait_s_mean'] for r in rs]):.1f} / {np.mean([r['wait_s_p95'] for r in rs]):.1f} / "
            f"{max(r['wait_s_max'] for r in rs):.0f} | {np.mean([r['wall_s'] for r in rs]):.1f} "
            f"({max(r['wall_s'] for r in rs):.1f}) | {np.mean([r['traffic_share'] for r in rs]):.2f} |"
        )
    return "\n".join(lines) + "\n" + _nu(rows)


def _nu(rows: list[dict]) -> str:
    """ν on against off, paired by seed, per K (the 8-hour factory shifts): the reproduce rule."""
    from topotrack.experiments.verdicts import better

    on = {(r["robots"], r["seed"]): r for r in rows if r["group"] == "reservations" and r["map"] == "factory"}
    off = {(r["robots"], r["seed"]): r for r in rows if r["group"] == "reservations, ν off"}
    ks = sorted({k for k, _ in off})
    if not ks:
        return ""
    out = [
        "",
        "ν on against ν off (reservations, factory, the same seeds and jobs; one-sided paired Wilcoxon "
        "signed-rank over seeds that ν on carries more jobs per hour):",
        "",
        "| K | seeds | jobs/h ν on | ν off | p (on > off) | mean wait ν on [s] | ν off | cycles of waits ν "
        "on | ν off |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k in ks:
        seeds = sorted(s for kk, s in off if kk == k and (kk, s) in on)
        a = [on[(k, s)]["jobs_per_hour"] for s in seeds]
        b = [off[(k, s)]["jobs_per_hour"] for s in seeds]
        out.append(
            f"| {k} | {len(seeds)} | {np.mean(a):.1f} | {np.mean(b):.1f} | {better(a, b):.3g} | "
            f"{np.mean([on[(k, s)]['wait_s_mean'] for s in seeds]):.1f} | "
            f"{np.mean([off[(k, s)]['wait_s_mean'] for s in seeds]):.1f} | "
            f"{sum(on[(k, s)]['deadlocks_detected'] for s in seeds)} | "
            f"{sum(off[(k, s)]['deadlocks_detected'] for s in seeds)} |"
        )
    return "\n".join(out) + "\n"


def _write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}-")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def markdown(rows: list[dict], command: str, failed: list[dict] = ()) -> str:
    """bench/FLEET.md: where the figures come from, then the table."""
    import platform
    import subprocess
    import time

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    head = [
        "# Fleet targets",
        "",
        f"Written by `{command}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit {commit}, "
        f"{platform.machine()} with {os.cpu_count()} CPUs (two runs at a time, each on one core: `wall s` "
        "is one core's). Jobs drawn at 60 per robot and hour (more than the fleet carries); kinematic mode "
        "and light faults unless the group says otherwise; seeds 10–19 (the fleet was developed on others). "
        "Collisions and deadlocks are sums over the group's runs; waits are means over its runs of each "
        "run's mean and p95 wait, and the largest wait of any.",
        "",
    ]
    if failed:
        head += [
            f"**{len(failed)} runs failed** (not in the table): "
            + "; ".join(f"{r['group']} {r['map']} K={r['robots']} seed {r['seed']}: {r['error']}" for r in failed),
            "",
        ]
    return "\n".join(head) + "\n" + summary(rows) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="JSON lines, one per run (read, with --summarise)")
    ap.add_argument("--quick", action="store_true", help="2 seeds and 1-hour shifts")
    ap.add_argument("--only", default=None, help="run only the groups whose name contains this")
    ap.add_argument("--md", type=Path, default=None, help="also write the summary as this Markdown file")
    ap.add_argument("--summarise", action="store_true", help="run nothing: summarise the runs in --out")
    a = ap.parse_args()
    if a.summarise:
        rows = [json.loads(line) for line in a.out.read_text().splitlines() if line.strip()]
        failed = [r for r in rows if "error" in r]
        rows = [r for r in rows if "error" not in r]
        for r in failed:
            print(f"FAILED {r['group']} {r['map']} K={r['robots']} seed={r['seed']}: {r['error']}", file=sys.stderr)
        if a.md:
            _write(a.md, markdown(rows, "tools/fleet_targets.py --out FLEET.jsonl", failed))
        print(summary(rows))
        return
    todo = [c for c in cases(a.quick) if a.only is None or a.only in c["group"]]
    todo.sort(key=lambda c: -c["robots"] * c["hours"])  # the long runs first: the two processes end together
    rows = []
    partial = a.out.with_name(a.out.name + ".partial")  # each run's line as it ends: a crash loses nothing
    with ProcessPoolExecutor(2) as pool, open(partial, "w") as log:
        for i, d in enumerate(pool.map(_one, todo)):
            log.write(json.dumps(d) + "\n")
            log.flush()
            if "error" in d:
                print(
                    f"{i + 1}/{len(todo)} {d['group']} {d['map']} K={d['robots']} seed={d['seed']}: FAILED "
                    f"{d['error']}\n{d['trace']}",
                    file=sys.stderr,
                )
                continue
            rows.append(d)
            print(
                f"{i + 1}/{len(todo)} {d['group']} {d['map']} K={d['robots']} seed={d['seed']}: "
                f"{d['jobs_per_hour']} jobs/h, {d['collisions']} collisions, {d['wall_s']} s",
                file=sys.stderr,
            )
    _write(a.out, partial.read_text())
    partial.unlink()
    failed = [json.loads(line) for line in a.out.read_text().splitlines() if '"error"' in line]
    if a.md:
        _write(a.md, markdown(rows, "tools/fleet_targets.py --out FLEET.jsonl --md bench/FLEET.md", failed))
    print(summary(rows))


if __name__ == "__main__":
    main()
