"""Drawings and animations of missions: the driven path over the map, events, sensor readings."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from ..errors import printable
from ..maps.track import track_network
from ..simulation.params import STATES
from .maps import draw_map

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..missions import MissionResult

__all__ = ["draw_mission", "animate_mission"]

#: the animation's words for each of ``simulation.params.STATES``
_WORDS = {"free": "path free", "obstructed": "path obstructed", "lost": "robot lost", "stalled": "stalled"}


def _columns(result: MissionResult) -> dict[str, np.ndarray]:
    keys = ("t_s", "x_m", "y_m", "theta_rad", "reading_left", "reading_right", "state", "lateral_error_m")
    out: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    t0 = 0.0
    for leg in result.legs:
        c = leg["columns"]
        if not len(c["t_s"]):
            continue
        for k in keys:
            out[k].append(c[k] + (t0 if k == "t_s" else 0.0))
        t0 += leg["time_s"]
    return {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in out.items()}


def draw_mission(m: TopoMap, result: MissionResult, obstacles: dict[str, list[float]] | None = None,
                 title: str | None = None) -> Figure:
    """The map with the driven path (coloured by leg), obstacles and events."""
    d = result.to_dict()
    fig = draw_map(m, weights=False, control_points=False, title=title or (
        f"{printable(m.name)}: {'→'.join(printable(n, 24) for n in d['route'][:1] + d['route'][-1:])} {d['outcome']}"
        f"{' (reached)' if d['reached'] else ''}, max error {d['max_error_m'] * 1000:.1f} mm, "
        f"{d['time_s']:.1f} s, {d['replans']} re-plan(s)"))
    ax = fig.axes[0]
    for leg in result.legs:
        c = leg["columns"]
        if len(c["t_s"]):
            style = "--" if leg["kind"] == "back-off" else "-"
            ax.plot(c["x_m"], c["y_m"], style, lw=1.4, zorder=7, label=f"{leg['kind']} {'-'.join(leg['route'])}")
    for eid, fracs in (obstacles or {}).items():
        tr = track_network(m)[eid]
        for f in fracs:
            x, y = tr.point_at(f * tr.length_m)
            ax.plot(x, y, "X", ms=11, color="#d62728", mec="k", zorder=9)
    for ev in result.events:
        if "x_m" in ev:
            ax.annotate(ev["event"], (ev["x_m"], ev["y_m"]), xytext=(8, 8), textcoords="offset points", fontsize=7,
                        color="#d62728", zorder=10)
    ax.legend(loc="best", fontsize=6)
    return fig


def animate_mission(m: TopoMap, result: MissionResult, path: str | Path, *, frames: int = 120, fps: int = 12,
                    obstacles: dict[str, list[float]] | None = None) -> Path:
    """Write a GIF of the robot on the map with its sensor readings and behaviour state."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    c = _columns(result)
    if not len(c["t_s"]):
        raise ValueError("the mission has no recorded time series to animate (record_every_s=None?)")
    fig = draw_mission(m, result, obstacles)
    fig.set_size_inches(7.5, 5.6)
    ax = fig.axes[0]
    idx = np.unique(np.linspace(0, len(c["t_s"]) - 1, frames).astype(int))
    (trail,) = ax.plot([], [], color="#ff7f0e", lw=2.0, zorder=11)
    (body,) = ax.plot([], [], color="#111", lw=2.0, zorder=12)
    info = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", fontsize=8, family="monospace",
                   bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "#999"}, zorder=13)
    span = float(np.max(np.ptp(np.array([n.xy for n in m.nodes]), axis=0))) or 1.0
    size = 0.025 * span

    def update(k: int):
        i = idx[k]
        x, y, th = c["x_m"][i], c["y_m"][i], c["theta_rad"][i]
        trail.set_data(c["x_m"][: i + 1], c["y_m"][: i + 1])
        tri = np.array([[1.6, 0.0], [-0.8, 0.8], [-0.8, -0.8], [1.6, 0.0]]) * size
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        pts = tri @ rot.T + (x, y)
        body.set_data(pts[:, 0], pts[:, 1])
        state = int(c["state"][i])
        led = "RED  " if state else "green"
        info.set_text(f"t = {c['t_s'][i]:7.2f} s   {_WORDS[STATES[state]] if 0 <= state < len(STATES) else '?'}   LED {led}\n"
                      f"line sensors L {c['reading_left'][i]:5.0f}  R {c['reading_right'][i]:5.0f}\n"
                      f"lateral error {c['lateral_error_m'][i] * 1000:+6.1f} mm")
        return trail, body, info

    anim = FuncAnimation(fig, update, frames=len(idx), blit=False)
    path = Path(path)
    from ..outputs import atomic_file

    with atomic_file(path) as tmp:
        anim.save(tmp, writer=PillowWriter(fps=fps), dpi=80)
    return path
