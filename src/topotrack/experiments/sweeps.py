"""Batched sweeps: one simulation of every gain or weight pair × fault × seed on a test track."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..execution.weights import REACTIVE_ONLY, SchemaWeights
from ..simulation.engine import simulate
from .protocol import LEFT_TRACK_M, ReproduceConfig, idealised_config, realistic_config, test_track
from .stats import summary_stats
from .verdicts import PANELS, not_worse

__all__ = ["gain_values", "sweep", "weight_pairs", "pair_name"]


def gain_values(cfg: ReproduceConfig) -> list[float]:
    return [1.0, 3.0, 5.0, 8.0, 10.0, 12.0, 15.0] if cfg.quick else [float(k) for k in range(1, 16)]


def sweep(
    cfg: ReproduceConfig,
    track: str,
    mode: str,
    values: list,
    kind: str,
    faults: Sequence[str],
    k_r: float | None = None,
    gain_width_m: float | None = None,
    profile: Any = None,
    fault_scale: float = 1.0,
) -> dict[str, Any]:
    """One batched simulation: every value × fault × seed on ``track``; returns per-(fault, value) stats.

    ``fault_scale`` multiplies the named faults (:meth:`FaultModel.scaled`)."""
    _, path, plan = test_track(track)
    seeds = list(cfg.seeds)
    grid = [(f, v, s) for f in faults for v in values for s in seeds]
    if kind == "k_r":
        krs = [v for _, v, _ in grid]
        ws: Any = REACTIVE_ONLY
    else:
        krs = [k_r] * len(grid)
        ws = [SchemaWeights.free_path(round(v, 10), round(1 - v, 10)) for _, v, _ in grid]
    conf = (idealised_config() if mode == "idealised" else realistic_config()).with_controller(
        gain_width_m=gain_width_m
    )
    res = simulate(
        plan,
        path,
        seeds=[s for *_, s in grid],
        k_r=krs,
        weights=ws,
        faults=[cfg.fault(f).scaled(fault_scale) for f, _, _ in grid],
        config=conf,
        profile=profile,
    )
    n = len(seeds)
    out: dict[str, Any] = {}
    rows = []
    for fi, f in enumerate(faults):
        per = {}
        for vi, v in enumerate(values):
            sl = slice((fi * len(values) + vi) * n, (fi * len(values) + vi + 1) * n)
            mx, rms = res.max_error_m[sl], res.rms_error_m[sl]
            per[f"{v:g}"] = {
                "rms_error_m": summary_stats(rms),
                "max_error_m": summary_stats(mx),
                "on_track": float(np.mean(mx <= LEFT_TRACK_M)),
                "completed": float(np.mean(res.completed[sl])),
                "progress_share": summary_stats(res.stop_progress_m[sl] / path.s[-1]),
                "time_s": summary_stats(res.time_s[sl]),
            }
            for s, a, b, c, g in zip(seeds, rms, mx, res.completed[sl], res.stop_progress_m[sl]):
                rows.append(
                    {
                        "track": track,
                        "mode": mode,
                        "faults": f,
                        kind: v,
                        "seed": s,
                        "rms_error_m": float(a),
                        "max_error_m": float(b),
                        "completed": bool(c),
                        "progress_m": float(g),
                    }
                )
        cut = slice(fi * len(values) * n, (fi + 1) * len(values) * n)
        panels = {
            name: _panel(getattr(res, metric)[cut].reshape(len(values), n), values) for name, metric in PANELS.items()
        }
        # the eq. 4.1 panel's figures also at the top level (the earlier results.json keys)
        out[f] = {
            "values": per,
            **{k: panels["eq. 4.1"][k] for k in ("best", "equivalent", "best_per_seed", "rank")},
            "panels": panels,
        }
    return {"by_fault": out, "rows": rows, "wall_s": res.wall_s, "robots": len(grid)}


def _panel(block: np.ndarray, values: list) -> dict[str, Any]:
    """One panel's reading of a values × seeds block (lower is better): the best value (lowest mean), the
    values not significantly worse than it (the verdicts' paired test over seeds), the ranking, every
    value's mean, and the spread of each seed's own best value."""
    means = block.mean(axis=1)
    return {
        "best": float(values[int(np.argmin(means))]),
        "equivalent": [float(values[k]) for k in not_worse(block)],
        "best_per_seed": summary_stats(np.asarray(values)[np.argmin(block, axis=0)]),
        "rank": [float(values[k]) for k in np.argsort(means)],
        "means": {f"{v:g}": float(x) for v, x in zip(values, means)},
    }


def weight_pairs(cfg: ReproduceConfig) -> list[float]:
    return [0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0] if cfg.quick else [round(0.1 * k, 1) for k in range(11)]


def pair_name(p_goal: float) -> str:
    return f"({p_goal:g};{1 - p_goal:.1f})".replace("1.0)", "1)").replace("0.0)", "0)")
