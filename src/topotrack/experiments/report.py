"""Writing ``topotrack reproduce``'s outputs: ``results.json``, one CSV per sweep, ``report.md``.

``results.json`` is deterministic for a given seed list: wall times live under ``timing`` only,
and nothing else depends on the clock or the machine.
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from .verdicts import (
    ALPHA,
    EDGE_FACTOR,
    EXACT_M,
    GOOD_FACTOR,
    MARKED_FACTOR,
    ON_LINE_M,
    RULES,
    SAME_REL,
    SEED_SHARE,
    STANDARD,
    min_seeds,
)

__all__ = ["write_outputs", "json_ready", "AGREE_MARK"]

AGREE_MARK = {"yes": "yes", "partly": "partly", "no": "**no**", "n/a": "n/a"}


def json_ready(v: Any) -> Any:
    """Plain JSON values: numpy scalars and arrays to Python, NaN and infinities to ``None``."""
    if isinstance(v, dict):
        return {str(k): json_ready(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_ready(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_ready(v.tolist())
    if isinstance(v, np.generic):
        return json_ready(v.item())
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    fields: list[str] = []
    for r in rows:
        fields += [k for k in r if k not in fields]
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if isinstance(x, float) and not math.isfinite(x) else x) for k, x in r.items()})


def write_outputs(
    experiments: list[dict[str, Any]], figures: dict[str, list[tuple[str, str]]], out: Path, meta: dict[str, Any]
) -> dict[str, Path]:
    """Write everything into ``out``; ``meta`` holds ``software``, ``config`` and ``timing``.

    Returns the paths written, by kind (``report``, ``results``, and one per CSV).
    """
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    doc: dict[str, Any] = {"software": meta["software"], "config": meta["config"], "experiments": {}}
    tally: Counter[str] = Counter()
    for r in experiments:
        csvs = []
        for name, rows in r.get("tables", {}).items():
            if rows:
                p = out / f"{name}.csv"
                _write_csv(p, rows)
                written[name] = p
                csvs.append(p.name)
        tally.update(f["agree"] for f in r["findings"])
        doc["experiments"][r["name"]] = {
            "title": r["title"],
            "protocol": r["protocol"],
            "modes": r["modes"],
            "behaviours": r["behaviours"],
            "parameters": r["parameters"],
            "results": r["results"],
            "findings": r["findings"],
            "figures": [f for f, _ in figures.get(r["name"], [])],
            "csv": csvs,
        }
    doc["agreement"] = {k: tally.get(k, 0) for k in ("yes", "partly", "no", "n/a")}
    doc["standard"] = {
        "text": STANDARD,
        "rules": RULES,
        "alpha": ALPHA,
        "on_line_m": ON_LINE_M,
        "seed_share": SEED_SHARE,
        "exact_m": EXACT_M,
        "same_rel": SAME_REL,
        "edge_factor": EDGE_FACTOR,
        "good_factor": GOOD_FACTOR,
        "marked_factor": MARKED_FACTOR,
        "min_seeds": min_seeds(),
        "indicative": bool(meta["config"]["quick"] or len(meta["config"]["seeds"]) < min_seeds()),
    }
    doc["timing"] = meta["timing"] | {"experiments_s": {r["name"]: r["wall_s"] for r in experiments}}
    p = out / "results.json"
    p.write_text(json.dumps(json_ready(doc), indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    written["results"] = p
    p = out / "report.md"
    p.write_text(_report(experiments, figures, meta, doc["agreement"]), encoding="utf-8")
    written["report"] = p
    return written


#: the report's closing section: the parameters the thesis does not give and what we chose
_CHOSEN = [
    "",
    "## Parameters we chose",
    "",
    "- Fault noise: a new uniform value every `noise_hold_s` (default 50 ms; the thesis does not say). "
    "The sensitivity section shows its effect: in idealised mode it decides whether the composite "
    "track is held.",
    "- Motor constants, encoder resolution, sensor geometry and noise: `topotrack/data/robots/asuro.toml` "
    "(each value with its source or marked as chosen).",
    "- eq. 3.15's w = 0.02 m (the line width, as the text says; annex F.3's code uses 0.2).",
    "- K_R: 5 on the straight, 12 on the curve, 10 on the composite (the thesis' choices), in the weight sweeps.",
    "- Speed law: eq. 3.11 of the text (V_m = 0.2|R| + 0.05 m/s) everywhere; annex F.2's code "
    "(V_m = 0.3|R| + 0.01 m/s) is rerun for the timing claims (aid points, rose).",
    "- Aid points of the transports: at the tables' 1 cm from the node and at the text's τ = l, both "
    "reported; a turn is a corner above 45° between the painted track's tangents.",
    "- Fault size: the thesis' numbers read as m/s at the wheel (1×); the sensitivity section reruns the "
    "weight sweep at smaller scales.",
    "",
]


def _report(
    experiments: list[dict[str, Any]],
    figures: dict[str, list[tuple[str, str]]],
    meta: dict[str, Any],
    agreement: dict[str, int],
) -> str:
    cfg = meta["config"]
    seeds = cfg["seeds"]
    lines = [
        "# The thesis' experiments, reproduced",
        "",
        f"topotrack {meta['software']['version']} — `{meta['command']}` — {len(seeds)} seed(s) "
        f"({seeds[0]}…{seeds[-1]}){', quick run (coarser sweeps, fewer cases)' if cfg['quick'] else ''}; "
        f"fault noise held {cfg['noise_hold_s'] * 1000:g} ms; wall time {meta['timing']['total_s']:.0f} s "
        f"with {cfg['workers']} worker(s).",
        "",
        *(
            [
                "**A quick run: its verdicts are indicative.** Coarser sweeps and fewer cases than the full run"
                + (
                    f", and with {len(seeds)} seeds (fewer than the {min_seeds()} a paired test needs to reject at α = "
                    f"{ALPHA:g}) every claim decided by significance is n/a (too few seeds)"
                    if len(seeds) < min_seeds()
                    else ""
                )
                + ". The full report is `topotrack reproduce` without `--quick`.",
                "",
            ]
            if cfg["quick"] or len(seeds) < min_seeds()
            else []
        ),
        "The thesis (Mainardi, UNICAMP 2010) ran each case once in MATLAB-Simulink and judged from plots. "
        "Here every case runs with many seeds; each section gives the protocol, the simulation mode, the "
        "figures redrawn, and a table of what the thesis found beside what we measured. A disagreement is "
        "shown as measured, with the likely reason, not tuned away.",
        "",
        "- **idealised** mode is the thesis' setup: kinematic robot, plan driven by time, follow-line fed "
        "the true offset at the wheel axle (the thesis' CDRT block).",
        "- **realistic** mode is ours: PMDC motors behind the firmware's PI speed loop and dead band, plan "
        "driven by odometry, follow-line fed by the two line sensors 3 cm ahead of the axle through the "
        "Table 4.1 calibration; the robot stops and alerts when it loses the line. It runs the thesis' "
        "controller: rotations in place open (by the encoders), no goal-mark stop, no lost-line search, the P "
        "line law. Where our missions' behaviours are interesting they run beside it, labelled "
        "'missions'; each section lists the behaviours each mode had on.",
        "- Errors: eq. 4.1 Δx = sqrt(Σe²/(n(n−1))) over every 1 ms step (so it shrinks with the run's "
        "length: compare it only within one sweep), the maximum lateral error of the axle, and 'on track' "
        "= maximum error ≤ 0.01 m (the thesis' rule).",
        "",
        f"Agreement over all findings: {agreement['yes']} yes, {agreement['partly']} partly, {agreement['no']} no, "
        f"{agreement['n/a']} not comparable (n/a).",
        "",
        "## How a verdict is decided",
        "",
        STANDARD + " Each finding's `rule` (below and in `results.json`) lists its parts and the number that "
        "decided each, `rules` the rules and `panels` the panels of the sweep figures it was read on.",
        "",
        "## Summary",
        "",
        "| experiment | thesis found | we measured | agree? | rule |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in experiments:
        for f in r["findings"]:
            lines.append(
                f"| {r['name']} | {_cell(f['thesis'])} | {_cell(f['measured'])} | {AGREE_MARK[f['agree']]} | "
                f"{_cell(f['rule_summary'])} |"
            )
    for r in experiments:
        lines += _section(r, figures.get(r["name"], []))
    lines += _CHOSEN
    return "\n".join(lines)


def _section(r: dict[str, Any], figures: list[tuple[str, str]]) -> list[str]:
    """The report's section of experiment ``r``: protocol, mode, behaviours, ``figures``, the findings' table."""
    lines = [
        "",
        f"## {r['title']}",
        "",
        f"`--only {r['name']}` — {r['wall_s']:.1f} s",
        "",
        f"**Protocol.** {r['protocol']}",
        "",
        f"**Mode.** {r['modes']}",
        "",
        f"**Our behaviours on.** {_behaviours_line(r['behaviours'])}",
        "",
    ]
    for fname, caption in figures:
        lines += [f"![{caption}]({fname})", "", f"*{caption}*", ""]
    lines += [
        "| thesis found | we measured | agree? | rule | likely reason / note |",
        "| --- | --- | --- | --- | --- |",
    ]
    for f in r["findings"]:
        lines.append(
            f"| {_cell(f['thesis'])} | {_cell(f['measured'])} | {AGREE_MARK[f['agree']]} | "
            f"{_cell(f['rule'])} | {_cell(f['why'])} |"
        )
    csvs = [f"`{n}.csv`" for n, rows in r.get("tables", {}).items() if rows]
    if csvs:
        lines += ["", "Data: " + ", ".join(csvs) + " (one row per case or per seed)."]
    return lines


def _behaviours_line(on: dict[str, list[str]]) -> str:
    """Which of our behaviours each mode had on; "none" marks the thesis' controller."""
    if not on:
        return "no simulation."
    none = "none (the thesis' controller)"
    return "; ".join(f"{mode}: {', '.join(f'`{b}`' for b in bs) or none}" for mode, bs in on.items()) + "."
