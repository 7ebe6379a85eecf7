"""The sweeps' figures of ``topotrack reproduce``: K_R (Fig. 4.16–4.18), the weights (Fig. 4.19–4.23) and,
beyond the thesis, the follow-line laws; each ``draw_<experiment>`` as in :mod:`.reproduce`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .maps import TRACK_COLOUR
from .thesis_style import LIGHT, RUN_COLOURS, SEVERE, band, save

__all__ = ["draw_gain_sweep", "draw_weight_sweep", "draw_line_laws"]


def _sweep_figure(
    r: dict[str, Any],
    mode: str,
    rows: list[tuple[str, str]],
    lines: list[tuple[str, str, str, str]],
    x: list[float],
    xlabel: str,
    xticks: list[str] | None,
    title: str,
) -> Figure:
    """rows: (key part, row title); lines: (key part, fault, colour, label)."""
    fig = Figure(figsize=(11, 3.6 * len(rows)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(rows), 2))
    for (row_key, row_title), ax_row in zip(rows, axes):
        for metric, ax in zip(("rms_error_m", "max_error_m"), ax_row):
            for track, fault, colour, label in lines:
                if track is None:
                    track = row_key
                if fault is None:
                    fault = row_key
                res = r["results"].get(f"{mode}/{track}", {}).get(fault)
                if res is None:
                    continue
                band(ax, x, res["values"], metric, colour, "--" if colour == LIGHT else "-", label)
            if metric == "max_error_m":
                ax.axhline(0.01, color="k", lw=0.8, ls=":", label="0.01 m: left the track")
            ax.set_yscale("log")
            ax.set(
                xlabel=xlabel,
                ylabel=("eq. 4.1 error [m]" if metric == "rms_error_m" else "max error [m]"),
                title=f"{row_title} — {'(a) quadratic' if metric == 'rms_error_m' else '(b) maximum'} error",
            )
            if xticks:
                ax.set_xticks(x, xticks, rotation=45, fontsize=7)
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return fig


def draw_gain_sweep(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    x = r["series"]["k_r"]
    figs = []
    for mode in ("idealised", "realistic"):
        fig = _sweep_figure(
            r,
            mode,
            [("straight", "5 m straight (Fig. 4.19)"), ("curve", "R = 2 m curve (Fig. 4.20)")],
            [(None, "light", LIGHT, "light faults"), (None, "severe", SEVERE, "severe faults")],
            x,
            "K_R",
            None,
            f"K_R sweep, reactive only, {mode} mode: mean over seeds, band p10–p90",
        )
        figs.append(
            save(fig, out, f"gain_sweep_{mode}.png", f"K_R sweep ({mode} mode): mean over seeds with the p10–p90 band.")
        )
    return figs


def draw_weight_sweep(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    p = r["series"]["p_goal"]
    ticks = [f"({v:g};{1 - v:.1g})" for v in p]
    figs = []
    for mode in ("idealised", "realistic"):
        fig = _sweep_figure(
            r,
            mode,
            [("light", "light faults (Fig. 4.21)"), ("severe", "severe faults (Fig. 4.22)")],
            [("straight", None, LIGHT, "straight, K_R = 5"), ("curve", None, SEVERE, "curve, K_R = 12")],
            p,
            "(P_goal; P_line)",
            ticks,
            f"weight sweep, {mode} mode: mean over seeds, band p10–p90",
        )
        figs.append(
            save(
                fig,
                out,
                f"weight_sweep_{mode}.png",
                f"(P_goal; P_line) sweep on the straight and the curve ({mode} mode).",
            )
        )
    fig = Figure(figsize=(15, 4.6), layout="constrained")
    a, b, c = fig.subplots(1, 3)
    for mode, colour in (("idealised", LIGHT), ("realistic", SEVERE)):
        res = r["results"][f"{mode}/composite"]["severe"]["values"]
        for metric, ax in (("rms_error_m", a), ("max_error_m", b)):
            band(ax, p, res, metric, colour, "--" if colour == LIGHT else "-", mode)
    b.axhline(0.01, color="k", lw=0.8, ls=":", label="0.01 m")
    for ax, t in ((a, "(a) quadratic error"), (b, "(b) maximum error")):
        ax.set_yscale("log")
        ax.set_xticks(p, ticks, rotation=45, fontsize=7)
        ax.set(title=f"{t} (Fig. 4.25)", xlabel="(P_goal; P_line)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    tr = r["series"]["composite_track"]
    c.plot(tr["x"], tr["y"], color=TRACK_COLOUR, lw=6, alpha=0.35, solid_capstyle="round", label="track")
    for mode, colour in (("idealised", LIGHT), ("realistic", SEVERE)):
        run = r["series"]["composite_runs"][mode]
        c.plot(
            run["x"],
            run["y"],
            color=colour,
            lw=1.1,
            label=f"{mode}, seed {run['seed']}: max {run['max_error_m'] * 1000:.0f} mm",
        )
    c.set(aspect="equal", title="(c) (0,8;0,2), the median seed (Fig. 4.26)", xlabel="x [m]", ylabel="y [m]")
    c.grid(alpha=0.3)
    c.legend(fontsize=7)
    fig.suptitle("composite track, severe faults, K_R = 10: mean over seeds, band p10–p90", fontsize=10)
    figs.append(
        save(
            fig,
            out,
            "weight_composite.png",
            "The composite track with severe faults and K_R = 10: error "
            "per weight pair (both modes) and the (0,8;0,2) trajectory of "
            "the seed with the median maximum error.",
        )
    )
    figs.append(_draw_weight_sum(r, out, p, ticks))
    return figs


def _draw_weight_sum(r: dict[str, Any], out: Path, p: list[float], ticks: list[str]) -> tuple[str, str]:
    """Fig. 4.23: each pair's mean error summed over the four runs (straight and curve, light and severe)."""
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    for ax, metric, t in zip(fig.subplots(1, 2), ("rms_error_m", "max_error_m"), ("(a) quadratic", "(b) maximum")):
        for mode, colour, style in (("idealised", LIGHT, "--"), ("realistic", SEVERE, "-")):
            total = [
                sum(
                    r["results"][f"{mode}/{track}"][f]["values"][f"{v:g}"][metric]["mean"]
                    for track in ("straight", "curve")
                    for f in ("light", "severe")
                )
                for v in p
            ]
            ax.plot(p, total, style, color=colour, marker="o", ms=3, lw=1.6, label=mode)
        ax.set_yscale("log")
        ax.set_xticks(p, ticks, rotation=45, fontsize=7)
        ax.set(title=f"{t} error, summed (Fig. 4.23)", xlabel="(P_goal; P_line)", ylabel="sum of the mean errors [m]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    return save(
        fig,
        out,
        "weight_sum.png",
        "Fig. 4.23: each weight pair's mean error summed over the straight and "
        "the curve with light and severe faults, both panels, both modes.",
    )


