"""Sensitivity of the results to our own choices: the fault noise hold time, eq. 3.15's w, and
the sensors' lead ahead of the axle.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from ..robot import load_profile
from .protocol import ReproduceConfig, both_modes_behaviours, finding, sensor_lead_text
from .stats import mm, pct
from .sweeps import pair_name, sweep, weight_pairs
from .verdicts import EDGE_FACTOR, ON_LINE_M, not_compared
from .weight_sweep import weight_findings, weight_runs

#: The fault scales of the unit question: the thesis' numbers read as m/s at the wheel (1×) and
#: smaller readings (e.g. 0.01×: the numbers as cm/s).
FAULT_SCALES = (0.005, 0.01, 0.1, 1.0)

#: The weight sweep's claims, in the order :func:`weight_findings` returns them.
WEIGHT_CLAIMS = (
    "light: (0;1) straight, (1;0) curve, (0,8;0,2) second",
    "severe: (1;0) bad, near the edge",
    "severe: best pairs",
    "sum of the four runs",
    "composite: only (0,8;0,2), (0,9;0,1)",
)

__all__ = ["exp_sensitivity"]


def exp_sensitivity(cfg: ReproduceConfig) -> dict[str, Any]:
    """Our own choices, varied: the fault noise hold time and eq. 3.15's w."""
    holds = [0.001, 0.01, 0.05, 0.2] if not cfg.quick else [0.001, 0.05]
    out, rows = _hold_runs(cfg, holds)
    # eq. 3.15's w: the text's line width (0.02 m) vs annex F.3's code (0.2 m, a gain 10 times lower)
    pairs = weight_pairs(cfg)
    w_out = {}
    for mode in ("idealised", "realistic"):
        for w in (0.02, 0.2):
            r = sweep(cfg, "composite", mode, pairs, "p_goal", ("severe",), k_r=10.0, gain_width_m=w)
            w_out[f"w={w:g}/{mode}"] = {
                f"{p:g}": r["by_fault"]["severe"]["values"][f"{p:g}"]["on_track"] for p in pairs
            }
    out["gain_width"] = w_out
    leads = [0.0, 0.015, 0.03, 0.05] if not cfg.quick else [0.0, 0.03]
    lead_out = _lead_runs(cfg, leads, rows)
    out["sensor_lead"] = lead_out
    scale_finding = _fault_scales(cfg, pairs, out, rows)
    lead_line = "; ".join(
        f"{float(k) * 100:g} cm: on track {pct(v['on_track'])}, max {mm(v['max_error_m']['median'])}"
        for k, v in lead_out.items()
    )

    def keep(key):
        return ", ".join(pair_name(float(p)) for p, v in w_out[key].items() if v == 1.0) or "none"

    line = "; ".join(
        f"{r['noise_hold_s'] * 1000:g} ms: composite on track {pct(r['composite_on_track_share'])}, "
        f"max {mm(r['composite_max_error_median_m'])}"
        for r in rows
        if r["mode"] == "realistic" and "noise_hold_s" in r
    )
    line_i = "; ".join(
        f"{r['noise_hold_s'] * 1000:g} ms: {pct(r['composite_on_track_share'])}, "
        f"max {mm(r['composite_max_error_median_m'])}"
        for r in rows
        if r["mode"] == "idealised" and "noise_hold_s" in r
    )
    return {
        "title": "Sensitivity to our own choices",
        "protocol": "The thesis says the fault noise is uniform in ±0.001 / ±0.01 m/s but not how often it changes. "
        "We hold each value for 50 ms by default; here the composite track (severe faults, K_R = 10, "
        "(0,8;0,2)) and the straight (light faults, reactive only, K_R = 5) are rerun with hold times "
        + ", ".join(f"{h * 1000:g} ms" for h in holds)
        + ". Then eq. 3.15's w (text vs code), and "
        "the sensors' lead ahead of the axle: " + ", ".join(f"{v * 100:g} cm" for v in leads) + ". Last, the "
        "faults' unknown unit: the whole weight sweep (straight and curve with light and severe faults, "
        "the composite with severe) rerun with both fault levels scaled by "
        + ", ".join(f"{x:g}×" for x in FAULT_SCALES)
        + ", each claim decided by the weight sweep's rules.",
        "behaviours": both_modes_behaviours(),
        "modes": "both modes",
        "parameters": {
            "noise_hold_s": holds,
            "gain_width_m": [0.02, 0.2],
            "p_goal": pairs,
            "sensor_lead_m": leads,
            "fault_scale": list(FAULT_SCALES),
        },
        "results": out,
        "findings": [
            finding(
                "(our choice) fault noise hold time",
                f"realistic — {line}; idealised — {line_i}",
                not_compared("our own choice, varied"),
                "a longer hold lets the noise integrate into heading drift; the thesis' choice is unknown",
            ),
            finding(
                f"(our choice) the line sensors {sensor_lead_text()} ahead of the axle (the thesis gives no "
                "position): composite, severe faults, (0,8;0,2), K_R = 10, realistic",
                lead_line,
                not_compared("our own choice, varied"),
                "a lead turns the offset the sensors see into offset plus heading, which damps the "
                "proportional law; at the axle (0 cm) it is undamped, as in the thesis' CDRT",
            ),
            finding(
                "(erratum) w in eq. 3.15: 0.02 m in the text, 0.2 m in annex F.3's code; could the "
                "code's value explain the composite result ((0,8;0,2) and (0,9;0,1) only)?",
                "pairs on track in every seed, composite, severe: " + "; ".join(f"{k}: {keep(k)}" for k in w_out),
                not_compared("a question about an erratum, answered in the note"),
                _w_verdict(w_out),
            ),
            scale_finding,
        ],
        "tables": {"sensitivity": rows},
        "series": {},
    }


