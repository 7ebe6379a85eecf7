"""A run as a rosbag2 directory that ``ros2 bag play`` replays (``pip install 'topotrack[ros]'``).

MCAP storage with storage-level zstd (file- or message-level compression gives ``.mcap.zstd``,
which Foxglove cannot open). Standard messages only, CDR, ROS 2 Humble definitions
(times: ``start_ns`` — the wall time it was made by default — plus the simulated time; under
``/robot_<seed>/`` when the bag holds several robots):

- ``/tf`` — ``tf2_msgs/msg/TFMessage``: map → base_link, the true pose;
- ``/odom`` — ``nav_msgs/msg/Odometry``: the dead-reckoning estimate, with the wheels' twist;
- ``/plan`` — ``nav_msgs/msg/Path``: the planned arcs, at each plan;
- ``/route_graph`` — ``visualization_msgs/msg/MarkerArray``: the map as Nav2's route server shows
  its graph (a line strip per edge, a sphere and a label per node; obstructed edges red);
- ``/signals/<name>`` — ``std_msgs/msg/Float64`` per signal, ``/signals/state`` ``std_msgs/msg/String``;
- ``/rosout`` — ``rcl_interfaces/msg/Log``: the events.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import TopotrackError
from ..outputs import Output, atomic_folder
from .frames import SIGNALS, MapScene, RunFrames, epoch_metadata, state_name, yaw_quaternion

# Imported inside the functions that use them: the optional extra topotrack[ros] (rosbags) only where used.

__all__ = ["ROSBAG_KIND", "write_rosbag", "require_rosbags"]

#: the marker kind of a rosbag2 folder topotrack wrote
ROSBAG_KIND = "rosbag2"

_LOG_LEVEL = {"INFO": 20, "WARNING": 30, "ERROR": 40}


def require_rosbags():
    try:
        from rosbags import rosbag2, typesys
    except ImportError:
        raise TopotrackError("--rosbag needs the ros extra: pip install 'topotrack[ros]'") from None
    return rosbag2, typesys


class _Msgs:
    """ROS 2 message builders over one typestore."""

    def __init__(self, typesys, start_ns: int = 0):
        self.ts = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
        self.T = self.ts.types
        self.start_ns = start_ns

    def ns(self, t_s: float) -> int:
        """The bag time [ns since 1970] of simulated time ``t_s``."""
        return self.start_ns + int(round(t_s * 1e9))

    def time(self, t_s: float):
        n = self.ns(t_s)
        return self.T["builtin_interfaces/msg/Time"](sec=n // 1_000_000_000, nanosec=n % 1_000_000_000)

    def header(self, t_s: float, frame: str = "map"):
        return self.T["std_msgs/msg/Header"](stamp=self.time(t_s), frame_id=frame)

    def pose(self, x: float, y: float, theta: float):
        qx, qy, qz, qw = yaw_quaternion(theta)
        T = self.T
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
        )

    def cdr(self, msg, msgtype: str) -> bytes:
        return self.ts.serialize_cdr(msg, msgtype)

    def marker(
        self,
        t_s: float,
        ns: str,
        ident: int,
        kind: int,
        points=(),
        xy=(0.0, 0.0),
        scale=0.02,
        rgba=(0.55, 0.55, 0.55, 1.0),
        text: str = "",
    ):
        T = self.T
        return T["visualization_msgs/msg/Marker"](
            header=self.header(t_s),
            ns=ns,
            id=ident,
            type=kind,
            action=0,
            pose=self.pose(xy[0], xy[1], 0.0),
            scale=T["geometry_msgs/msg/Vector3"](x=scale, y=scale, z=scale),
            color=T["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False,
            points=[T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0) for x, y in points],
            colors=[],
            texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](
                header=self.header(t_s), format="", data=np.zeros(0, np.uint8)
            ),
            uv_coordinates=[],
            text=text,
            mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False,
        )

    def graph(self, scene: MapScene, t_s: float, blocked: set[str]):
        M = self.T["visualization_msgs/msg/Marker"]
        ms = [
            self.marker(
                t_s,
                "edges",
                k,
                M.LINE_STRIP,
                points=xy,
                rgba=(0.85, 0.1, 0.1, 1.0) if eid in blocked else (0.55, 0.55, 0.55, 1.0),
            )
            for k, (eid, xy, _) in enumerate(scene.edges)
        ]
        ms += [
            self.marker(t_s, "nodes", k, M.SPHERE, xy=(x, y), scale=0.08, rgba=(0.12, 0.47, 0.71, 1.0))
            for k, (_, x, y) in enumerate(scene.nodes)
        ]
        ms += [
            self.marker(t_s, "names", k, M.TEXT_VIEW_FACING, xy=(x + 0.06, y + 0.06), scale=0.12, text=n)
            for k, (n, x, y) in enumerate(scene.nodes)
        ]
        return self.T["visualization_msgs/msg/MarkerArray"](markers=ms)


def _write_run(w, msgs: _Msgs, scene: MapScene, run: RunFrames, wheel_base_m: float) -> None:
    T = msgs.T

    def topic(name: str) -> str:
        return f"/{run.name}/{name}" if run.name else f"/{name}"

    def conn(name: str, msgtype: str):
        return w.add_connection(topic(name), msgtype, typestore=msgs.ts)

    c_tf, c_odom = conn("tf", "tf2_msgs/msg/TFMessage"), conn("odom", "nav_msgs/msg/Odometry")
    c_plan, c_graph = conn("plan", "nav_msgs/msg/Path"), conn("route_graph", "visualization_msgs/msg/MarkerArray")
    c_log, c_state = conn("rosout", "rcl_interfaces/msg/Log"), conn("signals/state", "std_msgs/msg/String")
    c_sig = {k: conn(f"signals/{k}", "std_msgs/msg/Float64") for k in SIGNALS}
    base = f"{run.name}/base_link" if run.name else "base_link"
    w.write(c_graph, msgs.ns(0.0), msgs.cdr(msgs.graph(scene, 0.0, set()), "visualization_msgs/msg/MarkerArray"))
    blocked: set[str] = set()
    for t, eid in run.blocked:
        blocked.add(eid)
        w.write(c_graph, msgs.ns(t), msgs.cdr(msgs.graph(scene, t, blocked), "visualization_msgs/msg/MarkerArray"))
    for p in run.plans:
        heading = np.arctan2(np.diff(p.path[:, 1], append=p.path[-1, 1]), np.diff(p.path[:, 0], append=p.path[-1, 0]))
        poses = [
            T["geometry_msgs/msg/PoseStamped"](header=msgs.header(p.t_s), pose=msgs.pose(float(x), float(y), float(h)))
            for (x, y), h in zip(p.path, heading)
        ]
        w.write(
            c_plan,
            msgs.ns(p.t_s),
            msgs.cdr(T["nav_msgs/msg/Path"](header=msgs.header(p.t_s), poses=poses), "nav_msgs/msg/Path"),
        )
    c = run.columns
    cov = np.zeros(36)
    for i, t in enumerate(run.t_s.tolist()):
        ns = msgs.ns(t)
        qx, qy, qz, qw = yaw_quaternion(float(c["theta_rad"][i]))
        tf = T["geometry_msgs/msg/TransformStamped"](
            header=msgs.header(t),
            child_frame_id=base,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(c["x_m"][i]), y=float(c["y_m"][i]), z=0.0),
                rotation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
            ),
        )
        w.write(c_tf, ns, msgs.cdr(T["tf2_msgs/msg/TFMessage"](transforms=[tf]), "tf2_msgs/msg/TFMessage"))
        vl, vr = float(c["v_left_m_s"][i]), float(c["v_right_m_s"][i])
        twist = T["geometry_msgs/msg/Twist"](
            linear=T["geometry_msgs/msg/Vector3"](x=(vl + vr) / 2, y=0.0, z=0.0),
            angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=(vr - vl) / wheel_base_m),
        )
        odom = T["nav_msgs/msg/Odometry"](
            header=msgs.header(t),
            child_frame_id=base,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=msgs.pose(float(c["x_est_m"][i]), float(c["y_est_m"][i]), float(c["theta_est_rad"][i])),
                covariance=cov,
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=cov),
        )
        w.write(c_odom, ns, msgs.cdr(odom, "nav_msgs/msg/Odometry"))
        for k, ck in c_sig.items():
            w.write(ck, ns, msgs.cdr(T["std_msgs/msg/Float64"](data=float(c[k][i])), "std_msgs/msg/Float64"))
        s = int(c["state"][i])
        w.write(c_state, ns, msgs.cdr(T["std_msgs/msg/String"](data=state_name(s)), "std_msgs/msg/String"))
    for t, lvl, text in run.events:
        log = T["rcl_interfaces/msg/Log"](
            stamp=msgs.time(t),
            level=_LOG_LEVEL[lvl],
            name=run.name or "topotrack",
            msg=text,
            file="",
            function="",
            line=0,
        )
        w.write(c_log, msgs.ns(t), msgs.cdr(log, "rcl_interfaces/msg/Log"))


def write_rosbag(
    path: str | Path,
    scene: MapScene,
    runs: Sequence[RunFrames],
    wheel_base_m: float,
    metadata: dict[str, Any] | None = None,
    start_ns: int | None = None,
) -> Path:
    """Write ``runs`` into the rosbag2 directory ``path``, whole or not at all (``start_ns``: the bag time
    of simulated t = 0 [ns since 1970], default now; recorded in the custom data). An existing ``path``
    must be empty or a rosbag2 topotrack wrote (it is then replaced); any other folder is refused
    with :class:`~topotrack.errors.OutputError` before anything is written."""
    rosbag2, typesys = require_rosbags()
    path = Path(path)
    start = time.time_ns() if start_ns is None else int(start_ns)
    msgs = _Msgs(typesys, start)
    with atomic_folder(Output("--rosbag", path, kind=ROSBAG_KIND), replace=True, create=False) as stage:
        w = rosbag2.Writer(stage, version=rosbag2.Writer.VERSION_LATEST, storage_plugin=rosbag2.StoragePlugin.MCAP)
        w.set_compression(rosbag2.CompressionMode.STORAGE, rosbag2.CompressionFormat.ZSTD)
        w.open()
        try:
            w.set_custom_data("topotrack", json.dumps(dict(metadata or {}) | epoch_metadata(start)))
            for run in runs:
                _write_run(w, msgs, scene, run, wheel_base_m)
        finally:
            w.close()
    return path
