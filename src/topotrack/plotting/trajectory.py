"""Drawing a planned trajectory (and optionally simulated runs) over the map's track."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..errors import printable
from .maps import draw_map

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..planning.routes import Route
    from ..planning.trajectory import TrajectoryPlan
    from ..planning.waypoints import Waypoints

__all__ = ["draw_trajectory"]


def draw_trajectory(
    m: TopoMap,
    route: Route,
    waypoints: Waypoints,
    plan: TrajectoryPlan,
    *,
    runs: list[np.ndarray] | None = None,
    title: str | None = None,
) -> Figure:
    """The map, the route, its waypoints and the planned arcs; ``runs`` adds simulated (n, 2) paths."""
    fig = draw_map(
        m,
        route=route,
        waypoints=waypoints,
        weights=False,
        control_points=False,
        title=title
        or f"{printable(m.name)} {printable(route.start, 24)}→{printable(route.goal, 24)}: "
        f"{len(plan.segments)} segments, "
        f"{plan.length_m:.2f} m, {plan.duration_s:.1f} s",
    )
    ax = fig.axes[0]
    p = plan.sample(0.02)
    ax.plot(p[:, 0], p[:, 1], color="#2ca02c", lw=1.3, zorder=7, label="planned arcs")
    rot = [s for s in plan.segments if s.kind == "rotate"]
    if rot:
        xy = np.array([s.start_pose[:2] for s in rot])
        ax.plot(xy[:, 0], xy[:, 1], "^", ms=7, mfc="none", mec="#9467bd", mew=1.2, zorder=8, label="rotate in place")
    for k, r in enumerate(runs or []):
        ax.plot(r[:, 0], r[:, 1], lw=0.8, alpha=0.8, zorder=7, label="simulated" if k == 0 else None)
    ax.legend(loc="best", fontsize=7)
    return fig
