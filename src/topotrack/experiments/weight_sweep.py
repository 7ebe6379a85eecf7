"""Experiment 6: the behaviour weights (P_goal, P_line) from (0, 1) to (1, 0), on the straight, the
curve and the composite track (thesis Fig. 4.21–4.26).
"""

from __future__ import annotations

from typing import Any

from ..execution.schemas import SchemaWeights
from ..simulation.engine import simulate
from ..simulation.params import FAULTS
from .protocol import (LEFT_TRACK_M, MODES_TEXT, ReproduceConfig, finding, idealised_config, realistic_config,
                       sensor_lead_text, test_track, trace, track_xy)
from .stats import mm, pct
from .sweeps import pair_name, sweep, weight_pairs

__all__ = ["exp_weight_sweep"]


def exp_weight_sweep(cfg: ReproduceConfig) -> dict[str, Any]:
    pairs = weight_pairs(cfg)
    out, rows = {}, []
    thesis_kr = {"straight": 5.0, "curve": 12.0, "composite": 10.0}
    for mode in ("idealised", "realistic"):
        for track in ("straight", "curve"):
            r = sweep(cfg, track, mode, pairs, "p_goal", ("light", "severe"), k_r=thesis_kr[track])
            out[f"{mode}/{track}"] = r["by_fault"] | {"k_r": thesis_kr[track], "robots": r["robots"]}
            rows += r["rows"]
        r = sweep(cfg, "composite", mode, pairs, "p_goal", ("severe",), k_r=10.0)
        out[f"{mode}/composite"] = r["by_fault"] | {"k_r": 10.0, "robots": r["robots"]}
        rows += r["rows"]
    # the composite track's trajectory with (0.8, 0.2), severe faults, first seed, both modes
    _, path, plan = test_track("composite")
    traj = {}
    for mode in ("idealised", "realistic"):
        conf = (idealised_config if mode == "idealised" else realistic_config)(0.02)
        res = simulate(plan, path, seeds=[cfg.seeds[0]], k_r=10.0, weights=SchemaWeights.free_path(0.8, 0.2),
                       faults=cfg.fault("severe"), config=conf)
        traj[mode] = trace(res)
    findings = []
    for mode in ("idealised", "realistic"):
        findings += _weight_findings(out, mode, pairs)
    return {
        "title": "Behaviour weights (P_goal, P_line) (Fig. 4.21–4.26)",
        "protocol": "(P_goal, P_line) from (0, 1) to (1, 0) — " + ", ".join(pair_name(p) for p in pairs)
                    + " — on the straight (K_R = 5) and the curve (K_R = 12) with light and severe faults, then the "
                      "composite track (straight, curve, straight, curve, straight) with severe faults and K_R = 10. "
                      "All pairs × faults × seeds of a track in one batched simulation.",
        "modes": "both: " + MODES_TEXT["idealised"] + "; " + MODES_TEXT["realistic"] + ". Fig. 4.26-style "
                 "trajectories: first seed.",
        "parameters": {"p_goal": pairs, "k_r": thesis_kr, "faults": {"straight": ["light", "severe"],
                                                                    "curve": ["light", "severe"],
                                                                    "composite": ["severe"]},
                       "seeds": list(cfg.seeds), "noise_hold_s": cfg.noise_hold_s},
        "results": out, "findings": findings, "tables": {"weight_sweep": rows},
        "series": {"p_goal": pairs, "composite_track": track_xy(path, 2), "composite_runs": traj},
    }


