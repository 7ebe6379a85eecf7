"""Experiment 6: the behaviour weights (P_goal, P_line) from (0, 1) to (1, 0), on the straight, the
curve and the composite track (thesis Fig. 4.21–4.26).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..execution.weights import TABLE_4_6, SchemaWeights
from ..simulation.engine import simulate
from ..simulation.params import FAULTS
from .protocol import (
    MODES_TEXT,
    ReproduceConfig,
    both_modes_behaviours,
    finding,
    idealised_config,
    realistic_config,
    sensor_lead_text,
    test_track,
    trace,
    track_xy,
)
from .stats import mm, pct, summary_stats
from .sweeps import pair_name, sweep, weight_pairs
from .verdicts import EDGE_FACTOR, ON_LINE_M, PANELS, SEED_SHARE, markedly_best, part, verdict

__all__ = ["THESIS_K_R", "weight_runs", "weight_findings", "median_seed", "exp_weight_sweep"]


#: The thesis' K_R per track in the weight sweeps.
THESIS_K_R = {"straight": 5.0, "curve": 12.0, "composite": 10.0}


def weight_runs(
    cfg: ReproduceConfig, mode: str, pairs: list[float], fault_scale: float = 1.0
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The weight sweep of one mode: straight and curve (light, severe), composite (severe)."""
    out, rows = {}, []
    for track, faults in (
        ("straight", ("light", "severe")),
        ("curve", ("light", "severe")),
        ("composite", ("severe",)),
    ):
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
    # the composite track's trajectory with (0.8, 0.2), severe faults, both modes: the representative seed
    # (the median maximum error of the sweep's seeds), not the first, which may be an outlier
    _, path, plan = test_track("composite")
    traj = {}
    for mode in ("idealised", "realistic"):
        conf = (idealised_config if mode == "idealised" else realistic_config)(0.02)
        seed = median_seed([r for r in rows if r["track"] == "composite" and r["mode"] == mode and r["p_goal"] == 0.8])
        res = simulate(
            plan,
            path,
            seeds=[seed],
            k_r=10.0,
            weights=SchemaWeights.free_path(0.8, 0.2),
            faults=cfg.fault("severe"),
            config=conf,
        )
        traj[mode] = trace(res) | {"seed": seed, "max_error_m": float(res.max_error_m[0])}
    findings = []
    for mode in ("idealised", "realistic"):
        findings += weight_findings(out, mode, pairs, len(cfg.seeds))
    asuro = _asuro_runs(cfg)
    findings.append(_asuro_finding(asuro, len(cfg.seeds)))
    return {
        "title": "Behaviour weights (P_goal, P_line) (Fig. 4.21–4.26)",
        "protocol": "(P_goal, P_line) from (0, 1) to (1, 0) — "
        + ", ".join(pair_name(p) for p in pairs)
        + " — on the straight (K_R = 5) and the curve (K_R = 12) with light and severe faults, then the "
        "composite track (straight, curve, straight, curve, straight) with severe faults and K_R = 10. "
        "All pairs × faults × seeds of a track in one batched simulation.",
        "behaviours": both_modes_behaviours(),
        "modes": "both: " + MODES_TEXT["idealised"] + "; " + MODES_TEXT["realistic"] + ". Fig. 4.26-style "
        "trajectories: the seed of the median maximum error.",
        "parameters": {
            "p_goal": pairs,
            "k_r": thesis_kr,
            "faults": {"straight": ["light", "severe"], "curve": ["light", "severe"], "composite": ["severe"]},
            "seeds": list(cfg.seeds),
            "noise_hold_s": cfg.noise_hold_s,
        },
        "results": out | {"asuro_straight": asuro},
        "findings": findings,
        "tables": {"weight_sweep": rows},
        "series": {"p_goal": pairs, "composite_track": track_xy(path, 2), "composite_runs": traj},
    }


