"""Drawing a topological map: the smooth track, nodes, control points, edge names and weights.

Matplotlib lives only in this layer. Figures are made with the object API (no pyplot state),
so drawing is safe headless and in threads.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import printable
from ..maps.track import track_network
from ..outputs import atomic_file

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..maps.model import TopoMap
    from ..planning.routes import Route
    from ..planning.waypoints import Waypoints

__all__ = ["draw_map", "save_map_png"]

TRACK_COLOUR = "#3a3a3a"
ROUTE_COLOUR = "#d62728"

#: A node name this short is written inside its marker; a longer one beside it.
_INSIDE_CHARS = 3


class _Labels:
    """Labels placed without overlap: each asks for its box (in data units, from the axes' scale) and is
    drawn only where no label drawn before it stands — nodes first, then edges — so a large map keeps
    legible names instead of a pile of them; ``left_out`` counts the rest."""

    def __init__(self, ax: Axes, xy: np.ndarray):
        fig = ax.figure
        w_in, h_in = fig.get_size_inches()
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        span = np.maximum(hi - lo, 1e-9)
        # data units per typographic point, assuming the axes take ~85 % of the figure (constrained layout)
        self.per_pt = max(span[0] / (0.85 * w_in * 72.0), span[1] / (0.85 * h_in * 72.0))
        self.boxes: list[tuple[float, float, float, float]] = []
        self.left_out = 0
        self.ax = ax

    def declutter(self) -> None:
        """Drop, in the order placed, each label whose drawn box overlaps one kept before it (the estimate of
        :meth:`place` is a font's average width; the drawing knows the text's own)."""

        fig = self.ax.figure
        canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
        canvas.draw()
        renderer = canvas.get_renderer()
        kept = []
        for t in list(self.ax.texts):
            if not t.get_text():
                continue  # an arrow (an annotation without text) is not a label
            # a text's box holds its font's whole line height: boxes that merely touch do not collide
            box = t.get_window_extent(renderer).padded(-0.25 * t.get_fontsize() * fig.dpi / 72.0)
            if not getattr(t, "_forced", False) and any(box.overlaps(k) for k in kept):
                t.remove()
                self.left_out += 1
            else:
                kept.append(box)

    def place(self, x: float, y: float, text: str, fs: float, force: bool = False, **kw) -> bool:
        lines = text.split("\n")
        half_w = 0.5 * 0.6 * fs * max(len(t) for t in lines) * self.per_pt
        half_h = 0.5 * 1.1 * fs * len(lines) * self.per_pt
        box = (x - half_w, y - half_h, x + half_w, y + half_h)
        if not force and any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3] for b in self.boxes):
            self.left_out += 1
            return False
        self.boxes.append(box)
        t = self.ax.text(x, y, text, fontsize=fs, ha="center", va="center", **kw)
        t._forced = force  # a name inside its node's marker is always shown
        return True


def _figure_for(m: TopoMap) -> tuple[Figure, Axes]:
    xy = np.array([p for e in m.edges for p in e.points] + [n.xy for n in m.nodes])
    span = np.ptp(xy, axis=0) + 1.0
    scale = min(14.0 / span[0], 11.0 / span[1])
    fig = Figure(figsize=(max(6.0, span[0] * scale), max(4.5, span[1] * scale + 0.6)), layout="constrained")
    return fig, fig.add_subplot()


def draw_map(
    m: TopoMap,
    ax: Axes | None = None,
    *,
    weights: bool = True,
    control_points: bool = True,
    route: Route | None = None,
    waypoints: Waypoints | None = None,
    title: str | None = None,
    directions: bool = False,
) -> Figure:
    """Draw ``m`` (optionally a route over it and its waypoints); returns the figure. ``directions``:
    an arrow for each traversal of the route, in the direction driven, green where that is the edge's
    cheaper (or equal) way and orange where it is the dearer — a tour's cost told apart at a glance."""
    if ax is None:
        fig, ax = _figure_for(m)
    else:
        fig = ax.figure
    span = float(np.max(np.ptp(np.array([n.xy for n in m.nodes]), axis=0))) or 1.0
    fs = 7 if len(m.nodes) > 25 else 8
    labels = _Labels(ax, np.array([n.xy for n in m.nodes] + [p for e in m.edges for p in e.points]))
    edge_labels: list[tuple[float, float, str]] = []
    for tr, e in zip(track_network(m), m.edges):
        pts = tr.sample(0.01)
        ax.plot(pts[:, 0], pts[:, 1], color=TRACK_COLOUR, lw=2.2, solid_capstyle="round", zorder=1)
        if control_points and len(e.points) > 2:
            cp = np.array(e.points[1:-1])
            ax.plot(cp[:, 0], cp[:, 1], "D", ms=3.2, mfc="#ffd700", mec="#8a7400", mew=0.5, zorder=3)
        mid = tr.length_m / 2
        x, y = tr.point_at(mid)
        h = tr.heading_at(mid)
        wf, wb = e.forward_weight, e.backward_weight
        if wb is None or (wf is not None and wf < wb):
            arrow_h = h
        elif wf is None or wb < wf:
            arrow_h = h + math.pi
        else:
            arrow_h = None
        if arrow_h is not None and not (directions and route is not None):  # the route's arrows say it then
            d = 0.018 * span
            ax.annotate(
                "",
                xy=(x + d * math.cos(arrow_h), y + d * math.sin(arrow_h)),
                xytext=(x - d * math.cos(arrow_h), y - d * math.sin(arrow_h)),
                arrowprops={"arrowstyle": "-|>", "color": "#1f77b4", "lw": 1.2, "mutation_scale": 9},
                zorder=4,
            )
        if weights:
            wtxt = "/".join("—" if w is None else f"{w:.3g}" for w in (wf, wb))
            label = f"{printable(e.id, 24)}\n{wtxt}"
        else:
            label = printable(e.id, 24)
        off = 0.03 * span
        nx, ny = -math.sin(h), math.cos(h)
        edge_labels.append((x + off * nx, y + off * ny, label))
    if route is not None:
        for re_ in route.edges:
            pts = track_network(m)[re_.id].sample(0.01, reversed=re_.reversed)
            ax.plot(pts[:, 0], pts[:, 1], color=ROUTE_COLOUR, lw=4.5, alpha=0.45, zorder=2)
        if directions:
            _traversal_arrows(ax, m, route, 0.022 * span)
    if waypoints is not None:
        w = waypoints.xy
        ax.plot(w[:, 0], w[:, 1], ":", color=ROUTE_COLOUR, lw=0.8, zorder=6)
        aid = np.array([k == "aid" for k in waypoints.kind])
        ax.plot(w[~aid, 0], w[~aid, 1], "o", ms=2.5, color=ROUTE_COLOUR, zorder=6)
        if aid.any():
            ax.plot(w[aid, 0], w[aid, 1], "s", ms=4.5, mfc="#ff4040", mec="k", mew=0.5, zorder=7, label="aid points")
    _draw_nodes(m, ax, labels, fs)
    for x, y, label in edge_labels:
        labels.place(x, y, label, fs - 1, color="#444", linespacing=0.9, zorder=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3, alpha=0.5)
    if len(ax.texts) > 1:
        labels.declutter()
    text = title or (
        f"{printable(m.name)}: {len(m.nodes)} nodes, {len(m.edges)} edges"
        + ("  (label: edge, forward/backward weight; arrow: preferred direction)" if weights else "")
        + (f"  ({labels.left_out} labels left out where they would overlap)" if labels.left_out else "")
    )
    width_chars = max(40, int(fig.get_size_inches()[0] * 72 / (0.6 * 9)))
    ax.set_title(textwrap.fill(text, width_chars), fontsize=9)
    return fig


def _draw_nodes(m: TopoMap, ax: Axes, labels: _Labels, fs: float) -> None:
    """Every node's marker, and its name inside it (short) or beside it (long), as room allows."""
    big = len(m.nodes) > 60
    ms = 5 if big else 9
    for n in m.nodes:
        ax.plot(n.x, n.y, "o", ms=ms, mfc="#4a90d9", mec="#1b3f66", mew=0.8, zorder=8)
    for n in m.nodes:
        name = printable(n.name, 24)
        if len(name) <= _INSIDE_CHARS and not big:
            labels.place(n.x, n.y, name, fs - 1.5, force=True, color="white", weight="bold", zorder=9)
        else:
            dy = (ms * 0.5 + fs) * labels.per_pt
            labels.place(n.x, n.y + dy, name, fs - 1.5, color="#1b3f66", zorder=9)


def _traversal_arrows(ax: Axes, m: TopoMap, route: Route, half_m: float) -> None:
    """An arrow of half length ``half_m`` [m] per traversal of ``route``, the n-th of an edge at
    (n + 1) / (k + 1) of its length for k traversals (so both ways of a dead end show)."""
    net = track_network(m)
    count: dict[str, int] = {}
    for re_ in route.edges:
        count[re_.id] = count.get(re_.id, 0) + 1
    seen: dict[str, int] = {}
    for re_ in route.edges:
        e, tr = m.edge(re_.id), net[re_.id]
        seen[re_.id] = n = seen.get(re_.id, 0) + 1
        s_m = tr.length_m * n / (count[re_.id] + 1)
        x, y = tr.point_at(s_m)
        h = tr.heading_at(s_m) + (math.pi if re_.reversed else 0.0)
        here, other = (e.backward_weight, e.forward_weight) if re_.reversed else (e.forward_weight, e.backward_weight)
        colour = "#2ca02c" if other is None or here <= other else "#ff7f0e"
        ax.annotate(
            "",
            xy=(x + half_m * math.cos(h), y + half_m * math.sin(h)),
            xytext=(x - half_m * math.cos(h), y - half_m * math.sin(h)),
            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.6, "mutation_scale": 11},
            zorder=6,
        )


def save_map_png(fig: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Write a figure to ``path`` as PNG (``.png`` added to a name without a suffix); returns the path written."""
    path = Path(path)
    if not path.suffix:
        path = path.with_suffix(".png")

    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path
