"""Beyond the thesis: its future work's follow-line laws side by side with eq. 3.15–3.16, and the missions'
robustness as the faults grow.

Chapter 5 proposes "outros ajustes do erro de posição … PI, PD, PID, robusto, adaptativo … ou métodos
de estimação". ``simulation.kernel.line_laws`` has PD, PID and a Kalman estimate of the line offset;
here each runs (realistic mode, Table 4.6 weights) on the three test tracks, light and severe
faults, its gains swept, and on the missions (the seven transports and the factory tour,
dynamic mode, severe faults, the missions' controller). One declared rule decides a new default:
a law replaces P only if, at its best gains, its mean eq. 4.1 error is lower on every track ×
fault row and it reaches the goal on the line in at least as many mission runs, on the run's seeds and
again on seeds it was not chosen on. The fault campaign drives the missions at 0 to 2 times the
severe faults, with P, the best new law, and P with the thesis' open rotations and no search.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..execution.weights import SchemaWeights
from ..maps import load_map
from ..missions import MissionOptions, run_inspection, run_transport
from ..simulation import simulate
from .drives import TRANSPORT_CASES
from .protocol import (
    FACTORY_TOUR,
    LEFT_TRACK_M,
    ReproduceConfig,
    behaviours,
    behaviours_text,
    finding,
    missions_sim,
    realistic_config,
    test_track,
    thesis_controller,
)
from .stats import mm, pct
from .verdicts import not_compared

__all__ = ["exp_line_laws", "LAW_GAINS"]

#: each law's swept settings: (label, SimConfig fields); K_R is swept for every one
LAW_GAINS = {
    "p": [("P", {})],
    "pd": [(f"PD T_d={td:g}", {"line_td_s": td}) for td in (0.02, 0.05, 0.1)],
    "pid": [(f"PID T_d=0.05 T_i={ti:g}", {"line_td_s": 0.05, "line_ti_s": ti}) for ti in (0.5, 1.0, 2.0)],
    "kalman": [(f"Kalman T_d={td:g}", {"line_td_s": td}) for td in (0.0, 0.02, 0.05)],
}
K_RS = (5.0, 10.0, 15.0)
#: the confirmation seeds are the run's seeds plus this
CONFIRM_OFFSET = 1000
TRACKS = ("straight", "curve", "composite")


def _settings(cfg: ReproduceConfig) -> dict[str, list[tuple[str, dict[str, Any]]]]:
    """The swept settings (``--quick``: each law's first)."""
    return {law: s[:1] for law, s in LAW_GAINS.items()} if cfg.quick else LAW_GAINS


def _track_rows(
    cfg: ReproduceConfig, settings: dict[str, list[tuple[str, dict[str, Any]]]] | None = None
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Every law × setting × K_R × fault × seed on the three tracks; mean eq. 4.1 error and on-track share."""
    seeds = list(cfg.seeds)
    k_rs = (10.0,) if cfg.quick else K_RS
    out: dict[str, Any] = {}
    rows = []
    for track in TRACKS:
        _, path, plan = test_track(track)
        for fault in ("light", "severe"):
            for law, law_settings in (settings or _settings(cfg)).items():
                for label, kw in law_settings:
                    conf = realistic_config().with_controller(line_law=law, **kw)
                    grid = [(k, s) for k in k_rs for s in seeds]
                    r = simulate(
                        plan,
                        path,
                        seeds=[s for _, s in grid],
                        k_r=[k for k, _ in grid],
                        faults=cfg.fault(fault),
                        config=conf,
                        weights=SchemaWeights.free_path(0.8, 0.2),
                    )
                    for ki, k in enumerate(k_rs):
                        sl = slice(ki * len(seeds), (ki + 1) * len(seeds))
                        row = {
                            "track": track,
                            "faults": fault,
                            "law": law,
                            "setting": label,
                            "k_r": k,
                            "rms_mean_m": float(r.rms_error_m[sl].mean()),
                            "max_error_median_m": float(np.median(r.max_error_m[sl])),
                            "on_track": float(np.mean(r.max_error_m[sl] <= LEFT_TRACK_M)),
                        }
                        rows.append(row)
    for track in TRACKS:
        for fault in ("light", "severe"):
            cell = [r for r in rows if r["track"] == track and r["faults"] == fault]
            out[f"{track}/{fault}"] = {
                law: min((r for r in cell if r["law"] == law), key=lambda r: r["rms_mean_m"]) for law in LAW_GAINS
            }
    return out, rows


def _missions(
    cfg: ReproduceConfig, law: str, kw: dict[str, Any], scale: float, thesis: bool = False, fault: str = "severe"
) -> dict[str, float]:
    """The seven transports and the tour, dynamic mode, ``scale`` × ``fault``: share on the line.
    ``thesis``: the thesis' controller (:func:`~topotrack.experiments.protocol.thesis_controller`)."""

    faults = cfg.fault(fault).scaled(scale)
    sim = missions_sim().with_controller(line_law=law, **kw)
    if thesis:
        sim = thesis_controller(sim)
    opts = MissionOptions(faults=faults, sim=sim)
    seeds = list(cfg.seeds)
    res = {}
    for name, a, b, _ in TRANSPORT_CASES:
        if a == "tour":
            continue
        rs = run_transport(load_map(name), a, b, seeds=seeds, options=opts)
        res[f"{name} {a}-{b}"] = float(np.mean([r.reached and r.max_error_m < LEFT_TRACK_M for r in rs]))
    rs = run_inspection(load_map("factory"), list(FACTORY_TOUR), seeds=seeds, options=opts)
    res["factory tour"] = float(np.mean([r.reached and r.max_error_m < LEFT_TRACK_M for r in rs]))
    res["all"] = float(np.mean(list(res.values())))
    return res


def _lower_than_p(cells: dict[str, dict[str, dict[str, Any]]], law: str) -> list[str]:
    """The track × fault rows where ``law``'s best mean eq. 4.1 error is below the P law's."""
    return [c for c, cell in cells.items() if cell[law]["rms_mean_m"] < cell["p"]["rms_mean_m"]]


def _row_text(case: str, cell: dict[str, dict[str, Any]]) -> str:
    """One track × fault row: the best law and every law's mean eq. 4.1 error [µm] and median max error."""
    top = min(cell, key=lambda law: cell[law]["rms_mean_m"])
    each = ", ".join(f"{law} {v['rms_mean_m'] * 1e6:.1f} µm / {mm(v['max_error_median_m'])}" for law, v in cell.items())
    return f"{case}: best {top} ({each})"


def exp_line_laws(cfg: ReproduceConfig) -> dict[str, Any]:
    """The future work's follow-line laws against eq. 3.15–3.16, and the fault campaign."""
    best, rows = _track_rows(cfg)
    chosen = _choose(cfg, rows)
    missions = {law: _missions(cfg, law, kw, 1.0) for law, (_, kw) in chosen.items()}
    missions_light = {law: _missions(cfg, law, kw, 1.0, fault="light")["all"] for law, (_, kw) in chosen.items()}
    # the same at the chosen settings on seeds the choice did not see: the rule must hold on both
    confirm = replace(cfg, seeds=tuple(s + CONFIRM_OFFSET for s in cfg.seeds))
    best_c, _ = _track_rows(confirm, {law: [ch] for law, ch in chosen.items()})
    missions_c = {law: _missions(confirm, law, kw, 1.0) for law, (_, kw) in chosen.items()}
    rivals = [law for law in LAW_GAINS if law != "p"]
    lower = {law: _lower_than_p(best, law) for law in rivals}
    wins = {
        law: len(lower[law]) == len(best)
        and len(_lower_than_p(best_c, law)) == len(best_c)
        and all(m[law]["all"] >= m["p"]["all"] for m in (missions, missions_c))
        and missions_light[law] >= missions_light["p"]
        for law in rivals
    }
    new = [law for law, ok in wins.items() if ok]
    rival = max(rivals, key=lambda law: len(lower[law]))
    scales = [0.0, 0.5, 1.0, 1.5, 2.0] if not cfg.quick else [1.0, 2.0]
    # at 1× the severe faults the missions above are the campaign's point (same seeds, same options)
    campaign = {
        f"{law} (missions)": {
            f"{s:g}": missions[law]["all"] if s == 1.0 else _missions(cfg, law, chosen[law][1], s)["all"]
            for s in scales
        }
        for law in ("p", rival)
    }
    campaign["p (the thesis' controller)"] = {f"{s:g}": _missions(cfg, "p", {}, s, thesis=True)["all"] for s in scales}
    better = {c: sorted(law for law in rivals if c in lower[law]) for c in best}
    table = "; ".join(_row_text(c, best[c]) for c in best)
    return {
        "title": "Beyond the thesis: follow-line laws and the fault campaign",
        "protocol": _protocol(cfg, scales, rival),
        "modes": "realistic (tracks: " + behaviours_text(realistic_config()) + ", each law in turn); missions "
        "(dynamic, "
        + behaviours_text(missions_sim())
        + ", each law in turn); thesis (the missions in "
        + behaviours_text(thesis_controller(missions_sim()))
        + ")",
        "behaviours": {
            "tracks": [f"line_law:{law}" for law in LAW_GAINS if law != "p"],
            "missions": behaviours(missions_sim()) + [f"line_law:{law}" for law in LAW_GAINS if law != "p"],
            "thesis": behaviours(thesis_controller(missions_sim())),
        },
        "parameters": {
            "laws": {law: [label for label, _ in s] for law, s in _settings(cfg).items()},
            "k_r": [10.0] if cfg.quick else list(K_RS),
            "chosen": {law: label for law, (label, _) in chosen.items()},
            "fault_scales": scales,
        },
        "results": {
            "tracks": best,
            "missions_severe": missions,
            "missions_light": missions_light,
            "confirmation": {"tracks": best_c, "missions_severe": missions_c},
            "fault_campaign": campaign,
            "new_default": new,
        },
        "findings": [
            finding(
                "(future work, ch. 5) PD, PID or estimation laws might improve on eq. 3.15–3.16",
                f"mean eq. 4.1 error at each law's best gains — {table}; lower than P: "
                + "; ".join(f"{c} {', '.join(v) or 'none'}" for c, v in better.items()),
                not_compared("future work of the thesis, not a result of it"),
                "by the declared rule, on both seed sets, "
                + (
                    f"{', '.join(new)} becomes the default"
                    if new
                    else "no law is better on every row, so the missions keep P"
                ),
            ),
            finding(
                "(ours) missions on the line, each law at its best setting: severe faults (confirmation "
                "seeds), light faults",
                "; ".join(
                    f"{law} ({chosen[law][0]}): {pct(v['all'])} ({pct(missions_c[law]['all'])}), "
                    f"{pct(missions_light[law])}"
                    for law, v in missions.items()
                ),
                not_compared("beyond the thesis"),
            ),
            finding(
                "(ours) fault campaign: missions reached on the line vs fault size (× severe)",
                "; ".join(
                    f"{law}: " + ", ".join(f"{s}× {pct(v)}" for s, v in c.items()) for law, c in campaign.items()
                ),
                not_compared("beyond the thesis"),
                "at 2× severe the misses are rotations at the factory's M, where the lines are too close "
                "for the sensors to close the rotation on the line",
            ),
        ],
        "tables": {"line_laws": rows},
        "series": {"campaign": campaign, "scales": scales, "tracks": best},
    }


def _choose(cfg: ReproduceConfig, rows: list[dict[str, Any]]) -> dict[str, tuple[str, dict[str, Any]]]:
    """Each law's setting (label, keywords) with the least mean error summed over the track × fault rows:
    the setting its missions run."""
    chosen = {}
    for law, settings in _settings(cfg).items():
        score = {
            label: sum(
                min(
                    r["rms_mean_m"]
                    for r in rows
                    if r["law"] == law and r["setting"] == label and r["track"] == t and r["faults"] == f
                )
                for t in TRACKS
                for f in ("light", "severe")
            )
            for label, _ in settings
        }
        label = min(score, key=score.get)
        chosen[law] = (label, dict(settings)[label])
    return chosen


def _protocol(cfg: ReproduceConfig, scales: list[float], rival: str) -> str:
    """The experiment's protocol in words: the laws' runs, the rule that makes a law the default, the campaign."""
    return (
        "Realistic mode, Table 4.6 weights, each law × setting × K_R ∈ {"
        + ", ".join(f"{k:g}" for k in ((10.0,) if cfg.quick else K_RS))
        + "} on the straight, the "
        "curve and the composite, light and severe faults; the missions (seven transports and the factory "
        "tour, dynamic, light and severe faults) with each law at its best setting; the rule: a law "
        "becomes the "
        "missions' default only if its best mean eq. 4.1 error is below P's on every track × fault row and "
        "it reaches the goal on the line in at least as many mission runs — on the run's seeds, where "
        f"the settings are chosen, and again at those settings on seeds {CONFIRM_OFFSET} higher. Fault "
        "campaign: the missions at " + ", ".join(f"{s:g}" for s in scales) + " × the severe faults, P "
        "against " + rival + ", and P in " + behaviours_text(thesis_controller(missions_sim())) + "."
    )
