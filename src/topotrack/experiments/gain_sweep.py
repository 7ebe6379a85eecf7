"""Experiment 5: the reactive gain K_R = 1…15, follow-line only, on the straight and the curve,
with light and severe faults (thesis Fig. 4.19–4.20).
"""

from __future__ import annotations

from typing import Any

from .protocol import MODES_TEXT, ReproduceConfig, finding
from .stats import mm, pct, ranges
from .sweeps import gain_values, sweep
from .verdicts import not_compared, part, verdict

__all__ = ["exp_gain_sweep"]


def exp_gain_sweep(cfg: ReproduceConfig) -> dict[str, Any]:
    gains = gain_values(cfg)
    out, rows = {}, []
    for mode in ("idealised", "realistic"):
        for track in ("straight", "curve"):
            r = sweep(cfg, track, mode, gains, "k_r", ("light", "severe"))
            out[f"{mode}/{track}"] = r["by_fault"] | {"robots": r["robots"], "wall_s": r["wall_s"]}
            rows += r["rows"]
    findings = []
    for mode in ("idealised", "realistic"):
        for track, thesis_best in (("straight", 5.0), ("curve", 12.0)):
            bf = out[f"{mode}/{track}"]
            best = {f: bf[f]["best"] for f in ("light", "severe")}
            sp = {f: bf[f]["best_per_seed"] for f in ("light", "severe")}
            eq = {f: bf[f]["equivalent"] for f in ("light", "severe")}
            v = verdict("best", [part(f"{f} faults", thesis_best in eq[f], f"not significantly worse: {ranges(eq[f])}")
                                 for f in best])
            findings.append(finding(
                f"best K_R on the {'5 m straight' if track == 'straight' else '2 m radius curve'}: {thesis_best:g} "
                "(Fig. 4.19–4.20)",
                f"{mode}: " + "; ".join(f"{f} faults {best[f]:g}, not significantly worse: {ranges(eq[f])} "
                                        f"(each seed's own best: median {sp[f]['median']:g}, p10–p90 "
                                        f"{sp[f]['p10']:g}–{sp[f]['p90']:g})" for f in best),
                v, "" if v.agree == "yes" else _gain_why(mode, bf)))
    for mode in ("idealised", "realistic"):
        cases = {f"{track} {f}": out[f"{mode}/{track}"][f] for track in ("straight", "curve") for f in ("light", "severe")}
        ratio = {k: c["values"]["10"]["rms_error_m"]["mean"] / c["values"][f"{c['best']:g}"]["rms_error_m"]["mean"]
                 for k, c in cases.items()}
        worst = {g: max(c["values"][f"{g:g}"]["rms_error_m"]["mean"] / c["values"][f"{c['best']:g}"]["rms_error_m"]["mean"]
                        for c in cases.values()) for g in gains}
        minimax = min(worst, key=worst.get)
        v = verdict("best", [part(k, 10.0 in c["equivalent"], f"not significantly worse: {ranges(c['equivalent'])}")
                             for k, c in cases.items()])
        findings.append(finding(
            "K_R = 10 is good in all four cases (5 and 12 excellent in two, poor in the others)",
            f"{mode}: mean eq. 4.1 error at K_R = 10 ÷ at the best K_R — "
            + ", ".join(f"{k} {x:.2f}" for k, x in ratio.items())
            + f"; the gain closest to the best in its worst case: K_R = {minimax:g} (within {worst[minimax]:.2f}×)",
            v, "" if v.agree == "yes" else f"K_R = {minimax:g}, not 10, is the compromise of these four cases"))
    prog = {g: out["realistic/straight"]["light"]["values"][f"{g:g}"]["progress_share"]["median"] for g in gains}
    prog_i = {g: out["idealised/straight"]["light"]["values"][f"{g:g}"]["progress_share"]["median"] for g in gains}
    findings.append(finding(
        "(not in the thesis) how far the robot gets: V_M is at the 0.30 m/s limit on the straight, so eq. 3.15–3.16 "
        "clamped can only slow one wheel — every correction costs speed",
        "share of the 5 m covered in the plan's time (idealised) / before the odometry says 'done' (realistic), "
        "light faults: " + ", ".join(f"K_R {g:g}: {pct(prog_i[g])} / {pct(prog[g])}" for g in gains
                                     if g in (1.0, 5.0, 10.0, 15.0)),
        not_compared("not a claim of the thesis"), "a high gain turns line following into a zig-zag of one wheel stopping; the wheels' odometry "
               "counts the zig-zag, so the robot stops short"))
    return {
        "title": "Reactive gain K_R (Fig. 4.19, 4.20)",
        "protocol": "Follow-line only, weights (P_goal, P_line) = (0, 1), K_R = " + ", ".join(f"{g:g}" for g in gains)
                    + ", on the 5 m straight and the 2 m radius quarter circle, light and severe faults; all "
                      "gains × faults × seeds of a track in one batched simulation. Best K_R = lowest mean eq. 4.1 "
                      "error over seeds; 'per seed' = the spread of each seed's own best K_R.",
        "modes": "both: " + MODES_TEXT["idealised"] + "; " + MODES_TEXT["realistic"] + ".",
        "parameters": {"k_r": gains, "faults": ["light", "severe"], "weights": [0, 1], "seeds": list(cfg.seeds),
                       "noise_hold_s": cfg.noise_hold_s, "gain_width_m": 0.02},
        "results": out, "findings": findings, "tables": {"gain_sweep": rows}, "series": {"k_r": gains},
    }


def _gain_why(mode: str, by_fault: dict[str, Any]) -> str:
    worst = max(v["max_error_m"]["max"] for f in ("light", "severe") for v in by_fault[f]["values"].values())
    wide = any(len(by_fault[f]["equivalent"]) > 1 for f in ("light", "severe"))
    return (("gains in the 'not significantly worse' set cannot be told apart with these seeds, and a single run "
             "(as in the thesis) may pick any of them; " if wide else "") + _gain_mode_why(mode, worst))


def _gain_mode_why(mode: str, worst_m: float) -> str:
    if mode == "idealised":
        return ("the CDRT offset at the axle leaves the proportional law undamped: larger K_R oscillates "
                "faster, and which gain 'wins' depends on the noise realisation (see the per-seed spread)")
    return ("the PI speed loop rejects the motor noise (the encoders see it), so only the unseen bias is left "
            "to correct, and a higher gain mostly adds the line sensors' quantisation limit cycle: the lowest "
            f"gain wins under severe faults; the largest error of any run on this track is {mm(worst_m)}")
