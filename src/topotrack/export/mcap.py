"""A run as one MCAP file that Foxglove opens with no layout work (``pip install 'topotrack[mcap]'``).

Topics (under ``/robot_<seed>/`` when the file holds several robots; log times and stamps are the run's
start — the wall time it was made, or ``start_ns`` — plus the simulated time):

- ``/map`` — ``foxglove.SceneUpdate``: the painted track as line strips, the nodes with their
  names, an arrow on each edge's preferred direction; re-published when an edge is found
  obstructed, that edge in red;
- ``/plan`` — ``foxglove.SceneUpdate``: the route, its waypoints and the planned arcs, at each plan;
- ``/tf`` — ``foxglove.FrameTransform`` map → base_link: the true pose at every recorded sample;
- ``/robot`` — ``foxglove.SceneUpdate`` in base_link: the robot's outline (its body disc), the bump switches'
  front and the two line-sensor spots, to scale, from its profile;
- ``/obstacles`` — ``foxglove.SceneUpdate``: the obstacles placed on the track (none: an empty update);
- ``/odom`` — ``foxglove.PoseInFrame``: the dead-reckoning estimate;
- ``/signals`` — JSON (schema ``topotrack.Signals``): lateral error, actual and commanded wheel
  speeds, the two line-sensor readings, ΔS, the controller state, the motor duties, progress;
- ``/events`` — ``foxglove.Log``: obstructed, edge blocked, re-planned, lost, reached;
- a metadata record ``topotrack``: map, start, goal, seeds, options, software version, ``start_time``
  (ISO 8601, UTC) and ``start_time_ns`` (the log time of simulated t = 0).
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import TopotrackError
from ..outputs import atomic_file
from ..robot import load_profile
from .frames import SIGNALS, STATES, MapScene, RunFrames, epoch_metadata, state_name, yaw_quaternion

# Imported inside the functions that use them: the optional extra topotrack[mcap] (foxglove) only where used.

__all__ = ["SIGNALS_SCHEMA", "write_mcap"]

#: The ``/signals`` channel's JSON schema (its name is what Foxglove's plot panel shows).
SIGNALS_SCHEMA = {
    "title": "topotrack.Signals",
    "type": "object",
    "properties": {**{k: {"type": "number"} for k in SIGNALS}, "state": {"type": "string", "enum": list(STATES)}},
}

_TRACK, _BLOCKED, _NODE, _ROUTE, _ARC, _WAYPOINT = (
    (0.55, 0.55, 0.55, 1.0),
    (0.85, 0.1, 0.1, 1.0),
    (0.12, 0.47, 0.71, 1.0),
    (1.0, 0.6, 0.0, 0.8),
    (0.17, 0.63, 0.17, 1.0),
    (0.0, 0.0, 0.0, 1.0),
)


def _foxglove():
    try:
        import foxglove
        from foxglove import messages
    except ImportError:
        raise TopotrackError("--mcap needs the mcap extra: pip install 'topotrack[mcap]'") from None
    return foxglove, messages


def _ns(t_s: float) -> int:
    return int(round(t_s * 1e9))


class _Scene:
    """Builds foxglove scene messages (one place for the message classes)."""

    def __init__(self, fm, start_ns: int = 0):
        self.fm, self.start_ns = fm, start_ns

    def ns(self, t_s: float) -> int:
        """The log time [ns since 1970] of simulated time ``t_s``."""
        return self.start_ns + _ns(t_s)

    def stamp(self, t_s: float):
        n = self.ns(t_s)
        return self.fm.Timestamp(sec=n // 1_000_000_000, nsec=n % 1_000_000_000)

    def colour(self, rgba):
        return self.fm.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])

    def pose(self, x: float, y: float, theta: float = 0.0):
        qx, qy, qz, qw = yaw_quaternion(theta)
        return self.fm.Pose(
            position=self.fm.Vector3(x=x, y=y, z=0.0), orientation=self.fm.Quaternion(x=qx, y=qy, z=qz, w=qw)
        )

    def strip(self, xy: np.ndarray, rgba, thickness: float = 0.02):
        fm = self.fm
        return fm.LinePrimitive(
            type=fm.LinePrimitiveLineType.LineStrip,
            pose=self.pose(0.0, 0.0),
            thickness=thickness,
            scale_invariant=False,
            color=self.colour(rgba),
            points=[fm.Point3(x=float(x), y=float(y), z=0.0) for x, y in xy],
        )

    def sphere(self, x: float, y: float, d: float, rgba):
        return self.fm.SpherePrimitive(
            pose=self.pose(x, y), size=self.fm.Vector3(x=d, y=d, z=d), color=self.colour(rgba)
        )

    def text(self, x: float, y: float, text: str):
        return self.fm.TextPrimitive(
            pose=self.pose(x + 0.06, y + 0.06),
            billboard=True,
            font_size=14.0,
            scale_invariant=True,
            color=self.colour(_NODE),
            text=text,
        )

    def arrow(self, xy: np.ndarray, direction: int):
        k = len(xy) // 2
        a, b = (xy[k - 1], xy[k]) if len(xy) > 2 else (xy[0], xy[-1])
        if direction < 0:
            a, b = b, a
        theta = float(np.arctan2(b[1] - a[1], b[0] - a[0]))
        return self.fm.ArrowPrimitive(
            pose=self.pose(float(a[0]), float(a[1]), theta),
            shaft_length=0.15,
            shaft_diameter=0.02,
            head_length=0.08,
            head_diameter=0.06,
            color=self.colour(_TRACK),
        )

    def entity(self, t_s: float, ident: str, frame: str = "map", **prims):
        return self.fm.SceneEntity(timestamp=self.stamp(t_s), frame_id=frame, id=ident, **prims)

    def map_update(self, scene: MapScene, t_s: float, blocked: set[str]):
        ents = [
            self.entity(
                t_s,
                f"edge:{eid}",
                lines=[self.strip(xy, _BLOCKED if eid in blocked else _TRACK)],
                arrows=[self.arrow(xy, d)] if d else [],
            )
            for eid, xy, d in scene.edges
        ]
        ents.append(
            self.entity(
                t_s,
                "nodes",
                spheres=[self.sphere(x, y, 0.08, _NODE) for _, x, y in scene.nodes],
                texts=[self.text(x, y, n) for n, x, y in scene.nodes],
            )
        )
        return self.fm.SceneUpdate(entities=ents)

    def robot_update(self, frame: str, profile) -> Any:
        """The robot in its own frame, to scale: its body disc, the bump switches' front, the two sensor spots."""
        body, bump, sensors = profile.require("body"), profile.require("bumpers"), profile.require("line_sensors")
        a = np.linspace(0.0, 2 * np.pi, 65)
        ring = np.column_stack([body.radius_m * np.cos(a), body.radius_m * np.sin(a)])
        front = np.array([[bump.lead_m, -bump.width_m / 2], [bump.lead_m, bump.width_m / 2]])
        spots = [
            self.sphere(sensors.forward_m, side * sensors.half_spacing_m, 2 * sensors.spot_sigma_m, _BLOCKED)
            for side in (1, -1)
        ]
        return self.fm.SceneUpdate(
            entities=[
                self.entity(
                    0.0,
                    "robot",
                    frame=frame,
                    lines=[self.strip(ring, _NODE, 0.004), self.strip(front, _TRACK, 0.006)],
                    spheres=spots,
                )
            ]
        )

    def obstacles_update(self, obstacles: Sequence[tuple[float, float]], size_m: float) -> Any:
        ents = [
            self.entity(
                0.0,
                f"obstacle:{k}",
                cubes=[
                    self.fm.CubePrimitive(
                        pose=self.pose(x, y),
                        size=self.fm.Vector3(x=size_m, y=size_m, z=size_m),
                        color=self.colour(_BLOCKED),
                    )
                ],
            )
            for k, (x, y) in enumerate(obstacles)
        ]
        return self.fm.SceneUpdate(entities=ents)

    def plan_update(self, scene: MapScene, p, t_s: float):
        node_xy = {n: (x, y) for n, x, y in scene.nodes}
        route = np.array([node_xy[n] for n in p.route if n in node_xy]).reshape(-1, 2)
        lines = [self.strip(p.path, _ARC, 0.01)] + ([self.strip(route, _ROUTE, 0.05)] if len(route) > 1 else [])
        return self.fm.SceneUpdate(
            entities=[
                self.entity(
                    t_s,
                    "plan",
                    lines=lines,
                    spheres=[self.sphere(float(x), float(y), 0.03, _WAYPOINT) for x, y in p.waypoints],
                )
            ]
        )


