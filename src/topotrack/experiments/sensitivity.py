"""Sensitivity of the results to our own choices: the fault noise hold time, eq. 3.15's w, and
the sensors' lead ahead of the axle.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from .protocol import ReproduceConfig, finding, sensor_lead_text
from .stats import mm, pct
from .sweeps import pair_name, sweep, weight_pairs

__all__ = ["exp_sensitivity"]


def exp_sensitivity(cfg: ReproduceConfig) -> dict[str, Any]:
    """Our own choices, varied: the fault noise hold time and eq. 3.15's w."""
    holds = [0.001, 0.01, 0.05, 0.2] if not cfg.quick else [0.001, 0.05]
    out, rows = {}, []
    for hold in holds:
        c2 = replace(cfg, noise_hold_s=hold)
        for mode in ("idealised", "realistic"):
            r = sweep(c2, "composite", mode, [0.8], "p_goal", ("severe",), k_r=10.0)
            v = r["by_fault"]["severe"]["values"]["0.8"]
            s = sweep(c2, "straight", mode, [0.0], "p_goal", ("light",), k_r=5.0)["by_fault"]["light"]["values"]["0"]
            out[f"hold={hold:g}/{mode}"] = {"composite_severe_0.8": v, "straight_light_reactive": s}
            rows.append({"noise_hold_s": hold, "mode": mode,
                         "composite_on_track_share": v["on_track"], "composite_max_error_median_m": v["max_error_m"]["median"],
                         "straight_rms_mean_m": s["rms_error_m"]["mean"],
                         "straight_max_error_median_m": s["max_error_m"]["median"]})
    # eq. 3.15's w: the text's line width (0.02 m) vs annex F.3's code (0.2 m, a gain 10 times lower)
    pairs = weight_pairs(cfg)
    w_out = {}
    for mode in ("idealised", "realistic"):
        for w in (0.02, 0.2):
            r = sweep(cfg, "composite", mode, pairs, "p_goal", ("severe",), k_r=10.0, gain_width_m=w)
            w_out[f"w={w:g}/{mode}"] = {f"{p:g}": r["by_fault"]["severe"]["values"][f"{p:g}"]["on_track"] for p in pairs}
    out["gain_width"] = w_out
    # the sensors' lead ahead of the axle (the profile's choice); realistic mode only (idealised uses the axle)
    from ..robot import load_profile

    base = load_profile()
    leads = [0.0, 0.015, 0.03, 0.05] if not cfg.quick else [0.0, 0.03]
    lead_out = {}
    for lead in leads:
        prof = replace(base, line_sensors=replace(base.line_sensors, forward_m=lead))
        v = sweep(cfg, "composite", "realistic", [0.8], "p_goal", ("severe",), k_r=10.0,
                   profile=prof)["by_fault"]["severe"]["values"]["0.8"]
        lead_out[f"{lead:g}"] = v
        rows.append({"sensor_lead_m": lead, "mode": "realistic", "composite_on_track_share": v["on_track"],
                     "composite_max_error_median_m": v["max_error_m"]["median"]})
    out["sensor_lead"] = lead_out
    lead_line = "; ".join(f"{float(k) * 100:g} cm: on track {pct(v['on_track'])}, max {mm(v['max_error_m']['median'])}"
                          for k, v in lead_out.items())

    def keep(key):
        return ", ".join(pair_name(float(p)) for p, v in w_out[key].items() if v == 1.0) or "none"

    line = "; ".join(f"{r['noise_hold_s'] * 1000:g} ms: composite on track {pct(r['composite_on_track_share'])}, "
                     f"max {mm(r['composite_max_error_median_m'])}"
                     for r in rows if r["mode"] == "realistic" and "noise_hold_s" in r)
    line_i = "; ".join(f"{r['noise_hold_s'] * 1000:g} ms: {pct(r['composite_on_track_share'])}, "
                       f"max {mm(r['composite_max_error_median_m'])}"
                       for r in rows if r["mode"] == "idealised" and "noise_hold_s" in r)
    return {
        "title": "Sensitivity to our own choices",
        "protocol": "The thesis says the fault noise is uniform in ±0.001 / ±0.01 m/s but not how often it changes. "
                    "We hold each value for 50 ms by default; here the composite track (severe faults, K_R = 10, "
                    "(0,8;0,2)) and the straight (light faults, reactive only, K_R = 5) are rerun with hold times "
                    + ", ".join(f"{h * 1000:g} ms" for h in holds) + ". Then eq. 3.15's w (text vs code), and "
                    "the sensors' lead ahead of the axle: " + ", ".join(f"{v * 100:g} cm" for v in leads) + ".",
        "modes": "both modes",
        "parameters": {"noise_hold_s": holds, "gain_width_m": [0.02, 0.2], "p_goal": pairs, "sensor_lead_m": leads},
        "results": out,
        "findings": [finding("(our choice) fault noise hold time", f"realistic — {line}; idealised — {line_i}", "n/a",
                              "a longer hold lets the noise integrate into heading drift; the thesis' choice is "
                              "unknown"),
                     finding(f"(our choice) the line sensors {sensor_lead_text()} ahead of the axle (the thesis gives no "
                              "position): composite, severe faults, (0,8;0,2), K_R = 10, realistic",
                              lead_line, "n/a",
                              "a lead turns the offset the sensors see into offset plus heading, which damps the "
                              "proportional law; at the axle (0 cm) it is undamped, as in the thesis' CDRT"),
                     finding("(erratum) w in eq. 3.15: 0.02 m in the text, 0.2 m in annex F.3's code; could the "
                              "code's value explain the composite result ((0,8;0,2) and (0,9;0,1) only)?",
                              "pairs on track in every seed, composite, severe: "
                              + "; ".join(f"{k}: {keep(k)}" for k in w_out), "n/a",
                              _w_verdict(w_out))],
        "tables": {"sensitivity": rows}, "series": {},
    }


def _w_verdict(w_out: dict[str, dict[str, float]]) -> str:
    hits = [k for k, v in w_out.items() if {p for p, x in v.items() if x == 1.0} == {"0.8", "0.9"}]
    if hits:
        return "reproduced with " + ", ".join(hits)
    return "neither value reproduces the thesis' composite result"