def _asuro_runs(cfg: ReproduceConfig) -> dict[str, Any]:
    """§4.6, Fig. 4.27: the ASURO on a straight with K_R = 10 and Table 4.6's weights — the realistic robot on
    the straight test track, light and severe faults, every seed."""
    _, path, plan = test_track("straight")
    out = {}
    for fault in ("light", "severe"):
        res = simulate(
            plan,
            path,
            seeds=list(cfg.seeds),
            k_r=10.0,
            weights=TABLE_4_6,
            faults=cfg.fault(fault),
            config=realistic_config(),
        )
        out[fault] = {
            "on_track": float(np.mean(res.max_error_m <= ON_LINE_M)),
            "max_error_m": summary_stats(res.max_error_m),
            "completed": float(np.mean(res.completed)),
        }
    return out


def _asuro_finding(asuro: dict[str, Any], n_seeds: int) -> dict[str, str]:
    v = verdict(
        "on-line", [part(f"{f} faults", a["on_track"] >= SEED_SHARE, pct(a["on_track"])) for f, a in asuro.items()]
    )
    return finding(
        "§4.6, Fig. 4.27: the real ASURO on a straight 2 cm track with K_R = 10 and Table 4.6's weights "
        "stayed on the track in every test",
        f"the matching simulation (realistic robot, {n_seeds} seeds, the 5 m straight): "
        + "; ".join(
            f"{f} faults: on track in {pct(a['on_track'])}, max error median "
            f"{mm(a['max_error_m']['median'])} (p90 {mm(a['max_error_m']['p90'])})"
            for f, a in asuro.items()
        ),
        v,
        "the thesis gives neither the track's length nor the number of tests; our faults stand for the real robot's",
    )


