"""A fleet's shift as one MCAP file for Foxglove (``pip install 'topotrack[mcap]'``).

Topics (log times: ``start_ns`` — the wall time it was made by default — plus the shift's simulated time):

- ``/map`` — ``foxglove.SceneUpdate``: the painted track, the nodes, the preferred directions (as a
  mission's file has it);
- ``/robot_<i>/tf`` — ``foxglove.FrameTransform`` map → ``robot_<i>/base_link``: each robot's true
  pose every ``every_s`` (default 0.2 s: a shift of hours stays a file of megabytes);
- ``/robot_<i>/state`` — JSON (schema ``topotrack.FleetState``): what the robot is doing (idle,
  driving, waiting, delayed, failed, bumped), each time it changes;
- ``/reservations`` — ``foxglove.SceneUpdate``: a disc in the robot's colour on every node it holds,
  each time the reservations change;
- ``/robots`` — ``foxglove.SceneUpdate``: every robot's outline (the profile's ``[body]`` disc),
  with its number, at each pose;
- ``/events`` — ``foxglove.Log``: collisions, cycles of waits found and resolved, bumps;
- a metadata record ``topotrack``: the fleet's options and its figures (the ``--json`` object),
  ``start_time`` (ISO 8601, UTC) and ``start_time_ns`` (the log time of simulated t = 0).
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..fleet.options import ROBOT_STATES
from ..maps.model import TopoMap
from ..outputs import atomic_file
from .frames import epoch_metadata, map_scene, yaw_quaternion
from .mcap import _foxglove, _Scene

__all__ = ["write_fleet_mcap", "FLEET_STATE_SCHEMA"]

FLEET_STATE_SCHEMA = {
    "title": "topotrack.FleetState",
    "type": "object",
    "properties": {"state": {"type": "string"}, "robot": {"type": "integer"}},
}

#: robot i's colour (tab10), RGBA 0…1
_COLOURS = [
    (0.12, 0.47, 0.71),
    (1.0, 0.5, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.4, 0.74),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.5, 0.5, 0.5),
    (0.74, 0.74, 0.13),
    (0.09, 0.75, 0.81),
]


def _colour(i: int, alpha: float) -> tuple[float, float, float, float]:
    return (*_COLOURS[i % len(_COLOURS)], alpha)


def _sampled(tr: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, y, θ of a track (t, x, y, θ rows) at times ``t``; θ unwrapped before it is interpolated."""
    th = np.unwrap(tr[:, 3])
    return np.interp(t, tr[:, 0], tr[:, 1]), np.interp(t, tr[:, 0], tr[:, 2]), np.interp(t, tr[:, 0], th)


def write_fleet_mcap(
    path: str | Path,
    m: TopoMap,
    result: Any,
    body_radius_m: float,
    every_s: float = 0.2,
    metadata: Mapping[str, Any] | None = None,
    start_ns: int | None = None,
) -> Path:
    """Write the fleet run ``result`` (:class:`~topotrack.fleet.options.FleetResult`) on map ``m`` into the
    MCAP file ``path`` (replaced, whole or not at all); ``start_ns``: the log time of simulated t = 0 [ns
    since 1970] (default: now)."""

    fg, fm = _foxglove()
    scene, path = map_scene(m), Path(path)
    start = time.time_ns() if start_ns is None else int(start_ns)
    end = result.options.hours * 3600.0
    t = np.arange(0.0, end + every_s / 2, every_s)
    with atomic_file(path) as tmp:
        ctx = fg.Context()
        writer = fg.open_mcap(tmp, allow_overwrite=True, context=ctx)
        try:
            sc, ch = _Scene(fm, start), fg.channels
            ch.SceneUpdateChannel("/map", context=ctx).log(sc.map_update(scene, 0.0, set()), log_time=sc.ns(0.0))
            robots_ch = ch.SceneUpdateChannel("/robots", context=ctx)
            schema = fg.Schema(
                name="topotrack.FleetState", encoding="jsonschema", data=json.dumps(FLEET_STATE_SCHEMA).encode()
            )
            poses = [_sampled(tr, t) for tr in result.tracks]
            for i, (x, y, th) in enumerate(poses):
                tf = ch.FrameTransformChannel(f"/robot_{i}/tf", context=ctx)
                for k, tk in enumerate(t.tolist()):
                    qx, qy, qz, qw = yaw_quaternion(float(th[k]))
                    tf.log(
                        fm.FrameTransform(
                            timestamp=sc.stamp(tk),
                            parent_frame_id="map",
                            child_frame_id=f"robot_{i}/base_link",
                            translation=fm.Vector3(x=float(x[k]), y=float(y[k]), z=0.0),
                            rotation=fm.Quaternion(x=qx, y=qy, z=qz, w=qw),
                        ),
                        log_time=sc.ns(tk),
                    )
                state = fg.Channel(f"/robot_{i}/state", schema=schema, message_encoding="json", context=ctx)
                col = result.states[:, i]
                for k in np.flatnonzero(np.concatenate([[True], col[1:] != col[:-1]])).tolist():
                    tk = k * result.options.window_s
                    state.log({"robot": i, "state": ROBOT_STATES[int(col[k])]}, log_time=sc.ns(tk))
            for k, tk in enumerate(t.tolist()):
                ents = [
                    sc.entity(
                        tk,
                        f"robot_{i}",
                        spheres=[sc.sphere(float(x[k]), float(y[k]), 2 * body_radius_m, _colour(i, 0.9))],
                        texts=[sc.text(float(x[k]), float(y[k]), str(i))],
                    )
                    for i, (x, y, _) in enumerate(poses)
                ]
                robots_ch.log(fm.SceneUpdate(entities=ents), log_time=sc.ns(tk))
            res_ch = ch.SceneUpdateChannel("/reservations", context=ctx)
            xy = {n: (x, y) for n, x, y in scene.nodes}
            for tk, held in result.holds:
                spheres = [sc.sphere(*xy[n], 0.3, _colour(i, 0.35)) for n, i in held.items() if n in xy]
                res_ch.log(
                    fm.SceneUpdate(entities=[sc.entity(tk, "reservations", spheres=spheres)]), log_time=sc.ns(tk)
                )
            events = ch.LogChannel("/events", context=ctx)
            level = {"INFO": fm.LogLevel.Info, "WARNING": fm.LogLevel.Warning, "ERROR": fm.LogLevel.Error}
            for tk, lvl, text in result.events:
                events.log(
                    fm.Log(timestamp=sc.stamp(tk), level=level[lvl], message=text, name="fleet", file="", line=0),
                    log_time=sc.ns(tk),
                )
            meta = dict(metadata or {}) | {"fleet": result.to_dict()} | epoch_metadata(start)
            writer.write_metadata("topotrack", {k: v if isinstance(v, str) else json.dumps(v) for k, v in meta.items()})
        finally:
            writer.close()
    return path
