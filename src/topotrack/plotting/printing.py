"""A map printed at 1:1 — the track at its real width, the grey node marks, the node names — tiled over pages
of a paper size, to cut along the marks, tape together and lay on the floor (``map show --print``).

Each page holds a window of the map exactly the printable area's size (1 m of track is 1000 mm of paper;
a 100 mm bar on every page checks the printer's scale) and overlaps its neighbours by
:data:`OVERLAP_MM`, labelled with its row and column.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.transforms import Affine2D

from ..maps.track import track_network
from ..outputs import atomic_file

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..robot import RobotProfile

__all__ = ["PAPERS", "OVERLAP_MM", "MARGIN_MM", "print_map"]

#: Paper sizes, portrait (width, height) [mm].
PAPERS = {"a4": (210.0, 297.0), "a3": (297.0, 420.0), "letter": (215.9, 279.4)}
#: Neighbouring pages share this much of the track [mm]; the unprinted border of each page [mm].
OVERLAP_MM = 15.0
MARGIN_MM = 10.0
_PT_PER_M = 72.0 / 0.0254


def _pages(lo: np.ndarray, hi: np.ndarray, tile_m: np.ndarray) -> tuple[int, int]:
    step = tile_m - OVERLAP_MM / 1000.0
    span = hi - lo
    return tuple(max(1, int(math.ceil((span[k] - OVERLAP_MM / 1000.0) / step[k]))) for k in (0, 1))  # type: ignore


def print_map(m: TopoMap, profile: RobotProfile, path: str | Path, paper: str = "a4") -> tuple[Path, int]:
    """Write ``m`` at 1:1 as a PDF of ``paper`` pages (the line and marks as ``profile``'s sensors see them);
    returns the path and the number of pages."""

    w_mm, h_mm = PAPERS[paper]
    tile = np.array([w_mm - 2 * MARGIN_MM, h_mm - 2 * MARGIN_MM]) / 1000.0
    net = track_network(m)
    tracks = [t.sample(0.005) for t in net]
    xy = np.vstack(tracks)
    pad = profile.line_width_m + 0.05
    lo, hi = xy.min(axis=0) - pad, xy.max(axis=0) + pad
    cols, rows = _pages(lo, hi, tile)
    step = tile - OVERLAP_MM / 1000.0
    path = Path(path)
    with atomic_file(path) as tmp, PdfPages(tmp) as pdf:
        for r in range(rows):
            for c in range(cols):
                x0, y0 = lo[0] + c * step[0], lo[1] + (rows - 1 - r) * step[1]
                fig = _page(
                    m,
                    profile,
                    tracks,
                    (x0, y0),
                    tile,
                    (w_mm, h_mm),
                    f"{m.name} — page {r * cols + c + 1} of {rows * cols} (row {r + 1}, column {c + 1}), 1:1",
                )
                pdf.savefig(fig)
    return path, rows * cols


def _page(
    m: TopoMap,
    profile: RobotProfile,
    tracks: list[np.ndarray],
    origin: tuple[float, float],
    tile: np.ndarray,
    paper_mm: tuple[float, float],
    label: str,
) -> Figure:
    w_mm, h_mm = paper_mm
    fig = Figure(figsize=(w_mm / 25.4, h_mm / 25.4))
    ax = fig.add_axes((MARGIN_MM / w_mm, MARGIN_MM / h_mm, tile[0] * 1000 / w_mm, tile[1] * 1000 / h_mm))
    ax.set_xlim(origin[0], origin[0] + tile[0])
    ax.set_ylim(origin[1], origin[1] + tile[1])
    ax.set_axis_off()
    width_pt = profile.line_width_m * _PT_PER_M
    for pts in tracks:
        ax.plot(pts[:, 0], pts[:, 1], color="black", lw=width_pt, solid_capstyle="butt", solid_joinstyle="round")
    sensors = profile.require("line_sensors")
    net = track_network(m)
    for n in m.nodes:
        edge = next(iter(m.edges_at(n.name)), None)
        if edge is None:
            continue
        tr = net[edge.id]
        heading = tr.heading_at(0.0 if edge.start == n.name else tr.length_m)
        grey = 1.0 - sensors.mark_contrast_ratio  # half the line's contrast: half-way to black
        patch = Rectangle(
            (-sensors.mark_length_m / 2, -sensors.mark_width_m / 2),
            sensors.mark_length_m,
            sensors.mark_width_m,
            color=(grey, grey, grey),
            zorder=3,
        )
        patch.set_transform(Affine2D().rotate(heading).translate(n.x, n.y) + ax.transData)
        ax.add_patch(patch)
        ax.text(n.x + sensors.mark_width_m, n.y + sensors.mark_width_m, n.name, fontsize=9, zorder=4)
    # the frame to cut along, the scale bar and the page's place
    ax.add_patch(Rectangle((origin[0], origin[1]), tile[0], tile[1], fill=False, lw=0.3, ls=(0, (4, 4)), color="0.5"))
    bx, by = origin[0] + 0.01, origin[1] + 0.01
    ax.plot([bx, bx + 0.1], [by, by], color="red", lw=1.0)
    ax.text(bx, by + 0.004, "100 mm", fontsize=7, color="red")
    fig.text(MARGIN_MM / w_mm, 1 - 0.6 * MARGIN_MM / h_mm, label, fontsize=7, va="center")
    return fig
