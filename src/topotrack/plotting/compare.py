"""The figure of ``topotrack compare``: several runs of one transport (the same seed, one option changed)
overlaid — their driven paths on the map, and their lateral errors along the distance driven."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..errors import printable
from .maps import _figure_for, draw_map
from .missions import _EDGE_M, _columns, _obstacles

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..missions import MissionResult

__all__ = ["draw_comparison"]

_COLOURS = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
    "#393b79",
    "#637939",
)


def draw_comparison(
    m: TopoMap,
    results: list[MissionResult],
    labels: list[str],
    obstacles: dict[str, list[float]] | None = None,
    title: str = "",
) -> Figure:
    """The map with each run's driven path in its colour; below, each run's lateral error along the
    distance driven (the line's ±10 mm dotted when in range), labelled with its maximum error and outcome."""
    map_fig, _ = _figure_for(m)
    w, h = map_fig.get_size_inches()
    fig = Figure(figsize=(w, h + 3.6), layout="constrained")
    ax, ex = fig.subplots(2, 1, height_ratios=[h, 3.4])
    draw_map(m, ax, weights=False, control_points=False, title="")
    fig.suptitle(title, fontsize=12)
    top = 1.0
    for i, (r, label) in enumerate(zip(results, labels)):
        c = _columns(r)
        colour = _COLOURS[i % len(_COLOURS)]
        d = r.to_dict()
        text = (
            f"{label}: max {d['max_error_m'] * 1000:.1f} mm, {d['time_s']:.0f} s, "
            f"{d['outcome']}{'' if d['reached'] else ' (not reached)'}"
        )
        ax.plot(c["x_m"], c["y_m"], "-", color=colour, lw=2.0, alpha=0.8, zorder=7 + i / 100, label=label)
        e = c["lateral_error_m"] * 1000.0
        ex.plot(c["s_m"], e, lw=1.0, color=colour, label=printable(text, 120))
        if len(e):
            top = max(top, 1.2 * float(np.abs(e).max()))
    _obstacles(m, ax, obstacles)
    ax.legend(fontsize=8, loc="upper left", title="driven paths (they overlap where they agree)", title_fontsize=7)
    if _EDGE_M * 1000 <= top:
        for sign in (1, -1):
            ex.axhline(sign * _EDGE_M * 1000, color="#d62728", lw=0.8, ls=":")
    ex.axhline(0.0, color="#999", lw=0.5)
    ex.set_ylim(-top, top)
    ex.set(
        xlabel="distance driven [m]",
        ylabel="lateral error [mm]",
        title="lateral error of the axle" + (" (dotted: the line's ±10 mm)" if _EDGE_M * 1000 <= top else ""),
    )
    ex.grid(alpha=0.3)
    ex.legend(fontsize=7, loc="upper right")
    return fig
