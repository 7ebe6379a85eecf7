"""The figure of ``topotrack sweep``: per mission × grid cell, the share reached on the line and the
spread of the maximum error."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["draw_summary", "draw_fleet_summary"]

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


_POLICY_COLOURS = {"none": "#d62728", "node-locks": "#ff7f0e", "reservations": "#2ca02c"}


def draw_fleet_summary(name: str, groups: list[dict[str, Any]], path: str | Path) -> Path:
    """A fleet campaign: jobs per hour against robots, one line per traffic policy and the other axes
    that vary (ν dashed when off), the band the seeds' range, the knee marked."""
    from ..campaigns.fleets import FLEET_AXES

    varying = [k for k in ("fleet", *FLEET_AXES) if k != "robots" and len({str(g[k]) for g in groups}) > 1]
    lines: dict[tuple, list[dict[str, Any]]] = {}
    for g in groups:
        lines.setdefault(tuple(g[k] for k in ("fleet", *FLEET_AXES) if k != "robots"), []).append(g)
    fig = Figure(figsize=(8.0, 5.0), layout="constrained")
    ax = fig.subplots()
    for gs in lines.values():
        gs = sorted(gs, key=lambda g: g["robots"])
        g0 = gs[0]
        k = np.array([g["robots"] for g in gs])
        colour = _POLICY_COLOURS.get(g0["traffic"], "#1f77b4")
        style = "--" if g0["nu"] == "off" else "-"
        label = ", ".join(f"{a} {g0[a]:g}" if isinstance(g0[a], float) else f"{a} {g0[a]}" for a in varying) or \
            g0["traffic"]
        ax.fill_between(k, [g["jobs_per_hour_min"] for g in gs], [g["jobs_per_hour_max"] for g in gs], color=colour,
                        alpha=0.12, lw=0)
        ax.plot(k, [g["jobs_per_hour_mean"] for g in gs], style, marker="o", ms=3, color=colour, label=label)
        if g0["knee"] is not None:
            at = next(g for g in gs if g["robots"] == g0["knee"])
            ax.plot(at["robots"], at["jobs_per_hour_mean"], "s", ms=9, mfc="none", color=colour)
    ax.plot([], [], "s", ms=9, mfc="none", color="k", label="knee: one robot more adds < 10 %")
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set(xlabel="robots K", ylabel="jobs per hour (mean; band: the seeds' range)",
           title=f"sweep {name!r}: throughput against the number of robots")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    from ..outputs import atomic_file

    path = Path(path)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path