def _topic(run: RunFrames, name: str) -> str:
    return f"/{run.name}/{name}" if run.name else f"/{name}"


def _write_run(fg, fm, ctx, scene: MapScene, run: RunFrames, sc: _Scene, extras: dict[str, Any]) -> None:
    ch = fg.channels
    tf = ch.FrameTransformChannel(_topic(run, "tf"), context=ctx)
    odom = ch.PoseInFrameChannel(_topic(run, "odom"), context=ctx)
    mp = ch.SceneUpdateChannel(_topic(run, "map"), context=ctx)
    plan = ch.SceneUpdateChannel(_topic(run, "plan"), context=ctx)
    events = ch.LogChannel(_topic(run, "events"), context=ctx)
    schema = fg.Schema(name="topotrack.Signals", encoding="jsonschema", data=json.dumps(SIGNALS_SCHEMA).encode())
    signals = fg.Channel(_topic(run, "signals"), schema=schema, message_encoding="json", context=ctx)
    base = f"{run.name}/base_link" if run.name else "base_link"
    mp.log(sc.map_update(scene, 0.0, set()), log_time=sc.ns(0.0))
    ch.SceneUpdateChannel(_topic(run, "robot"), context=ctx).log(
        sc.robot_update(base, extras["profile"]), log_time=sc.ns(0.0)
    )
    ch.SceneUpdateChannel(_topic(run, "obstacles"), context=ctx).log(
        sc.obstacles_update(extras["obstacles"], 2 * extras["obstacle_radius_m"]), log_time=sc.ns(0.0)
    )
    blocked: set[str] = set()
    for t, eid in run.blocked:
        blocked.add(eid)
        mp.log(sc.map_update(scene, t, blocked), log_time=sc.ns(t))
    for p in run.plans:
        plan.log(sc.plan_update(scene, p, p.t_s), log_time=sc.ns(p.t_s))
    c = run.columns
    cols = {k: c[k].tolist() for k in SIGNALS}
    state = c["state"].astype(int).tolist()
    x, y, th = c["x_m"].tolist(), c["y_m"].tolist(), c["theta_rad"].tolist()
    xe, ye, the = c["x_est_m"].tolist(), c["y_est_m"].tolist(), c["theta_est_rad"].tolist()
    for i, t in enumerate(run.t_s.tolist()):
        ns, stamp = sc.ns(t), sc.stamp(t)
        qx, qy, qz, qw = yaw_quaternion(th[i])
        tf.log(
            fm.FrameTransform(
                timestamp=stamp,
                parent_frame_id="map",
                child_frame_id=base,
                translation=fm.Vector3(x=x[i], y=y[i], z=0.0),
                rotation=fm.Quaternion(x=qx, y=qy, z=qz, w=qw),
            ),
            log_time=ns,
        )
        odom.log(fm.PoseInFrame(timestamp=stamp, frame_id="map", pose=sc.pose(xe[i], ye[i], the[i])), log_time=ns)
        row = {k: v[i] for k, v in cols.items()}
        row["state"] = state_name(state[i])
        signals.log(row, log_time=ns)
    level = {"INFO": fm.LogLevel.Info, "WARNING": fm.LogLevel.Warning, "ERROR": fm.LogLevel.Error}
    for t, lvl, text in run.events:
        events.log(
            fm.Log(
                timestamp=sc.stamp(t), level=level[lvl], message=text, name=run.name or "topotrack", file="", line=0
            ),
            log_time=sc.ns(t),
        )


