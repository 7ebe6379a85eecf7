"""A fleet run drawn over its map: each robot's path, where robots waited, where they touched."""

from __future__ import annotations

from collections import defaultdict
from typing import TYPE_CHECKING

import matplotlib
import numpy as np

from .maps import draw_map

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..fleet.options import FleetResult
    from ..maps.model import TopoMap

__all__ = ["draw_fleet"]


def draw_fleet(m: TopoMap, result: FleetResult, title: str | None = None) -> Figure:
    """The map, every robot's recorded path (one colour each), a disc at each node where robots waited
    (area ∝ the time waited there) and a red cross at each collision."""
    fig = draw_map(m, weights=False, control_points=False, title=title)
    ax = fig.axes[0]
    cmap = matplotlib.colormaps["tab10"]
    for i, tr in enumerate(result.tracks):
        step = max(1, len(tr) // 20000)  # a shift's path drawn from at most 20 000 points per robot
        ax.plot(tr[::step, 1], tr[::step, 2], color=cmap(i % 10), lw=0.6, alpha=0.35, label=f"robot {i}")
    waited: dict[str, float] = defaultdict(float)
    for _, node, _, _, d in result.waits:
        if node is not None:
            waited[node] += d
    if waited:
        xy = np.array([m.node(n).xy for n in waited])
        total = np.array(list(waited.values()))
        ax.scatter(
            xy[:, 0],
            xy[:, 1],
            s=30 + 600 * total / total.max(),
            facecolors="none",
            edgecolors="#7a4fb5",
            lw=1.2,
            zorder=5,
            label=f"waits where robots stood (most: {total.max():.0f} s, all robots, at one node)",
        )
    if result.collisions:
        c = np.array([[k.x_m, k.y_m] for k in result.collisions])
        ax.scatter(
            c[:, 0], c[:, 1], marker="x", color="#d62728", s=40, zorder=6, label=f"{len(result.collisions)} collisions"
        )
    ax.legend(loc="upper right", fontsize=7, framealpha=0.85)
    return fig
