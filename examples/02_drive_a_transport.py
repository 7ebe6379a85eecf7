"""Drive a transport on the simulated ASURO: dynamic motors, light faults, four seeds; and the same with an
obstacle on the way (the robot stops on its bump switches, backs off to the last node and re-plans).

    .venv/bin/python examples/02_drive_a_transport.py
"""

from dataclasses import replace

import topotrack as tt

m = tt.load_map("factory")
base = tt.MissionOptions()
options = tt.MissionOptions(faults="light", sim=replace(base.sim, mode="dynamic", record_every_s=None))
for r in tt.run_transport(m, "B", "K", seeds=range(4), options=options):
    print(f"seed {r.seed}: {r.outcome}, {r.time_s:.1f} s, max lateral error {r.max_error_m * 1000:.1f} mm")

r = tt.run_transport(m, "B", "K", seeds=[0], options=options, obstacles={"T13": [0.5]})[0]
print("an obstacle on T13:", r.outcome, "by", " - ".join(r.route), "events:", [e["event"] for e in r.events])
