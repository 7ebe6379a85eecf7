"""The figure of ``topotrack sweep``: the maximum error and the share reached on the line against the
swept axis, one curve per value of the other axes (a fleet campaign: throughput against robots)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..campaigns.campaign import NUMBER_AXES
from ..campaigns.fleets import FLEET_AXES
from ..campaigns.sweep import cell_axes
from ..outputs import atomic_file

__all__ = ["curve_layout", "draw_summary", "draw_fleet_summary"]

#: Curves drawn at most (the table in summary.md has every cell).
MAX_CURVES = 12
_COLOURS = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
    "#393b79",
    "#637939",
)


def _text(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list | tuple):
        return ",".join(_text(x) for x in v) or "none"
    if isinstance(v, str) and v.startswith("["):  # a list axis, stored as JSON in the table
        try:
            return _text(json.loads(v))
        except ValueError:
            pass
    return str(v)


def curve_layout(groups: list[dict[str, Any]]) -> tuple[str, list[str], dict[tuple, list[dict[str, Any]]]]:
    """The swept axis (the numeric axis with the most values, else the axis with the most values, else
    the mission), the other keys that vary, and the groups of each curve (one per value of those keys).

    >>> g = [{"mission": "m", "k_r": k, "faults": f} for k in (2.0, 5.0, 20.0) for f in ("light", "severe")]
    >>> x, others, curves = curve_layout(g)
    >>> x, others, sorted(curves)
    ('k_r', ['faults'], [('light',), ('severe',)])
    """

    keys = ["mission", *(k for k in cell_axes(groups) if k not in ("mission", "map", "line_half_width_m"))]
    varying = [k for k in keys if len({_text(g[k]) for g in groups}) > 1]
    count = {k: len({_text(g[k]) for g in groups}) for k in varying}
    numeric = [k for k in varying if k in NUMBER_AXES]
    x = max(numeric or varying or ["mission"], key=lambda k: count.get(k, 1))
    others = [k for k in varying if k != x]
    curves: dict[tuple, list[dict[str, Any]]] = {}
    for g in groups:
        curves.setdefault(tuple(_text(g[k]) for k in others), []).append(g)
    return x, others, curves


def draw_summary(name: str, groups: list[dict[str, Any]], path: str | Path) -> Path:
    """A mission campaign: the maximum lateral error (median; band: 10th–90th percentile of the seeds) and
    the share reached on the line, against the swept axis, one curve per value of the other axes."""

    x, others, curves = curve_layout(groups)
    numeric = x in NUMBER_AXES
    ticks = [] if numeric else list(dict.fromkeys(_text(g[x]) for g in groups))  # in the grid's order
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    err, share = fig.subplots(1, 2)
    shown = list(curves.items())[:MAX_CURVES]
    for i, (key, gs) in enumerate(shown):
        gs = sorted(gs, key=lambda g: float(g[x]) if numeric else ticks.index(_text(g[x])))
        xs = [float(g[x]) for g in gs] if numeric else [ticks.index(_text(g[x])) for g in gs]
        colour = _COLOURS[i % len(_COLOURS)]
        label = ", ".join(f"{k} {v}" for k, v in zip(others, key)) or None
        err.fill_between(
            xs,
            [1000 * g["max_error_p10_m"] for g in gs],
            [1000 * g["max_error_p90_m"] for g in gs],
            color=colour,
            alpha=0.15,
            lw=0,
        )
        err.plot(xs, [1000 * g["max_error_p50_m"] for g in gs], "-o", ms=3, color=colour, label=label)
        share.plot(xs, [100 * g["on_line_share"] for g in gs], "-o", ms=3, color=colour, label=label)
    half = groups[0].get("line_half_width_m")
    if half:
        err.axhline(half * 1000, color="k", lw=0.8, ls="--", label=f"half the line width ({half * 1000:g} mm)")
    errors = [g["max_error_p90_m"] for g in groups] + [g["max_error_p10_m"] for g in groups]
    if min(errors) > 0 and max(errors) / min(errors) > 20:
        err.set_yscale("log")
    for ax in (err, share):
        if numeric:
            values = sorted({float(g[x]) for g in groups})
            if values[0] > 0 and values[-1] / values[0] >= 20:
                ax.set_xscale("log")
        else:
            ax.set_xticks(range(len(ticks)), ticks, fontsize=7, rotation=20 if len(ticks) > 4 else 0)
        ax.set_xlabel(x)
        ax.grid(alpha=0.3, which="both")
    err.set(ylabel="maximum lateral error [mm]\n(line: median of the seeds; band: p10–p90)")
    share.set(ylabel="runs reaching the goal on the line [%]", ylim=(-3, 103))
    handles, labels = err.get_legend_handles_labels()
    if labels:
        fig.legend(handles, labels, loc="outside right upper", fontsize=7, frameon=False)
    more = (
        f" (first {MAX_CURVES} of {len(curves)} curves; summary.md has every cell)" if len(curves) > MAX_CURVES else ""
    )
    runs = sum(g["runs"] for g in groups)
    fig.suptitle(f"sweep {name!r}: {len(groups)} cells, {runs} runs{more}", fontsize=10)

    path = Path(path)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path


_POLICY_COLOURS = {"none": "#d62728", "node-locks": "#ff7f0e", "reservations": "#2ca02c"}


def draw_fleet_summary(name: str, groups: list[dict[str, Any]], path: str | Path) -> Path:
    """A fleet campaign: jobs per hour against robots, one line per traffic policy and the other axes
    that vary (ν dashed when off), the band the seeds' range, the knee marked."""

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
        label = (
            ", ".join(f"{a} {g0[a]:g}" if isinstance(g0[a], float) else f"{a} {g0[a]}" for a in varying)
            or g0["traffic"]
        )
        ax.fill_between(
            k,
            [g["jobs_per_hour_min"] for g in gs],
            [g["jobs_per_hour_max"] for g in gs],
            color=colour,
            alpha=0.12,
            lw=0,
        )
        ax.plot(k, [g["jobs_per_hour_mean"] for g in gs], style, marker="o", ms=3, color=colour, label=label)
        if g0["knee"] is not None:
            at = next(g for g in gs if g["robots"] == g0["knee"])
            ax.plot(at["robots"], at["jobs_per_hour_mean"], "s", ms=9, mfc="none", color=colour)
    ax.plot([], [], "s", ms=9, mfc="none", color="k", label="knee: one robot more adds < 10 %")

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set(
        xlabel="robots K",
        ylabel="jobs per hour (mean; band: the seeds' range)",
        title=f"sweep {name!r}: throughput against the number of robots",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)

    path = Path(path)
    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path
