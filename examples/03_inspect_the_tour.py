"""The thesis' factory tour (Fig. 4.12d) driven as an inspection on dense points, at each fault level.

.venv/bin/python examples/03_inspect_the_tour.py
"""

import topotrack as tt

m = tt.load_map("factory")
tour = "B C M J K L M G H I M D E F M A B".split()
route = tt.tour_route(m, tour)
print(f"{len(route.edges)} edges, cost {route.cost:.2f}")
for faults in ("none", "light", "severe"):
    runs = tt.run_inspection(m, tour, seeds=range(3), options=tt.MissionOptions(faults=faults))
    worst = max(r.max_error_m for r in runs)
    print(
        f"{faults:>6} faults: {[r.outcome for r in runs]}, worst max error {worst * 1000:.1f} mm, "
        f"{runs[0].time_s:.0f} s"
    )