def write_mcap(
    path: str | Path,
    scene: MapScene,
    runs: Sequence[RunFrames],
    metadata: Mapping[str, Any],
    *,
    profile: Any = None,
    obstacles: Sequence[tuple[float, float]] = (),
    obstacle_radius_m: float = 0.02,
    start_ns: int | None = None,
) -> Path:
    """Write ``runs`` (one robot each) over the map ``scene`` into the MCAP file ``path`` (replaced,
    whole or not at all: a failure leaves an old file as it was).

    ``profile``: the robot drawn on ``/robot`` (default the built-in one); ``obstacles``: (x, y) [m] of each
    obstacle, ``obstacle_radius_m`` half its size; ``start_ns``: the log time of simulated t = 0 [ns since
    1970] (default: now). ``metadata`` values are written as strings (JSON for anything but a string).
    """

    fg, fm = _foxglove()
    path = Path(path)
    start = time.time_ns() if start_ns is None else int(start_ns)
    extras = {
        "profile": profile or load_profile(),
        "obstacles": list(obstacles),
        "obstacle_radius_m": obstacle_radius_m,
    }
    meta = dict(metadata) | epoch_metadata(start)
    with atomic_file(path) as tmp:
        ctx = fg.Context()  # a file of its own: the default context would send every message to every open file
        writer = fg.open_mcap(tmp, allow_overwrite=True, context=ctx)
        try:
            sc = _Scene(fm, start)
            for run in runs:
                _write_run(fg, fm, ctx, scene, run, sc, extras)
            writer.write_metadata("topotrack", {k: v if isinstance(v, str) else json.dumps(v) for k, v in meta.items()})
        finally:
            writer.close()
    return path
