"""Figures of ``topotrack reproduce``, redrawn in the thesis' style (one PNG per figure group).

Each ``draw_<experiment>`` takes the experiment's dict (see
:mod:`topotrack.experiments.reproduce`) and an output folder, and returns ``[(file name, caption)]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ..maps.io import load_map
from ..planning.routes import plan_route
from .maps import TRACK_COLOUR, draw_map
from .reproduce_sweeps import draw_gain_sweep, draw_line_laws, draw_weight_sweep
from .thesis_style import LIGHT, RUN_COLOURS, SEVERE, save

__all__ = ["FIGURES", "draw_figures"]


def draw_calibration(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    s = r["series"]
    fig = Figure(figsize=(10, 4), layout="constrained")
    a, b = fig.subplots(1, 2)
    a.plot(s["dm"], np.array(s["ds"]) * 1000, "o", color="k", ms=4, label="Table 4.1")
    a.plot(s["grid_dm"], np.array(s["grid_ds"]) * 1000, color=SEVERE, label=f"degree {s['degree']} (cross-validated)")
    a.plot(
        s["grid_dm"],
        np.array(s["grid_ds_trend"]) * 1000,
        ":",
        color="k",
        lw=1.4,
        label=f"degree {s['trend_degree']} (a spreadsheet trend line's limit)",
    )
    a.plot(s["grid_dm"], np.array(s["grid_ds_linear"]) * 1000, "--", color=LIGHT, label="straight line")
    a.set(xlabel="ΔM = left − right reading", ylabel="ΔS [mm] (robot left of the line > 0)", title="ΔS × ΔM (Fig. 4.3)")
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    b.bar(s["dm"], np.array(s["residual"]) * 1000, width=1.5, color=SEVERE)
    b.axhline(0, color="k", lw=0.8)
    b.set(
        xlabel="ΔM", ylabel="residual [mm]", title=f"fit residuals (rms {r['results']['rms_residual_m'] * 1000:.2f} mm)"
    )
    b.grid(alpha=0.3)
    return [
        save(
            fig,
            out,
            "calibration.png",
            "Table 4.1 and the fitted calibration curves; residuals of the cross-validated fit.",
        )
    ]


def draw_aid_points(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    fig = Figure(figsize=(11, 5), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (turn, s) in zip(axes, r["series"].items()):
        tr = s["track"]
        ax.plot(tr["x"], tr["y"], color=TRACK_COLOUR, lw=6, alpha=0.35, solid_capstyle="round", label="track (2 cm)")
        for (label, run), c in zip(s["runs"].items(), RUN_COLOURS):
            e = r["results"][f"{turn}deg/{label}"]["idealised"]["max_error_m"]
            ax.plot(run["x"], run["y"], color=c, lw=1.3, label=f"{label.replace('tau', 'τ')}: max {e * 1000:.1f} mm")
        bx = 1.0
        ax.set(
            xlim=(bx - 0.45, bx + 0.3),
            ylim=(-0.15, 0.5),
            aspect="equal",
            xlabel="x [m]",
            ylabel="y [m]",
            title=f"{turn}° corner (Fig. 4.{7 if turn == '90' else 8}), idealised, open loop",
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    return [
        save(
            fig,
            out,
            "aid_points.png",
            "Aid points at τ = l, 2l, 3l and rotation in place at a 90° and a 60° corner (idealised mode, open loop).",
        )
    ]


def draw_routes(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:

    m = load_map("piping")
    fig = Figure(figsize=(13, 10), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for ax, (key, edges), letter in zip(axes, r["series"]["routes"].items(), "abcd"):
        a, b = key.split("-")
        route = plan_route(m, a, b, tie_break="thesis")
        cost = r["results"]["fig_4_9"][key]["cost"]
        draw_map(
            m,
            ax,
            weights=False,
            control_points=False,
            route=route,
            title=f"({letter}) {a} → {b}: {' '.join(edges)}  (cost {cost:.4g})",
        )
    return [save(fig, out, "routes.png", "Fig. 4.9 redrawn: the four routes on the piping map (annex F.1 tie-break).")]


def _missions(r: dict[str, Any], out: Path, name: str, caption: str) -> list[tuple[str, str]]:
    series = r["series"]
    n = len(series)
    cols = 4 if n > 4 else n
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.6 * cols, 5.4 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, (key, s) in zip(axes, series.items()):
        tr = s["track"]
        ax.plot(tr["x"], tr["y"], color=TRACK_COLOUR, lw=4, alpha=0.35, solid_capstyle="round")
        for run, c in zip(s["runs"].values(), RUN_COLOURS):
            ax.plot(run["x"], run["y"], run["style"], color=c, lw=1.0, label=run["label"])
        # equal scales by widening the data limits, so a long thin route keeps a full-size panel;
        # the legend below the panel, where it covers no track
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(key.replace("/", ": ").replace("-", " → "), fontsize=10)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.06), frameon=False)
    for ax in axes[n:]:
        ax.set_visible(False)
    return [save(fig, out, name, caption)]


def draw_transport(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    return _missions(
        r,
        out,
        "transport.png",
        "Transport (Fig. 4.10–4.12): idealised open-loop runs on low "
        "(nodes) and high (control points) precision waypoints (solid), "
        "and the realistic mission of the first seed (dashed).",
    )


def draw_inspection(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    return _missions(
        r,
        out,
        "inspection.png",
        "Inspection (Fig. 4.13–4.15): idealised open-loop runs on dense "
        "points (solid) and the realistic mission of the first seed (dashed).",
    )


def draw_rose(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    s = r["series"]
    fig = Figure(figsize=(15, 12.5), layout="constrained")
    axes = fig.subplots(3, 3).ravel()
    tr = s["track"]
    for ax, (label, run), c in zip(axes, s["runs"].items(), RUN_COLOURS):
        pts = s["points"][label]
        rec = r["results"][label]["idealised"]
        ax.plot(tr["x"], tr["y"], color=TRACK_COLOUR, lw=4, alpha=0.35, solid_capstyle="round")
        ax.plot(run["x"], run["y"], color=c, lw=1.0)
        ax.plot(pts["x"], pts["y"], ".", color="k", ms=3)
        ax.set(
            aspect="equal",
            title=f"{label}: {r['results'][label]['points']} pts, max {rec['max_error_m'] * 1000:.0f} mm, "
            f"{rec['time_s']:.0f} s",
        )
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    _rose_centre(axes[6], r)
    sp = r["results"]["second_path"]
    for ax, labels, title in (
        (axes[7], ["A→F", "A→E", "A→D", "A→D, rotate at C"], "second path (annex G §6)"),
        (axes[8], [k for k in sp if k.startswith("A→F, ")], "A→F, aid 0.2 (Fig. 16)"),
    ):
        ax.plot(tr["x"], tr["y"], color=TRACK_COLOUR, lw=4, alpha=0.35, solid_capstyle="round")
        for label, c in zip(labels, RUN_COLOURS):
            run = s["second_path"][label]
            ax.plot(
                run["x"],
                run["y"],
                color=c,
                lw=1.0,
                label=f"{label}: {sp[label]['points']} pts, max {sp[label]['max_error_m'] * 1000:.0f} mm",
            )
        ax.set(aspect="equal", title=title)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(
        "Annex G: the rose tour (our factory map; the article's A, F, E, D are our B, K, H, E and its C our "
        "M), idealised mode, open loop; dots: control points",
        fontsize=10,
    )
    return [
        save(
            fig,
            out,
            "rose.png",
            "Annex G's rose with 17, 41 and 124 control points and aid points 0.1, 0.2, "
            "0.3 m from the centre, or rotation at the centre; the centre crossing with "
            "the three aid distances; the second path and Fig. 16 (idealised, open loop).",
        )
    ]


def _rose_centre(ax, r: dict[str, Any]) -> None:
    """The crossing at the rose's centre, where the aid points act: the three aid distances over the track."""
    s = r["series"]
    cx, cy = s["centre"]
    half = s["near_centre_m"] * 1.2
    ax.plot(s["track"]["x"], s["track"]["y"], color=TRACK_COLOUR, lw=10, alpha=0.35, solid_capstyle="round")
    for d, c in zip(("0.1", "0.2", "0.3"), RUN_COLOURS):
        label = f"124 points, aid {d}"
        run, rec = s["runs"][label], r["results"][label]["idealised"]
        ax.plot(
            run["x"],
            run["y"],
            color=c,
            lw=1.2,
            label=f"aid {d} m: max {rec['max_error_near_centre_m'] * 1000:.0f} mm near C, closest "
            f"{rec['closest_to_centre_m'] * 1000:.0f} mm",
        )
    ax.add_patch(Circle((cx, cy), s["near_centre_m"], fill=False, ls=":", color="k", lw=0.8))
    ax.plot([cx], [cy], "k+", ms=10)
    ax.set(
        xlim=(cx - half, cx + half),
        ylim=(cy - half, cy + half),
        aspect="equal",
        title=f"the centre C (our M): within {s['near_centre_m']:g} m (dotted)",
    )
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")


