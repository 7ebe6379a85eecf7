"""Experiment 6: the behaviour weights (P_goal, P_line) from (0, 1) to (1, 0), on the straight, the
curve and the composite track (thesis Fig. 4.21–4.26).
"""

from __future__ import annotations

from typing import Any

from ..execution.weights import SchemaWeights
from ..simulation.engine import simulate
from ..simulation.params import FAULTS
from .protocol import (
    MODES_TEXT,
    ReproduceConfig,
    finding,
    idealised_config,
    realistic_config,
    sensor_lead_text,
    test_track,
    trace,
    track_xy,
)
from .stats import mm, pct
from .sweeps import pair_name, sweep, weight_pairs
from .verdicts import EDGE_FACTOR, ON_LINE_M, SEED_SHARE, part, verdict

__all__ = ["THESIS_K_R", "weight_runs", "weight_findings", "exp_weight_sweep"]


#: The thesis' K_R per track in the weight sweeps.
THESIS_K_R = {"straight": 5.0, "curve": 12.0, "composite": 10.0}


def weight_runs(cfg: ReproduceConfig, mode: str, pairs: list[float], fault_scale: float = 1.0
                ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The weight sweep of one mode: straight and curve (light, severe), composite (severe)."""
    out, rows = {}, []
    for track, faults in (("straight", ("light", "severe")), ("curve", ("light", "severe")), ("composite", ("severe",))):
        r = sweep(cfg, track, mode, pairs, "p_goal", faults, k_r=THESIS_K_R[track], fault_scale=fault_scale)
        out[f"{mode}/{track}"] = r["by_fault"] | {"k_r": THESIS_K_R[track], "robots": r["robots"]}
        rows += [row | {"fault_scale": fault_scale} for row in r["rows"]] if fault_scale != 1.0 else r["rows"]
    return out, rows


def exp_weight_sweep(cfg: ReproduceConfig) -> dict[str, Any]:
    pairs = weight_pairs(cfg)
    out, rows = {}, []
    thesis_kr = THESIS_K_R
    for mode in ("idealised", "realistic"):
        o, r = weight_runs(cfg, mode, pairs)
        out |= o
        rows += r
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
        findings += weight_findings(out, mode, pairs)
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


def weight_findings(out: dict, mode: str, pairs: list[float]) -> list[dict[str, str]]:
    """The weight sweep's five claims, each decided by its rule (:mod:`~topotrack.experiments.verdicts`)."""
    def res(track, f):
        return out[f"{mode}/{track}"][f]

    def mean_rms(track, f):
        return {p: res(track, f)["values"][f"{p:g}"]["rms_error_m"]["mean"] for p in pairs}

    def names(ps):
        return ", ".join(pair_name(p) for p in ps)

    def ranked(d):
        return sorted(d, key=d.get)

    def top_k(d, claimed, label):  # each claimed pair that was run: among the k lowest means
        claimed = [p for p in claimed if p in d]
        return [part(f"{pair_name(p)} top {len(claimed)} {label}", p in ranked(d)[:len(claimed)],
                     f"rank {ranked(d).index(p) + 1}") for p in claimed]

    def best(track, f, p):
        eq = res(track, f)["equivalent"]
        return part(f"{pair_name(p)} best on the {track}", p in eq, f"not significantly worse: {names(eq)}")

    rows = []
    ls, lc = mean_rms("straight", "light"), mean_rms("curve", "light")
    parts = [best("straight", "light", 0.0), best("curve", "light", 1.0)]
    if 0.8 in ls:
        parts += [part(f"(0,8;0,2) second best on the {t}", ranked(d).index(0.8) < 2, f"rank {ranked(d).index(0.8) + 1}")
                  for t, d in (("straight", ls), ("curve", lc))]
    v = verdict(("best", "top-k"), parts)
    rows.append(finding("light faults: best on the straight (0;1) purely reactive, on the curve (1;0) purely "
                         "deliberative; (0,8;0,2) second best in both",
                         f"{mode}: straight best {names(ranked(ls)[:3])}; curve best {names(ranked(lc)[:3])}; "
                         f"(0,8;0,2) ranks {ranked(ls).index(0.8) + 1 if 0.8 in ls else '-'} and "
                         f"{ranked(lc).index(0.8) + 1 if 0.8 in lc else '-'} of {len(pairs)}", v,
                         "" if v.agree == "yes" else "light noise "
                         f"(±{FAULTS['light'].noise_amp_m_s * 1000:g} mm/s) barely moves any pair off the line: the "
                         "ranking is decided by sub-millimetre differences"))
    ss, sc = mean_rms("straight", "severe"), mean_rms("curve", "severe")
    mx_open = res("straight", "severe")["values"]["1"]["max_error_m"]["median"]
    v = verdict(("best", "near-edge"), [
        part(f"(1;0) the worst on the {t}", ranked(d)[-1] == 1.0 and 1.0 not in res(t, "severe")["equivalent"],
             f"rank {ranked(d).index(1.0) + 1} of {len(d)}") for t, d in (("straight", ss), ("curve", sc))]
        + [part("close to the edge on the straight", ON_LINE_M / EDGE_FACTOR <= mx_open <= ON_LINE_M * EDGE_FACTOR,
                f"median max error {mm(mx_open)}")])
    rows.append(finding("severe faults: (1;0) purely deliberative is bad, 'coming close to the edge of the track'",
                         f"{mode}: (1;0) max error median {mm(mx_open)} on the straight (on track in "
                         f"{pct(res('straight', 'severe')['values']['1']['on_track'])} of seeds); ranks "
                         f"{ranked(ss).index(1.0) + 1} and {ranked(sc).index(1.0) + 1} of {len(pairs)} on the "
                         "straight and the curve", v,
                         "with the severe fault as the SPEC reads it "
                         f"(+{FAULTS['severe'].bias_right_m_s:g} m/s on one wheel, "
                         f"±{FAULTS['severe'].noise_amp_m_s:g} m/s noise) open loop drifts far beyond the line's edge, "
                         "not 'close to' it; the thesis' fault unit is not stated (see the fault-scale sensitivity)"
                         if mx_open > ON_LINE_M * EDGE_FACTOR else ""))
    v = verdict("top-k", top_k(ss, [0.0, 0.5, 0.3, 0.2], "on the straight") + top_k(sc, [0.9, 0.6, 0.8], "on the curve"))
    rows.append(finding("severe faults, best pairs: straight (0;1), (0,5;0,5), (0,3;0,7), (0,2;0,8); curve "
                         "(0,9;0,1), (0,6;0,4), (0,8;0,2)",
                         f"{mode}: straight {names(ranked(ss)[:4])}; curve {names(ranked(sc)[:3])}", v,
                         "" if v.agree == "yes" else "with seeds, neighbouring pairs differ by less than their "
                                                     "spread over seeds"))
    total = {p: ls[p] + lc[p] + ss[p] + sc[p] for p in pairs}
    v = verdict("top-k", top_k(total, [0.8, 0.3, 0.5, 0.9], "summed"))
    rows.append(finding("sum over the four runs: (0,8;0,2), (0,3;0,7), (0,5;0,5), (0,9;0,1) stand out",
                         f"{mode}: lowest summed mean error {names(ranked(total)[:4])}", v))
    oc = {p: res("composite", "severe")["values"][f"{p:g}"]["on_track"] for p in pairs}
    keep = [p for p in pairs if oc[p] >= SEED_SHARE]
    v = verdict("on-line", [part(f"{pair_name(p)} keeps it", oc[p] >= SEED_SHARE, pct(oc[p])) for p in (0.8, 0.9)
                            if p in oc]
                + [part("no other pair keeps it", not set(keep) - {0.8, 0.9}, f"kept by {names(keep) or 'none'}")])
    rows.append(finding("composite track, severe faults, K_R = 10: only (0,8;0,2) and (0,9;0,1) keep the maximum "
                         "error under 0.01 m",
                         f"{mode}: share of seeds within 0.01 m — " + ", ".join(f"{pair_name(p)} {pct(oc[p])}"
                                                                              for p in pairs),
                         v, "" if v.agree == "yes" else _composite_why(mode, keep, pairs)))
    return rows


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
