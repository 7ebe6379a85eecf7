"""A World: eight robots driving one trajectory, advanced 100 ms at a time; an obstacle put in the way of the
robots that have gone furthest, as a traffic control or a live view would.

    .venv/bin/python examples/04_world_in_windows.py
"""

import topotrack as tt

m = tt.load_map("straight")
route = tt.plan_route(m, m.nodes[0].name, m.nodes[-1].name)
path = tt.TrackPath.from_route(m, route)
plan = tt.plan_trajectory(tt.route_waypoints(m, route, precision="high"), start_heading=tt.start_heading(m, route))

world = tt.World(plan, path, seeds=range(8), faults="light")
placed = False
while not world.done:
    world.advance(world.t_s + 0.1)
    s = world.state
    if not placed and (s["progress_m"] > 2.0).any():
        ahead = int(s["progress_m"].argmax())
        world.set_obstacles([s["progress_m"][ahead] + 0.5], robots=ahead)
        placed = True
        print(f"t = {world.t_s:.1f} s: an obstacle 0.5 m ahead of robot {ahead}")
res = world.result()
for k in range(8):
    print(f"robot {k}: {res.outcome[k]}, {res.stop_progress_m[k]:.2f} m of {path.length_m:.2f} m")