def _hold_runs(cfg: ReproduceConfig, holds: list[float]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The composite (severe, (0,8;0,2)) and the straight (light, reactive only) at each fault noise hold
    time [s], both modes: the results by ``hold=…/mode`` and the table's rows."""
    out, rows = {}, []
    for hold in holds:
        c2 = replace(cfg, noise_hold_s=hold)
        for mode in ("idealised", "realistic"):
            r = sweep(c2, "composite", mode, [0.8], "p_goal", ("severe",), k_r=10.0)
            v = r["by_fault"]["severe"]["values"]["0.8"]
            s = sweep(c2, "straight", mode, [0.0], "p_goal", ("light",), k_r=5.0)["by_fault"]["light"]["values"]["0"]
            out[f"hold={hold:g}/{mode}"] = {"composite_severe_0.8": v, "straight_light_reactive": s}
            rows.append(
                {
                    "noise_hold_s": hold,
                    "mode": mode,
                    "composite_on_track_share": v["on_track"],
                    "composite_max_error_median_m": v["max_error_m"]["median"],
                    "straight_rms_mean_m": s["rms_error_m"]["mean"],
                    "straight_max_error_median_m": s["max_error_m"]["median"],
                }
            )
    return out, rows


def _lead_runs(cfg: ReproduceConfig, leads: list[float], rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The composite (severe, (0,8;0,2), realistic) with the line sensors ``leads`` [m] ahead of the axle:
    the results by lead; their rows appended to ``rows``."""
    # the sensors' lead ahead of the axle (the profile's choice); realistic mode only (idealised uses the axle)

    base = load_profile()
    lead_out = {}
    for lead in leads:
        prof = replace(base, line_sensors=replace(base.line_sensors, forward_m=lead))
        v = sweep(cfg, "composite", "realistic", [0.8], "p_goal", ("severe",), k_r=10.0, profile=prof)["by_fault"][
            "severe"
        ]["values"]["0.8"]
        lead_out[f"{lead:g}"] = v
        rows.append(
            {
                "sensor_lead_m": lead,
                "mode": "realistic",
                "composite_on_track_share": v["on_track"],
                "composite_max_error_median_m": v["max_error_m"]["median"],
            }
        )
    return lead_out


def _w_verdict(w_out: dict[str, dict[str, float]]) -> str:
    hits = [k for k, v in w_out.items() if {p for p, x in v.items() if x == 1.0} == {"0.8", "0.9"}]
    if hits:
        return "reproduced with " + ", ".join(hits)
    return "neither value reproduces the thesis' composite result"


def _fault_scales(cfg: ReproduceConfig, pairs: list[float], out: dict[str, Any], rows: list[dict[str, Any]]):
    """The weight sweep at each of :data:`FAULT_SCALES`; ``out["fault_scale=<x>"]`` per scale; returns the finding."""
    score = {"yes": 1.0, "partly": 0.5, "no": 0.0, "n/a": 0.0}  # n/a: too few seeds to decide
    best: dict[str, tuple[float, float]] = {}
    text: dict[str, str] = {}
    edge: dict[str, list[float]] = {}
    for mode in ("idealised", "realistic"):
        parts = []
        edge[mode] = []
        for x in FAULT_SCALES:
            res, _ = weight_runs(cfg, mode, pairs, fault_scale=x)
            found = weight_findings(res, mode, pairs, len(cfg.seeds))
            entry = out.setdefault(f"fault_scale={x:g}", {})
            entry[mode] = {
                "claims": {
                    c: {"agree": f["agree"], "measured": f["measured"], "rule": f["rule"]}
                    for c, f in zip(WEIGHT_CLAIMS, found)
                },
                "open_loop_straight_severe_max_error_m": res[f"{mode}/straight"]["severe"]["values"]["1"][
                    "max_error_m"
                ],
                "pairs": {
                    f"{track}/{f}": {
                        p: {
                            "rms_error_mean_m": v["rms_error_m"]["mean"],
                            "max_error_median_m": v["max_error_m"]["median"],
                            "on_track": v["on_track"],
                        }
                        for p, v in res[f"{mode}/{track}"][f]["values"].items()
                    }
                    for track in ("straight", "curve", "composite")
                    for f in res[f"{mode}/{track}"]
                    if f in ("light", "severe")
                },
            }
            total = sum(score[f["agree"]] for f in found)
            if mode not in best or total > best[mode][1]:
                best[mode] = (x, total)
            agree = [f["agree"] for f in found]
            mx = entry[mode]["open_loop_straight_severe_max_error_m"]["median"]
            if ON_LINE_M / EDGE_FACTOR <= mx <= ON_LINE_M * EDGE_FACTOR:
                edge[mode].append(x)
            parts.append(
                f"{x:g}×: {agree.count('yes')} yes, {agree.count('partly')} partly, {agree.count('no')} no "
                f"((1;0) on the straight, severe: {mm(mx)})"
            )
            rows.append(
                {
                    "fault_scale": x,
                    "mode": mode,
                    "claims_yes": agree.count("yes"),
                    "claims_partly": agree.count("partly"),
                    "claims_no": agree.count("no"),
                    "open_loop_max_error_median_m": mx,
                }
            )
        text[mode] = "; ".join(parts)
    return finding(
        "(the faults' unit, not stated) which scale of the faults matches the thesis' weight-sweep statements?",
        "best match: "
        + ", ".join(f"{mode} {x:g}× ({t:g} of 5)" for mode, (x, t) in best.items())
        + ". "
        + " — ".join(f"{mode}: {t}" for mode, t in text.items()),
        not_compared(
            "the unit is a question, not a claim; the best match is the scale whose five "
            "weight-sweep claims score most by their rules (yes 1, partly ½, no 0)"
        ),
        "(1;0) ends 'close to the edge' of the straight (the near-edge rule) at "
        + "; ".join(f"{mode} {', '.join(f'{x:g}×' for x in xs) or 'no scale'}" for mode, xs in edge.items())
        + f"; {'no' if max(t for _, t in best.values()) < len(WEIGHT_CLAIMS) else 'a'} scale makes every "
        "claim hold. Missions keep 1× (the faults read as m/s at the wheel) as their robustness standard",
    )
