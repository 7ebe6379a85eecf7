"""Plan routes on the thesis' factory: Dijkstra over the directed weights, a route through stops, a blocked edge.

.venv/bin/python examples/01_plan_a_route.py
"""

import topotrack as tt

m = tt.load_map("factory")
route = tt.plan_route(m, "B", "K")
print("B -> K:", " - ".join(route.nodes), f"cost {route.cost:.3f}")

# the thesis' preferred directions make the way back dearer
back = tt.plan_route(m, "K", "B")
print("K -> B:", " - ".join(back.nodes), f"cost {back.cost:.3f}")

# through two stops, in the order of least total cost
via, order = tt.plan_via(m, "B", "B", ["H", "E"])
print("B -> {H, E} -> B:", " - ".join(via.nodes), f"cost {via.cost:.3f}", "stops in the order", order.via)

# with an edge blocked
detour = tt.plan_route(m, "B", "K", blocked=["T13"])
print("B -> K without T13:", " - ".join(detour.nodes), f"cost {detour.cost:.3f}")
