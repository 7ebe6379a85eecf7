"""Drawings and animations of missions: the driven path over the map coloured by its lateral error, the error
along the distance driven with the events, and the robot to scale in an animation that shows nothing of the
future.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from PIL import Image

from ..errors import printable
from ..maps.track import track_network
from ..outputs import atomic_file
from ..robot import load_profile
from ..simulation.params import STATES
from .maps import _figure_for, draw_map

if TYPE_CHECKING:
    from ..maps.model import TopoMap
    from ..missions import MissionResult
    from ..robot import RobotProfile

__all__ = ["draw_mission", "animate_mission"]

#: the animation's words for each of ``simulation.params.STATES``
_WORDS = {"free": "path free", "obstructed": "path obstructed", "lost": "robot lost", "stalled": "stalled"}
#: the thesis' "left the track" [m] (section 4.6), drawn on the error panel
_EDGE_M = 0.01
_CMAP = "YlOrRd"  # light where the error is small: the driven path shows over the dark track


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
    cols = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in out.items()}
    steps = np.hypot(np.diff(cols["x_m"]), np.diff(cols["y_m"]))
    cols["s_m"] = np.concatenate([[0.0], np.cumsum(steps)]) if len(steps) else np.zeros(len(cols["t_s"]))
    return cols


def _title(m: TopoMap, result: MissionResult) -> str:
    d = result.to_dict()
    return (
        f"{printable(m.name)}: {'→'.join(printable(n, 24) for n in d['route'][:1] + d['route'][-1:])} "
        f"{d['outcome']}{' (reached)' if d['reached'] else ''}, max error {d['max_error_m'] * 1000:.1f} mm, "
        f"{d['time_s']:.1f} s, {d['replans']} re-plan(s)"
    )


def _obstacles(m: TopoMap, ax, obstacles: dict[str, list[float]] | None) -> None:
    for eid, fracs in (obstacles or {}).items():
        tr = track_network(m)[eid]
        for f in fracs:
            x, y = tr.point_at(f * tr.length_m)
            ax.plot(x, y, "X", ms=11, color="#d62728", mec="k", zorder=9)


def draw_mission(
    m: TopoMap, result: MissionResult, obstacles: dict[str, list[float]] | None = None, title: str | None = None
) -> Figure:
    """The map with the driven path coloured by the lateral error (back-offs dashed), obstacles and events;
    below it, the lateral error along the distance driven, with the line's ±10 mm and the events."""
    map_fig, _ = _figure_for(m)
    w, h = map_fig.get_size_inches()
    fig = Figure(figsize=(w, h + 2.4), layout="constrained")
    ax, ex = fig.subplots(2, 1, height_ratios=[h, 2.2])
    draw_map(m, ax, weights=False, control_points=False, title=title or _title(m, result))
    c = _columns(result)
    err_mm = np.abs(c["lateral_error_m"]) * 1000.0
    top = max(float(err_mm.max()) if len(err_mm) else 0.0, 1.0)  # the run's own range (at least 1 mm)
    if len(c["t_s"]) > 1:
        segs = np.stack(
            [np.column_stack([c["x_m"][:-1], c["y_m"][:-1]]), np.column_stack([c["x_m"][1:], c["y_m"][1:]])], axis=1
        )
        lc = LineCollection(segs, array=err_mm[1:], cmap=_CMAP, norm=None, linewidths=3.0, zorder=7)
        lc.set_clim(0.0, top)
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.6, label="|lateral error| [mm]")
    for leg in result.legs:  # back-offs over the colour, dashed, so the robot's way back shows
        lcol = leg["columns"]
        if leg["kind"] == "back-off" and len(lcol["t_s"]):
            ax.plot(lcol["x_m"], lcol["y_m"], "--", color="k", lw=1.0, zorder=8, label="back-off")
    _obstacles(m, ax, obstacles)
    for ev in result.events:
        if "x_m" in ev:
            ax.annotate(
                ev["event"],
                (ev["x_m"], ev["y_m"]),
                xytext=(8, 8),
                textcoords="offset points",
                fontsize=7,
                color="#d62728",
                zorder=10,
            )
    _error_panel(ex, c, result)
    return fig


