"""Nanoseconds per robot-step of the simulator (factory B→K, dense points, light faults), kinematic
and dynamic, N = 1 and 400, best of 5 calls: run it alternately on two checkouts to compare them
(the VM's speed drifts over minutes, so alternate several times; one thread is the steadiest).

    NUMBA_NUM_THREADS=1 .venv/bin/python tools/kernel_speed.py
    NUMBA_NUM_THREADS=1 PYTHONPATH=/path/to/older/checkout/src .venv/bin/python tools/kernel_speed.py
"""

import json

from topotrack.execution.controller import ControllerConfig
from topotrack.maps import load_map
from topotrack.maps import track as T
from topotrack.maps.track import TrackPath
from topotrack.planning.routes import plan_route
from topotrack.planning.trajectory import plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.simulation import simulate
from topotrack.simulation.params import SimConfig

m = load_map("factory")
route = plan_route(m, "B", "K")
net = T.track_network(m) if hasattr(T, "track_network") else m.tracks
e0 = route.edges[0]
h0 = net[e0.id].heading_at(0.0, reversed=e0.reversed)
path = TrackPath.from_route(m, route)
# corners by rotation (the missions' default): the run completes in every version compared
plan = plan_trajectory(
    route_waypoints(m, route, precision="dense", corners="rotate", max_turn_deg=5.0), start_heading=h0
)
res = {}
for mode in ("kinematic", "dynamic"):
    cfg = SimConfig(
        mode=mode, schedule="odometry", record_every_s=None, controller=ControllerConfig(reanchor_at_marks=True)
    )
    for n in (1, 400):
        simulate(plan, path, seeds=range(n), faults="light", config=cfg)
        best = 1e9
        for _ in range(5):
            r = simulate(plan, path, seeds=range(n), faults="light", config=cfg)
            steps = (r.time_s / 0.001).sum()
            best = min(best, r.wall_s / steps * 1e9)
        res[f"{mode}_N{n}"] = best
print(json.dumps(res))
