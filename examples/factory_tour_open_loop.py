"""The factory tour B–C–M–J–K–L–M–G–H–I–M–D–E–F–M–A–B driven open loop (follow-goal only).

Planned at three precisions — nodes only, control points, dense points every 5 cm along the
track — and simulated in kinematic mode without faults and with the thesis' severe faults
(20 seeds). Prints the max lateral error of the axle from the track. Run:

    .venv/bin/python examples/factory_tour_open_loop.py
"""

from __future__ import annotations

import numpy as np

from topotrack.execution.controller import ControllerConfig
from topotrack.execution.weights import OPEN_LOOP
from topotrack.maps import load_map
from topotrack.maps.track import TrackPath, track_network
from topotrack.planning.routes import Route, RouteEdge
from topotrack.planning.trajectory import plan_trajectory
from topotrack.planning.waypoints import route_waypoints
from topotrack.simulation import SimConfig, simulate

TOUR = "B C M J K L M G H I M D E F M A B".split()


def tour_route(m):
    edges = []
    for a, b in zip(TOUR, TOUR[1:]):
        e = next(e for e in m.edges if (e.start, e.end) in ((a, b), (b, a)))
        edges.append(RouteEdge(e.id, e.start != a))
    return Route(m.name, tuple(TOUR), tuple(edges), 0.0)


def main() -> None:
    m = load_map("factory")
    route = tour_route(m)
    path = TrackPath.from_route(m, route)
    e0 = route.edges[0]
    heading = track_network(m)[e0.id].heading_at(0.0, reversed=e0.reversed)
    cfg = SimConfig(mode="kinematic", record_every_s=None, controller=ControllerConfig(stop_on_alert=False))
    print(f"factory tour, {path.length_m:.2f} m of track, open loop, kinematic mode")
    print(f"{'precision':10s} {'waypoints':>9s} {'plan s':>7s} {'max error, no faults':>20s}   severe faults, 20 seeds")
    for precision in ("low", "high", "dense"):
        w = route_waypoints(m, route, precision=precision, spacing_m=0.05)
        plan = plan_trajectory(w, start_heading=heading)
        clean = simulate(plan, path, weights=OPEN_LOOP, config=cfg)
        severe = simulate(plan, path, seeds=range(20), faults="severe", weights=OPEN_LOOP, config=cfg)
        left = severe.left_at_m
        print(
            f"{precision:10s} {len(w):9d} {plan.duration_s:7.1f} {clean.max_error_m[0] * 1000:8.2f} mm   "
            f"left the track: {severe.left_track.mean():.0%}, after {np.nanmedian(left):.2f} m of "
            f"{path.length_m:.1f} (median; {np.nanmin(left):.2f}–{np.nanmax(left):.2f}); "
            f"max error median {np.median(severe.max_error_m):.2f} m"
        )


if __name__ == "__main__":
    main()