def draw_tours(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    """Beyond the thesis: each computed coverage tour over its map, and the thesis' factory tour."""

    tours = r["series"]["tours"]
    fig = Figure(figsize=(4.6 * len(tours), 5.0), layout="constrained")
    for ax, (label, (name, route)) in zip(np.atleast_1d(fig.subplots(1, len(tours))), tours.items()):
        c = r["results"][label]
        draw_map(
            load_map(name),
            ax,
            weights=False,
            control_points=False,
            route=route,
            directions=True,
            title=f"{label}: cost {c['cost']:.2f}, {c['length_m']:.1f} m",
        )
    return [
        save(
            fig,
            out,
            "tours.png",
            "Beyond the thesis: the computed tour of every edge of each map (from B on "
            "the factory), and the thesis' hand-written factory tour (Fig. 4.12d); an "
            "arrow per traversal, green the edge's cheaper way, orange the dearer.",
        )
    ]


def draw_fleet_flow(r: dict[str, Any], out: Path) -> list[tuple[str, str]]:
    """Beyond the thesis: a fleet's throughput and waits against K, with and without ν (band: seeds' range)."""
    ks, per = r["series"]["fleet_flow"]["ks"], r["series"]["fleet_flow"]["per_k"]
    fig = Figure(figsize=(10.0, 4.0), layout="constrained")
    ax_t, ax_w = fig.subplots(1, 2)
    for key, wkey, colour, label in (
        ("on", "wait_on_s", "#2ca02c", "ν on (preferred directions)"),
        ("off", "wait_off_s", "#d62728", "ν off (length both ways)"),
    ):
        for ax, k in ((ax_t, key), (ax_w, wkey)):
            v = np.array([per[str(n)][k] for n in ks])
            ax.fill_between(ks, v.min(axis=1), v.max(axis=1), color=colour, alpha=0.15, lw=0)
            ax.plot(ks, v.mean(axis=1), "o-", color=colour, label=label)
    knee = r["results"]["knee"]
    if knee["on"] is not None:
        ax_t.axvline(knee["on"], color="#2ca02c", ls=":", lw=1)
    ax_t.set(xlabel="robots K", ylabel="jobs per hour", title="throughput (mean, band: seeds' range)")
    ax_w.set(xlabel="robots K", ylabel="mean wait [s]", title="waits for a node")
    ax_t.legend(fontsize=8)
    return [
        save(
            fig,
            out,
            "fleet_flow.png",
            "Beyond the thesis: jobs per hour and mean waits of K robots on the "
            "factory with and without the preferred directions ν (dotted: the "
            "knee with ν, past which a robot more adds under 10 %).",
        )
    ]


FIGURES: dict[str, Callable[[dict[str, Any], Path], list[tuple[str, str]]]] = {
    "calibration": draw_calibration,
    "aid-points": draw_aid_points,
    "routes": draw_routes,
    "transport": draw_transport,
    "inspection": draw_inspection,
    "gain-sweep": draw_gain_sweep,
    "weight-sweep": draw_weight_sweep,
    "rose": draw_rose,
    "line-laws": draw_line_laws,
    "tours": draw_tours,
    "fleet-flow": draw_fleet_flow,
}


def draw_figures(r: dict[str, Any], out: str | Path) -> list[tuple[str, str]]:
    """Draw the figures of experiment ``r`` into ``out``; returns (file name, caption) pairs."""
    fn = FIGURES.get(r["name"])
    return fn(r, Path(out)) if fn else []
