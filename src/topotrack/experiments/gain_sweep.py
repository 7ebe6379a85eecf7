"""Experiment 5: the reactive gain K_R = 1…15, follow-line only, on the straight and the curve,
with light and severe faults (thesis Fig. 4.19–4.20).
"""

from __future__ import annotations

from typing import Any

from .protocol import MODES_TEXT, ReproduceConfig, both_modes_behaviours, finding
from .stats import mm, pct, ranges
from .sweeps import gain_values, sweep
from .verdicts import GOOD_FACTOR, PANELS, good, not_compared, part, verdict

#: The fault levels the gain sweep runs.
FAULT_LEVELS = ("light", "severe")

__all__ = ["exp_gain_sweep"]


def exp_gain_sweep(cfg: ReproduceConfig) -> dict[str, Any]:
    gains = gain_values(cfg)
    out, rows = {}, []
    for mode in ("idealised", "realistic"):
        for track in ("straight", "curve"):
            r = sweep(cfg, track, mode, gains, "k_r", FAULT_LEVELS)
            out[f"{mode}/{track}"] = r["by_fault"] | {"robots": r["robots"], "wall_s": r["wall_s"]}
            rows += r["rows"]
    findings = [
        _best_finding(out, mode, track, thesis_best, len(cfg.seeds))
        for mode in ("idealised", "realistic")
        for track, thesis_best in (("straight", 5.0), ("curve", 12.0))
    ]
    findings += [_ten_finding(out, mode, gains, len(cfg.seeds)) for mode in ("idealised", "realistic")]
    prog = {g: out["realistic/straight"]["light"]["values"][f"{g:g}"]["progress_share"]["median"] for g in gains}
    prog_i = {g: out["idealised/straight"]["light"]["values"][f"{g:g}"]["progress_share"]["median"] for g in gains}
    findings.append(
        finding(
            "(not in the thesis) how far the robot gets: V_M is at the 0.30 m/s limit on the straight, so "
            "eq. 3.15–3.16 "
            "clamped can only slow one wheel — every correction costs speed",
            "share of the 5 m covered in the plan's time (idealised) / before the odometry says 'done' (realistic), "
            "light faults: "
            + ", ".join(f"K_R {g:g}: {pct(prog_i[g])} / {pct(prog[g])}" for g in gains if g in (1.0, 5.0, 10.0, 15.0)),
            not_compared("not a claim of the thesis"),
            "a high gain turns line following into a zig-zag of one wheel stopping; the wheels' odometry "
            "counts the zig-zag, so the robot stops short",
        )
    )
    return {
        "title": "Reactive gain K_R (Fig. 4.19, 4.20)",
        "protocol": "Follow-line only, weights (P_goal, P_line) = (0, 1), K_R = "
        + ", ".join(f"{g:g}" for g in gains)
        + ", on the 5 m straight and the 2 m radius quarter circle, light and severe faults; all "
        "gains × faults × seeds of a track in one batched simulation. Best K_R = lowest mean eq. 4.1 "
        "error over seeds; 'per seed' = the spread of each seed's own best K_R.",
        "behaviours": both_modes_behaviours(),
        "modes": "both: " + MODES_TEXT["idealised"] + "; " + MODES_TEXT["realistic"] + ".",
        "parameters": {
            "k_r": gains,
            "faults": ["light", "severe"],
            "weights": [0, 1],
            "seeds": list(cfg.seeds),
            "noise_hold_s": cfg.noise_hold_s,
            "gain_width_m": 0.02,
        },
        "results": out,
        "findings": findings,
        "tables": {"gain_sweep": rows},
        "series": {"k_r": gains},
    }


def _best_finding(out: dict[str, Any], mode: str, track: str, thesis_best: float, n_seeds: int) -> dict[str, str]:
    """'best K_R on the straight 5, on the curve 12', on both panels and both fault levels."""
    bf = out[f"{mode}/{track}"]
    v = verdict(
        "best",
        [
            part(
                f"{f} faults",
                thesis_best in bf[f]["panels"][pn]["equivalent"],
                f"not significantly worse: {ranges(bf[f]['panels'][pn]['equivalent'])}",
                panel=pn,
            )
            for f in FAULT_LEVELS
            for pn in PANELS
        ],
        n_seeds=n_seeds,
    )
    return finding(
        f"best K_R on the {'5 m straight' if track == 'straight' else '2 m radius curve'}: {thesis_best:g} "
        "(Fig. 4.19–4.20, both panels)",
        f"{mode}: "
        + "; ".join(
            f"{f} faults "
            + ", ".join(
                f"{pn} best {c['best']:g} (not significantly worse: {ranges(c['equivalent'])}; "
                f"each seed's own best: median {c['best_per_seed']['median']:g}, p10–p90 "
                f"{c['best_per_seed']['p10']:g}–{c['best_per_seed']['p90']:g})"
                for pn, c in bf[f]["panels"].items()
            )
            for f in FAULT_LEVELS
        ),
        v,
        "" if v.agree == "yes" else _gain_why(mode, bf),
    )