def _error_panel(ex, c: dict[str, np.ndarray], result: MissionResult) -> None:
    if not len(c["t_s"]):
        ex.text(0.5, 0.5, "no time series recorded", transform=ex.transAxes, ha="center")
        return
    e = c["lateral_error_m"] * 1000.0
    ex.plot(c["s_m"], e, lw=1.0, color="#1f77b4")
    lim = max(1.2 * float(np.abs(e).max()), 1.0)
    for sign in (1, -1):
        if _EDGE_M * 1000 <= lim:
            ex.axhline(sign * _EDGE_M * 1000, color="#d62728", lw=0.8, ls=":")
    ex.set_ylim(-lim, lim)
    ex.axhline(0.0, color="#999", lw=0.5)
    for ev in result.events:
        if "x_m" in ev:
            k = int(np.argmin(np.hypot(c["x_m"] - ev["x_m"], c["y_m"] - ev["y_m"])))
            ex.axvline(c["s_m"][k], color="#d62728", lw=0.8)
            ex.text(c["s_m"][k], lim * 0.9, f" {ev['event']}", fontsize=7, color="#d62728", va="top")
    ex.set(
        xlabel="distance driven [m]",
        ylabel="lateral error [mm]",
        title="lateral error of the axle" + (" (dotted: the line's ±10 mm)" if _EDGE_M * 1000 <= lim else ""),
    )
    ex.grid(alpha=0.3)


def animate_mission(
    m: TopoMap,
    result: MissionResult,
    path: str | Path,
    *,
    frames: int = 120,
    fps: int = 12,
    obstacles: dict[str, list[float]] | None = None,
    profile: RobotProfile | None = None,
) -> Path:
    """Write a GIF of the robot driving: the map and obstacles, the path driven so far growing, the robot to
    scale (its body, heading and the two line-sensor spots), the time, state and readings. The map is
    drawn once; each frame draws only what moves (the frames are composed from one background)."""

    c = _columns(result)
    if not len(c["t_s"]):
        raise ValueError("the mission has no recorded time series to animate (record_every_s=None?)")
    profile = profile or load_profile()
    fig = draw_map(
        m,
        weights=False,
        control_points=False,
        title=f"{printable(m.name)}: {'→'.join(printable(n, 24) for n in result.route[:1] + result.route[-1:])}",
    )
    fig.set_size_inches(7.5, 5.6)
    ax = fig.axes[0]
    _obstacles(m, ax, obstacles)
    canvas = _agg(fig)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    artists = _robot_artists(ax, profile)
    idx = np.unique(np.linspace(0, len(c["t_s"]) - 1, frames).astype(int))
    images = []
    for i in idx:
        canvas.restore_region(background)
        for a in _place(artists, c, i, profile):
            ax.draw_artist(a)
        canvas.blit(fig.bbox)
        images.append(
            Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba()).convert(
                "P", palette=Image.ADAPTIVE, colors=64
            )
        )
    path = Path(path)

    with atomic_file(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    return path


def _agg(fig: Figure):

    return fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)


def _robot_artists(ax, profile: RobotProfile) -> dict:

    (trail,) = ax.plot([], [], color="#ff7f0e", lw=2.0, zorder=11, animated=True)
    body = Circle((0, 0), profile.require("body").radius_m, fc="#1f77b433", ec="#111", lw=1.2, zorder=12, animated=True)
    ax.add_patch(body)
    (heading,) = ax.plot([], [], color="#111", lw=1.5, zorder=13, animated=True)
    (spots,) = ax.plot([], [], "o", ms=3, color="#d62728", zorder=14, animated=True)
    info = ax.text(
        0.01,
        0.99,
        "",
        transform=ax.transAxes,
        va="top",
        fontsize=8,
        family="monospace",
        zorder=15,
        bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "#999"},
        animated=True,
    )
    return {"trail": trail, "body": body, "heading": heading, "spots": spots, "info": info}


def _place(a: dict, c: dict[str, np.ndarray], i: int, profile: RobotProfile) -> list:
    """The robot's artists at sample ``i``; returns them in drawing order."""
    s = profile.require("line_sensors")
    x, y, th = c["x_m"][i], c["y_m"][i], c["theta_rad"][i]
    ux, uy, nx, ny = math.cos(th), math.sin(th), -math.sin(th), math.cos(th)
    a["trail"].set_data(c["x_m"][: i + 1], c["y_m"][: i + 1])
    a["body"].center = (x, y)
    r = profile.require("body").radius_m
    a["heading"].set_data([x, x + r * ux], [y, y + r * uy])
    fx, fy = x + s.forward_m * ux, y + s.forward_m * uy
    a["spots"].set_data(
        [fx + s.half_spacing_m * nx, fx - s.half_spacing_m * nx],
        [fy + s.half_spacing_m * ny, fy - s.half_spacing_m * ny],
    )
    state = int(c["state"][i])
    led = "RED  " if state else "green"
    a["info"].set_text(
        f"t = {c['t_s'][i]:7.2f} s   {_WORDS[STATES[state]] if 0 <= state < len(STATES) else '?'}   "
        f"LED {led}\nline sensors L {c['reading_left'][i]:5.0f}  R {c['reading_right'][i]:5.0f}\n"
        f"lateral error {c['lateral_error_m'][i] * 1000:+6.1f} mm"
    )
    return [a["trail"], a["body"], a["heading"], a["spots"], a["info"]]
