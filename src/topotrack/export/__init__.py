"""Runs in the formats robotics tools read: MCAP for Foxglove (:mod:`.mcap`), rosbag2 for
``ros2 bag play`` (:mod:`.rosbag`), both from one neutral form (:mod:`.frames`), and the Foxglove
layout shipped with the package (:func:`foxglove_layout`).

The writers' libraries are optional extras (``topotrack[mcap]``, ``topotrack[ros]``); without
them a writer raises :class:`~topotrack.errors.TopotrackError` naming the extra.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from ..maps.model import TopoMap
from ..maps.track import track_network
from ..robot import load_profile
from .frames import MapScene, RunFrames, frames_of_mission, frames_of_simulation, map_scene
from .mcap import _foxglove, write_mcap
from .rosbag import require_rosbags, write_rosbag

__all__ = [
    "mission_frames",
    "write_missions",
    "write_simulation",
    "foxglove_layout",
    "require_mcap",
    "require_ros",
    "RunFrames",
    "MapScene",
    "frames_of_simulation",
    "map_scene",
]


def require_mcap() -> None:
    """Fail early, naming the extra, when the MCAP writer cannot be imported."""

    _foxglove()


def require_ros() -> None:
    """Fail early, naming the extra, when the rosbag2 writer cannot be imported."""

    require_rosbags()


def mission_frames(results: Sequence[Any]) -> list[RunFrames]:
    """One :class:`RunFrames` per mission result; a namespace ``robot_<seed>`` each when there are several."""
    many = len(results) > 1
    return [frames_of_mission(r, f"robot_{r.seed}" if many else "") for r in results]


def write_missions(
    m: TopoMap,
    results: Sequence[Any],
    *,
    mcap: str | Path | None = None,
    rosbag: str | Path | None = None,
    profile: Any = None,
    metadata: Mapping[str, Any] | None = None,
    obstacles: Mapping[str, Sequence[float]] | None = None,
    start_ns: int | None = None,
) -> list[Path]:
    """Write the missions ``results`` on map ``m`` as an MCAP file and/or a rosbag2 directory
    (``profile``: the robot driven, for its outline and the odometry's twist; default the built-in robot;
    ``obstacles``: edge → fractions along it, as the missions take them; ``start_ns``: the files' log time
    of t = 0 [ns since 1970], default now)."""
    scene, runs = map_scene(m), mission_frames(results)
    meta = dict(metadata or {}) | {"map": m.name, "seeds": [r.seed for r in results]}
    out = []
    if mcap is not None:
        net = track_network(m)
        points = [net[e].point_at(f * net[e].length_m) for e, fracs in (obstacles or {}).items() for f in fracs]
        out.append(write_mcap(mcap, scene, runs, meta, profile=profile, obstacles=points, start_ns=start_ns))
    if rosbag is not None:
        out.append(write_rosbag(rosbag, scene, runs, (profile or load_profile()).wheel_base_m, meta, start_ns=start_ns))
    return out


def write_simulation(
    path: str | Path, res: Any, m: TopoMap | None = None, plan: Any = None, metadata: Mapping[str, Any] | None = None
) -> Path:
    """Write a :class:`~topotrack.simulation.SimResult`'s robots into the MCAP file ``path`` (a namespace
    ``robot_<seed>`` each when there are several), over map ``m`` and the ``plan`` they drove if given."""

    scene = map_scene(m) if m is not None else MapScene("", (), ())
    n = len(res)
    runs = [frames_of_simulation(res, k, "", plan) for k in range(n)]
    if n > 1:
        for r in runs:
            r.name = f"robot_{r.seed}"
    return write_mcap(path, scene, runs, dict(metadata or {}) | {"map": scene.name, "seeds": [r.seed for r in runs]})


def foxglove_layout() -> str:
    """The Foxglove layout shipped with the package (JSON text): the 3D panel on ``/map``, ``/plan`` and
    ``/tf``, a plot of the lateral error and the wheel speeds, and the event log."""
    return resources.files("topotrack").joinpath("data/foxglove_layout.json").read_text(encoding="utf-8")