def _means(panel: dict[str, Any]) -> dict[float, float]:
    return {float(k): x for k, x in panel["means"].items()}


def _ten_finding(out: dict[str, Any], mode: str, gains: list[float], n_seeds: int) -> dict[str, str]:
    """'K_R = 10 good in all four; 5 and 12 excellent in two, poor in the others', on both panels."""
    cases = {
        f"{track} {f}": out[f"{mode}/{track}"][f]["panels"] for track in ("straight", "curve") for f in FAULT_LEVELS
    }
    parts, ratios = [], {}
    for pn in PANELS:
        ratios[pn] = {k: _means(c[pn])[10.0] / min(_means(c[pn]).values()) for k, c in cases.items()}
        parts += [
            part(f"10 good on the {k}", good(_means(c[pn]), 10.0), f"{ratios[pn][k]:.2f}× the best", panel=pn)
            for k, c in cases.items()
        ]
        for g in (5.0, 12.0):
            if g not in gains:
                continue
            exc = [k for k, c in cases.items() if g in c[pn]["equivalent"]]
            others = [k for k in cases if k not in exc]
            poor = [k for k in others if not good(_means(cases[k][pn]), g)]
            parts += [
                part(
                    f"{g:g} excellent in two",
                    len(exc) == 2,
                    f"not significantly worse than the best on {', '.join(exc) or 'none'}",
                    panel=pn,
                ),
                part(
                    f"{g:g} poor in the others",
                    bool(others) and poor == others,
                    f"beyond ×{GOOD_FACTOR:g} of the best on {', '.join(poor) or 'none'} of "
                    f"{', '.join(others) or 'none'}",
                    panel=pn,
                ),
            ]
    worst = {
        g: max(_means(c["eq. 4.1"])[g] / min(_means(c["eq. 4.1"]).values()) for c in cases.values()) for g in gains
    }
    minimax = min(worst, key=worst.get)
    v = verdict(("good", "best"), parts, n_seeds=n_seeds)
    return finding(
        "K_R = 10 is good in all four cases; 5 and 12 excellent in two, poor in the others (§4.6, both panels)",
        f"{mode}: mean error at K_R = 10 ÷ at the best K_R — "
        + "; ".join(f"{pn}: " + ", ".join(f"{k} {x:.2f}" for k, x in r.items()) for pn, r in ratios.items())
        + f"; the gain closest to the best in its worst case (eq. 4.1): K_R = {minimax:g} (within "
        f"{worst[minimax]:.2f}×)",
        v,
        "" if v.agree == "yes" else f"K_R = {minimax:g} is the compromise of these four cases on eq. 4.1",
    )


def _gain_why(mode: str, by_fault: dict[str, Any]) -> str:
    worst = max(v["max_error_m"]["max"] for f in ("light", "severe") for v in by_fault[f]["values"].values())
    wide = any(len(by_fault[f]["equivalent"]) > 1 for f in ("light", "severe"))
    return (
        "gains in the 'not significantly worse' set cannot be told apart with these seeds, and a single run "
        "(as in the thesis) may pick any of them; "
        if wide
        else ""
    ) + _gain_mode_why(mode, worst)


def _gain_mode_why(mode: str, worst_m: float) -> str:
    if mode == "idealised":
        return (
            "the CDRT offset at the axle leaves the proportional law undamped: larger K_R oscillates "
            "faster, and which gain 'wins' depends on the noise realisation (see the per-seed spread)"
        )
    return (
        "the PI speed loop rejects the motor noise (the encoders see it), so only the unseen bias is left "
        "to correct, and a higher gain mostly adds the line sensors' quantisation limit cycle: the lowest "
        f"gain wins under severe faults; the largest error of any run on this track is {mm(worst_m)}"
    )