def median_seed(rows: list[dict[str, Any]]) -> int:
    """The seed whose maximum error is the median of ``rows`` (the lower middle of an even count).

    >>> median_seed([{"seed": 1, "max_error_m": 0.098}, {"seed": 2, "max_error_m": 0.029},
    ...              {"seed": 3, "max_error_m": 0.03}])
    3
    """
    ranked = sorted(rows, key=lambda r: (r["max_error_m"], r["seed"]))
    return int(ranked[(len(ranked) - 1) // 2]["seed"])


def weight_findings(out: dict, mode: str, pairs: list[float], n_seeds: int | None = None) -> list[dict[str, str]]:
    """The weight sweep's five claims, each decided by its rule on both of the thesis' panels
    (:mod:`~topotrack.experiments.verdicts`); ``n_seeds``: the seeds behind each mean (the significance rules)."""

    def panel(track, f, pn):
        return out[f"{mode}/{track}"][f]["panels"][pn]

    def means(track, f, pn):
        return {p: panel(track, f, pn)["means"][f"{p:g}"] for p in pairs}

    def names(ps):
        return ", ".join(pair_name(p) for p in ps)

    def ranked(d):
        return sorted(d, key=d.get)

    def top_k(d, claimed, label, pn):  # each claimed pair that was run: among the k lowest means
        claimed = [p for p in claimed if p in d]
        return [
            part(
                f"{pair_name(p)} top {len(claimed)} {label}",
                p in ranked(d)[: len(claimed)],
                f"rank {ranked(d).index(p) + 1}",
                panel=pn,
            )
            for p in claimed
        ]

    rows = [_light_finding(mode, pairs, panel, means, n_seeds)]
    ss, sc = (means(t, "severe", "eq. 4.1") for t in ("straight", "curve"))
    mx_open = out[f"{mode}/straight"]["severe"]["values"]["1"]["max_error_m"]["median"]
    v = verdict(
        ("best", "near-edge"),
        [
            part(
                f"(1;0) the worst on the {t}",
                ranked(means(t, "severe", pn))[-1] == 1.0 and 1.0 not in panel(t, "severe", pn)["equivalent"],
                f"rank {ranked(means(t, 'severe', pn)).index(1.0) + 1} of {len(pairs)}",
                panel=pn,
            )
            for t in ("straight", "curve")
            for pn in PANELS
        ]
        + [
            part(
                "close to the edge on the straight",
                ON_LINE_M / EDGE_FACTOR <= mx_open <= ON_LINE_M * EDGE_FACTOR,
                f"median max error {mm(mx_open)}",
            )
        ],
        n_seeds=n_seeds,
    )
    rows.append(
        finding(
            "severe faults: (1;0) purely deliberative is bad, 'coming close to the edge of the track'",
            f"{mode}: (1;0) max error median {mm(mx_open)} on the straight (on track in "
            f"{pct(out[f'{mode}/straight']['severe']['values']['1']['on_track'])} of seeds); ranks "
            f"{ranked(ss).index(1.0) + 1} and {ranked(sc).index(1.0) + 1} of {len(pairs)} on the "
            "straight and the curve (eq. 4.1)",
            v,
            "with the severe fault as the SPEC reads it "
            f"(+{FAULTS['severe'].bias_right_m_s:g} m/s on one wheel, "
            f"±{FAULTS['severe'].noise_amp_m_s:g} m/s noise) open loop drifts far beyond the line's edge, "
            "not 'close to' it; the thesis' fault unit is not stated (see the fault-scale sensitivity)"
            if mx_open > ON_LINE_M * EDGE_FACTOR
            else "",
        )
    )
    v = verdict(
        "top-k",
        [
            x
            for pn in PANELS
            for x in top_k(means("straight", "severe", pn), [0.0, 0.5, 0.3, 0.2], "on the straight", pn)
            + top_k(means("curve", "severe", pn), [0.9, 0.6, 0.8], "on the curve", pn)
        ],
    )
    eq = {t: panel(t, "severe", "eq. 4.1")["equivalent"] for t in ("straight", "curve")}
    rows.append(
        finding(
            "severe faults, best pairs: straight (0;1), (0,5;0,5), (0,3;0,7), (0,2;0,8); curve "
            "(0,9;0,1), (0,6;0,4), (0,8;0,2)",
            f"{mode}: "
            + "; ".join(
                f"{pn}: straight {names(ranked(means('straight', 'severe', pn))[:4])}, "
                f"curve {names(ranked(means('curve', 'severe', pn))[:3])}"
                for pn in PANELS
            ),
            v,
            ""
            if v.agree == "yes"
            else "pairs not significantly worse than the best (eq. 4.1): "
            + "; ".join(f"{t} {names(e)} ({len(e)} of {len(pairs)})" for t, e in eq.items()),
        )
    )
    rows.append(_sum_finding(mode, pairs, means, top_k))
    rows.append(_composite_finding(out, mode, pairs))
    return rows


def _names(ps) -> str:
    return ", ".join(pair_name(p) for p in ps)


def _sum_finding(mode, pairs, means, top_k) -> dict[str, str]:
    """Fig. 4.23's claim: the pairs whose mean error summed over the four runs stands out, on both panels."""
    total = {
        pn: {p: sum(means(t, f, pn)[p] for t in ("straight", "curve") for f in ("light", "severe")) for p in pairs}
        for pn in PANELS
    }
    v = verdict("top-k", [x for pn in PANELS for x in top_k(total[pn], [0.8, 0.3, 0.5, 0.9], "summed", pn)])
    return finding(
        "sum over the four runs (Fig. 4.23): (0,8;0,2), (0,3;0,7), (0,5;0,5), (0,9;0,1) stand out",
        f"{mode}: lowest summed mean error "
        + "; ".join(f"{pn} {_names(sorted(t, key=t.get)[:4])}" for pn, t in total.items()),
        v,
    )


def _composite_finding(out: dict, mode: str, pairs: list[float]) -> dict[str, str]:
    """The composite track's claim: only (0,8;0,2) and (0,9;0,1) keep the maximum error on the line."""
    oc = {p: out[f"{mode}/composite"]["severe"]["values"][f"{p:g}"]["on_track"] for p in pairs}
    keep = [p for p in pairs if oc[p] >= SEED_SHARE]
    v = verdict(
        "on-line",
        [part(f"{pair_name(p)} keeps it", oc[p] >= SEED_SHARE, pct(oc[p])) for p in (0.8, 0.9) if p in oc]
        + [part("no other pair keeps it", not set(keep) - {0.8, 0.9}, f"kept by {_names(keep) or 'none'}")],
    )
    return finding(
        "composite track, severe faults, K_R = 10: only (0,8;0,2) and (0,9;0,1) keep the maximum error under 0.01 m",
        f"{mode}: share of seeds within 0.01 m — " + ", ".join(f"{pair_name(p)} {pct(oc[p])}" for p in pairs),
        v,
        "" if v.agree == "yes" else _composite_why(mode, keep, pairs),
    )


def _light_finding(mode, pairs, panel, means, n_seeds) -> dict[str, str]:
    """Light faults: (0;1) best on the straight, (1;0) markedly better on the curve, (0,8;0,2) second in both."""

    def rank(d, p):
        return sorted(d, key=d.get).index(p) + 1

    parts = []
    for pn in PANELS:
        eq = panel("straight", "light", pn)["equivalent"]
        parts.append(
            part(
                "(0;1) best on the straight",
                0.0 in eq,
                "not significantly worse: " + ", ".join(pair_name(p) for p in eq),
                panel=pn,
            )
        )
        lc = means("curve", "light", pn)
        second = sorted(v for p, v in lc.items() if p != 1.0)[0] if len(lc) > 1 else math.nan
        parts.append(
            part(
                "(1;0) markedly better on the curve",
                markedly_best(lc, 1.0),
                f"rank {rank(lc, 1.0)}, the best other pair at ×{second / lc[1.0]:.2f} of it" if 1.0 in lc else "",
                panel=pn,
            )
        )
        if 0.8 in lc:
            parts += [
                part(
                    f"(0,8;0,2) second best on the {t}",
                    rank(means(t, "light", pn), 0.8) <= 2,
                    f"rank {rank(means(t, 'light', pn), 0.8)}",
                    panel=pn,
                )
                for t in ("straight", "curve")
            ]
    v = verdict(("best", "markedly", "top-k"), parts, n_seeds=n_seeds)
    spread = {
        t: (max(means(t, "light", "eq. 4.1").values()) / min(means(t, "light", "eq. 4.1").values()))
        for t in ("straight", "curve")
    }
    lc = means("curve", "light", "eq. 4.1")
    ls = means("straight", "light", "eq. 4.1")
    return finding(
        "light faults: best on the straight (0;1) purely reactive, on the curve (1;0) purely deliberative "
        "'markedly better' ('expressivamente melhor'); (0,8;0,2) second best in both",
        f"{mode}: "
        + "; ".join(
            f"{pn}: straight best {', '.join(pair_name(p) for p in sorted(d, key=d.get)[:3])}, "
            f"curve best {', '.join(pair_name(p) for p in sorted(c, key=c.get)[:3])}"
            for pn, d, c in ((pn, means("straight", "light", pn), means("curve", "light", pn)) for pn in PANELS)
        ),
        v,
        ""
        if v.agree == "yes"
        else f"mean eq. 4.1 error, worst pair ÷ best pair: straight ×{spread['straight']:.1f}, curve "
        f"×{spread['curve']:.1f}; "
        f"on the curve (1;0) is ×{lc[1.0] / min(lc.values()):.2f} the best and (0;1) "
        f"×{lc[0.0] / min(lc.values()):.2f}; "
        f"on the straight (0;1) is ×{ls[0.0] / min(ls.values()):.2f} and (1;0) ×{ls[1.0] / min(ls.values()):.2f}"
        if 0.0 in lc and 1.0 in lc
        else "",
    )


def _composite_why(mode: str, keep: list[float], pairs: list[float]) -> str:
    lost = [p for p in pairs if p not in keep]
    text = (
        f"held by {', '.join(pair_name(p) for p in keep) or 'no pair'}; not by "
        f"{', '.join(pair_name(p) for p in lost) or 'none'}. "
    )
    if mode == "idealised":
        return text + (
            "The severe fault's constant bias on one wheel is corrected only by the line term "
            "(P_line·K_R); with the true offset at the axle and no damping, the more weight on "
            "follow-goal, the further the bias pushes the robot. The outcome depends strongly on the "
            "noise hold time (see the sensitivity section)."
        )
    return text + (
        "Our robot's PI speed loop rejects the motor noise (the encoders see it), leaving the unseen "
        f"bias for the line term to correct; the sensors {sensor_lead_text()} ahead of the axle damp "
        "the loop. The thesis' Simulink model had motors and a speed loop too (DD&GP's PMDC Motor and "
        "Dual PID blocks, §4.1) but fed follow-line the true distance to the path from its CDRT block "
        "(§4.5), not sensors ahead of the axle."
    )