def draw_line_laws(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    """Beyond the thesis: each law's best mean eq. 4.1 error per track × fault, and the fault campaign."""
    ser = r["series"]
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=[1.6, 1])
    cases = list(ser["tracks"])
    laws = list(ser["tracks"][cases[0]])
    w = 0.8 / len(laws)
    for k, law in enumerate(laws):
        ax.bar(
            np.arange(len(cases)) + (k - (len(laws) - 1) / 2) * w,
            [ser["tracks"][c][law]["rms_mean_m"] * 1e6 for c in cases],
            w,
            label=law,
            color=RUN_COLOURS[k],
        )
    ax.set_xticks(range(len(cases)), [c.replace("/", "\n") for c in cases])
    ax.set_ylabel("mean eq. 4.1 error [µm] at the law's best gains")
    ax.set_title("follow-line laws, realistic mode")
    ax.legend(fontsize=8)
    for k, (law, c) in enumerate(ser["campaign"].items()):
        # the curves often coincide: the first drawn widest, dashed, so that each stays visible
        bx.plot(
            [float(s) for s in c],
            [100 * v for v in c.values()],
            ("--", "-", ":")[k % 3],
            lw=(3.5, 1.6, 1.6)[k % 3],
            marker=("s", "o", "^")[k % 3],
            ms=(8, 4, 5)[k % 3],
            color=RUN_COLOURS[k],
            label=law,
        )
    bx.set_xlabel("fault size [× the thesis' severe faults]")
    bx.set_ylabel("missions reached on the line [%]")
    low = min(min(c.values()) for c in ser["campaign"].values())
    bx.set_ylim(max(0.0, math.floor(100 * low / 5) * 5 - 5), 101)
    bx.set_title("fault campaign: 7 transports + tour, dynamic")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    return [
        save(
            fig,
            out,
            "line_laws.png",
            "Beyond the thesis: follow-line laws (left) and missions on the line versus fault size (right)",
        )
    ]
