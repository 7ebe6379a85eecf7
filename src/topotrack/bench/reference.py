"""The plain-Python baseline: the simulator's kernel run by the CPython interpreter.

Run as ``python -m topotrack.bench.reference [--seconds S] [--json]``. As a program it
sets ``NUMBA_DISABLE_JIT=1`` before numba is imported (importing the module does not), so every ``@njit`` function of
:mod:`topotrack.simulation.kernel` is the plain Python function it was written as: the same
model, step for step, without compilation. The benchmark times it against the compiled kernel
on the same closed-loop run, and the test suite checks that both produce the same trajectory.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

from ..maps import load_map
from ..planning.routes import plan_route
from ..planning.trajectory import plan_trajectory

# The simulator is imported inside the functions that use it: numba must not load before
# ``NUMBA_DISABLE_JIT`` is set (the module can be imported without setting it).

__all__ = ["closed_loop_case", "main"]


def closed_loop_case(seconds: float, record_every_s: float | None = 0.001):
    """The benchmark's closed-loop run: one robot, the 5 m straight, light faults, line sensors, Table 4.6."""

    from ..maps.track import TrackPath
    from ..planning.waypoints import route_waypoints
    from ..simulation import SimConfig, simulate

    m = load_map("straight")
    r = plan_route(m, "S", "E")
    path = TrackPath.from_route(m, r)
    plan = plan_trajectory(route_waypoints(m, r, precision="high"), start_heading=math.pi / 2)
    cfg = SimConfig(mode="kinematic", schedule="odometry", record_every_s=record_every_s, max_time_s=seconds)
    return simulate(plan, path, seeds=[7], faults="light", config=cfg)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated time [s]")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    with np.errstate(over="ignore"):  # the random stream wraps uint64 on purpose
        res = closed_loop_case(args.seconds)
    c = res.columns(0)
    out = {
        "steps": int(res.n_samples[0]),
        "wall_s": res.wall_s,
        "steps_per_s": res.n_samples[0] / res.wall_s,
        "x": c["x_m"].tolist(),
        "y": c["y_m"].tolist(),
        "theta": c["theta_rad"].tolist(),
    }
    sys.stdout.write(json.dumps(out) + "\n" if args.json else f"{out['steps_per_s']:.0f} steps/s\n")
    return 0


if __name__ == "__main__":
    # before numba is imported (the simulation modules are imported inside closed_loop_case)
    if "numba" in sys.modules:
        raise SystemExit("run this module as a program before anything imports numba")
    os.environ["NUMBA_DISABLE_JIT"] = "1"
    raise SystemExit(main())
