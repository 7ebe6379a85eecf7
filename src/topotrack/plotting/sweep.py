"""The figure of ``topotrack sweep``: per mission × grid cell, the share reached on the line and the
spread of the maximum error."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["draw_summary"]

#: Cells drawn at most (the table in summary.md has them all).
MAX_ROWS = 60


def _label(g: dict[str, Any], keys: list[str]) -> str:
    return g["mission"] + "  " + " ".join(f"{k}={g[k]:g}" if isinstance(g[k], float) else f"{k}={g[k]}" for k in keys)


def draw_summary(name: str, groups: list[dict[str, Any]], path: str | Path) -> Path:
    shown = groups[:MAX_ROWS]
    fixed = {"mission", "map", "runs", "line_half_width_m", "on_line_share", "reached_share", "max_error_p50_m", "max_error_p90_m",
             "max_error_max_m", "time_p50_s"}
    # only the keys that vary label a row
    keys = [k for k in groups[0] if k not in fixed and len({str(g[k]) for g in groups}) > 1]
    labels = [_label(g, keys) for g in shown]
    y = np.arange(len(shown))[::-1]
    fig = Figure(figsize=(12, 1.2 + 0.28 * len(shown)), layout="constrained")
    a, b = fig.subplots(1, 2, sharey=True, width_ratios=[1, 1.3])
    a.barh(y, [100 * g["on_line_share"] for g in shown], color="#2ca02c", label="reached on the line")
    a.barh(y, [100 * (g["reached_share"] - g["on_line_share"]) for g in shown],
           left=[100 * g["on_line_share"] for g in shown], color="#ff7f0e", label="reached, off the line on the way")
    a.set(xlim=(0, 100), xlabel="runs [%]", yticks=y, yticklabels=labels)
    a.tick_params(axis="y", labelsize=7)
    a.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.6 / len(shown) - 0.04), ncols=2, frameon=False)
    a.grid(axis="x", alpha=0.3)
    for g, yy in zip(shown, y):
        b.plot([g["max_error_p50_m"] * 1000, g["max_error_p90_m"] * 1000], [yy, yy], color="#1f77b4", lw=2)
        b.plot(g["max_error_max_m"] * 1000, yy, "x", color="#d62728", ms=5)
    b.plot([], [], color="#1f77b4", lw=2, label="max error, median–p90")
    b.plot([], [], "x", color="#d62728", label="largest")
    half = groups[0].get("line_half_width_m")
    if half:
        b.axvline(half * 1000, color="k", lw=0.8, ls="--", label=f"half the line width ({half * 1000:g} mm)")
    b.set_xscale("log")
    b.set_xlabel("maximum lateral error [mm]")
    b.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.6 / len(shown) - 0.04), ncols=3, frameon=False)
    b.grid(axis="x", alpha=0.3, which="both")
    more = f" (first {MAX_ROWS} of {len(groups)} cells)" if len(groups) > MAX_ROWS else ""
    fig.suptitle(f"sweep {name!r}{more}", fontsize=10)
    from ..outputs import atomic_file

    path = Path(path)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path
