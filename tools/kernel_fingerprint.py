"""Hash every output of 24 simulate() configurations, recordings included, to check that a change
to the simulator leaves its results bit for bit as they were.

    .venv/bin/python tools/kernel_fingerprint.py > after.txt
    PYTHONPATH=/path/to/older/checkout/src .venv/bin/python tools/kernel_fingerprint.py > before.txt
    diff before.txt after.txt

Both modes, both schedules, the three offset sources, five fault models (slip, a stuck wheel),
an obstacle; one line per configuration and a total.
"""

import hashlib

import numpy as np

try:
    from topotrack.execution.weights import OPEN_LOOP, SchemaWeights
except ImportError:  # checkouts before the rename of execution/schemas.py
    from topotrack.execution.schemas import OPEN_LOOP, SchemaWeights
from topotrack.maps import load_map
from topotrack.maps.track import TrackPath
from topotrack.planning.routes import plan_route
from topotrack.planning.trajectory import plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.simulation import simulate
from topotrack.simulation.params import FaultModel, SimConfig

try:
    from topotrack.execution.controller import ControllerConfig
except ImportError:  # checkouts before the controller's settings left SimConfig
    ControllerConfig = None


def config(reanchor_at_marks: bool, **sim) -> SimConfig:
    """A SimConfig of either layout: the controller's setting in its ControllerConfig where there is one."""
    if ControllerConfig is None:
        return SimConfig(reanchor_at_marks=reanchor_at_marks, **sim)
    return SimConfig(controller=ControllerConfig(reanchor_at_marks=reanchor_at_marks), **sim)


m = load_map("factory")
route = plan_route(m, "B", "K")
from topotrack.maps import track as T  # noqa: E402 -- after the names older checkouts also have

net = T.track_network(m) if hasattr(T, "track_network") else m.tracks  # older checkouts: TopoMap.tracks
e0 = route.edges[0]
h0 = net[e0.id].heading_at(0.0, reversed=e0.reversed)
path = TrackPath.from_route(m, route)
out = hashlib.sha256()
cases = []
for mode in ("kinematic", "dynamic"):
    for sched in ("time", "odometry"):
        for src in ("sensors", "cdrt-axle", "cdrt-sensor"):
            for corners in ("rotate", "aid-points"):
                cases.append((mode, sched, src, corners))
for mode, sched, src, corners in cases:
    w = route_waypoints(m, route, precision="dense", corners=corners)
    plan = plan_trajectory(w, start_heading=h0)
    cfg = config(
        mode=mode, schedule=sched, offset_source=src, reanchor_at_marks=(sched == "odometry"), record_every_s=0.005
    )
    faults = [
        "none",
        "light",
        "severe",
        FaultModel(noise_amp_m_s=0.002, slip_left=0.05, bias_left_m_s=0.003),
        FaultModel(stuck="left", stuck_after_s=3.0),
    ]
    res = simulate(
        plan,
        path,
        seeds=[1, 2, 3, 4, 5],
        k_r=[10, 5, 1, 15, 10],
        weights=[
            SchemaWeights.free_path(0.8, 0.2),
            SchemaWeights.free_path(0.3, 0.7),
            OPEN_LOOP,
            SchemaWeights.free_path(0.0, 1.0),
            SchemaWeights(),
        ],
        faults=faults,
        config=cfg,
        obstacles_s=[3.0] if src == "sensors" else [],
    )
    h = hashlib.sha256()
    for a in (
        res.max_error_m,
        res.sum_sq_error_m2,
        res.time_s,
        res.distance_m,
        res.final_pose,
        res.estimated_final_pose,
        res.stop_progress_m,
        res.left_at_m,
        res.series,
        res.n_records,
    ):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(str(res.outcome.tolist()).encode())
    print(mode, sched, src, corners, h.hexdigest()[:16], res.outcome.tolist())
    out.update(h.digest())
print("TOTAL", out.hexdigest())