def _weight_findings(out: dict, mode: str, pairs: list[float]) -> list[dict[str, str]]:
    def mean_rms(track, f):
        return {p: out[f"{mode}/{track}"][f]["values"][f"{p:g}"]["rms_error_m"]["mean"] for p in pairs}

    def on(track, f):
        return {p: out[f"{mode}/{track}"][f]["values"][f"{p:g}"]["on_track"] for p in pairs}

    def top(d, k=3):
        return [p for p in sorted(d, key=d.get)[:k]]

    def names(ps):
        return ", ".join(pair_name(p) for p in ps)

    rows = []
    ls, lc = mean_rms("straight", "light"), mean_rms("curve", "light")
    ok = top(ls, 1) == [0.0] and top(lc, 1) == [1.0]
    rows.append(finding("light faults: best on the straight (0;1) purely reactive, on the curve (1;0) purely "
                         "deliberative; (0,8;0,2) second best in both",
                         f"{mode}: straight best {names(top(ls))}; curve best {names(top(lc))}; (0,8;0,2) ranks "
                         f"{sorted(ls, key=ls.get).index(0.8) + 1 if 0.8 in ls else '-'} and "
                         f"{sorted(lc, key=lc.get).index(0.8) + 1 if 0.8 in lc else '-'} of {len(pairs)}",
                         "yes" if ok else ("partly" if top(ls, 1) == [0.0] or top(lc, 1) == [1.0] else "no"),
                         "" if ok else f"light noise (±{FAULTS['light'].noise_amp_m_s * 1000:g} mm/s) barely moves any pair "
                                       "off the line: the ranking is decided by sub-millimetre differences"))
    ss, sc = mean_rms("straight", "severe"), mean_rms("curve", "severe")
    mx_open = out[f"{mode}/straight"]["severe"]["values"]["1"]["max_error_m"]["median"]
    rows.append(finding("severe faults: (1;0) purely deliberative is bad, 'coming close to the edge of the track'",
                         f"{mode}: (1;0) max error median {mm(mx_open)} on the straight "
                         f"(on track in {pct(on('straight', 'severe')[1.0])} of seeds)",
                         "partly" if mx_open > LEFT_TRACK_M else "no",
                         "with the severe fault as the SPEC reads it "
                         f"(+{FAULTS['severe'].bias_right_m_s:g} m/s on one wheel, "
                         f"±{FAULTS['severe'].noise_amp_m_s:g} m/s noise) open "
                         "loop drifts far beyond the line's edge, not 'close to' it; the thesis' units or hold time "
                         "may differ" if mx_open > 0.05 else ""))
    rows.append(finding("severe faults, best pairs: straight (0;1), (0,5;0,5), (0,3;0,7), (0,2;0,8); curve "
                         "(0,9;0,1), (0,6;0,4), (0,8;0,2)",
                         f"{mode}: straight {names(top(ss, 4))}; curve {names(top(sc, 3))}",
                         _overlap_verdict(top(ss, 4), [0.0, 0.5, 0.3, 0.2], top(sc, 3), [0.9, 0.6, 0.8]),
                         "with seeds, neighbouring pairs differ by less than their spread over seeds"))
    total = {p: ls[p] + lc[p] + ss[p] + sc[p] for p in pairs}
    rows.append(finding("sum over the four runs: (0,8;0,2), (0,3;0,7), (0,5;0,5), (0,9;0,1) stand out",
                         f"{mode}: lowest summed mean error {names(top(total, 4))}",
                         _overlap_verdict(top(total, 4), [0.8, 0.3, 0.5, 0.9]), ""))
    oc = on("composite", "severe")
    keep = [p for p in pairs if oc[p] == 1.0]
    share = ", ".join(f"{pair_name(p)} {pct(oc[p])}" for p in pairs)
    thesis_keep = [0.8, 0.9]
    agree = "yes" if set(keep) == set(p for p in thesis_keep if p in pairs) else (
        "partly" if set(keep) & set(thesis_keep) else "no")
    rows.append(finding("composite track, severe faults, K_R = 10: only (0,8;0,2) and (0,9;0,1) keep the maximum "
                         "error under 0.01 m",
                         f"{mode}: share of seeds within 0.01 m — {share}",
                         agree, "" if agree == "yes" else _composite_why(mode, keep, pairs)))
    return rows


def _overlap_verdict(got_a, want_a, got_b=None, want_b=None) -> str:
    hits = len(set(got_a) & set(want_a)) + (len(set(got_b) & set(want_b)) if got_b is not None else 0)
    size = len(want_a) + (len(want_b) if want_b is not None else 0)
    return "yes" if hits >= size - 1 else ("partly" if hits else "no")


def _composite_why(mode: str, keep: list[float], pairs: list[float]) -> str:
    lost = [p for p in pairs if p not in keep]
    text = (f"held by {', '.join(pair_name(p) for p in keep) or 'no pair'}; not by "
            f"{', '.join(pair_name(p) for p in lost) or 'none'}. ")
    if mode == "idealised":
        return text + ("The severe fault's constant bias on one wheel is corrected only by the line term "
                       "(P_line·K_R); with the true offset at the axle and no damping, the more weight on "
                       "follow-goal, the further the bias pushes the robot. The outcome depends strongly on the "
                       "noise hold time (see the sensitivity section).")
    return text + ("Our robot's PI speed loop rejects the motor noise (the encoders see it), leaving the unseen "
                   f"bias for the line term to correct; the sensors {sensor_lead_text()} ahead of the axle damp "
                   "the loop. The thesis' Simulink model had neither.")
