"""Every transport of SPEC.md §9.4 and the factory tour, 20 seeds each: do they stay on the track?

Max lateral error < 0.01 m and goal reached, with the mission defaults (dense waypoints, aid
points at kinks, odometry schedule, Table 4.6 weights, K_R = 10, line sensors). Run:

    .venv/bin/python examples/missions_on_track.py [--mode dynamic|kinematic] [--faults light|none|severe]
        [--corners rotate|aid-points] [--rotation-speed 0.05] [--seeds 20] [--first-seed 0] [--reanchor]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from topotrack.maps import load_map
from topotrack.missions import MISSION_SIM, MissionOptions, run_inspection, run_transport
from topotrack.simulation import fault_model

TRANSPORTS = [
    ("office", "M'", "B"),
    ("office", "J", "A5"),
    ("piping", "L", "C"),
    ("piping", "I", "T"),
    ("factory", "B", "K"),
    ("factory", "B", "H"),
    ("factory", "B", "E"),
]
TOUR = "B C M J K L M G H I M D E F M A B".split()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mode", default="dynamic")
    ap.add_argument("--faults", default="light")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0, help="seeds first-seed … first-seed + seeds − 1")
    ap.add_argument("--corners", default="rotate")
    ap.add_argument("--rotation-speed", type=float, default=0.05)
    ap.add_argument("--reanchor", action="store_true", help="localise at node marks")
    ap.add_argument("--open-rotations", action="store_true", help="rotations open loop on the encoders (thesis)")
    ap.add_argument("--fault-scale", type=float, default=1.0, help="the faults this many times as large")
    args = ap.parse_args()
    opts = MissionOptions(
        sim=replace(MISSION_SIM, mode=args.mode, record_every_s=None).with_controller(
            reanchor_at_marks=args.reanchor, close_rotations=not args.open_rotations
        ),
        faults=fault_model(args.faults).scaled(args.fault_scale),
        corners=args.corners,
        rotation_speed_m_s=args.rotation_speed,
    )
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(
        f"mode={args.mode} faults={args.faults} ×{args.fault_scale:g} corners={args.corners} "
        f"rotation speed {args.rotation_speed} m/s "
        f"seeds={args.seeds}"
    )
    t0 = time.perf_counter()
    for name, a, b in TRANSPORTS + [("factory", "tour", None)]:
        m = load_map(name)
        res = (
            run_inspection(m, TOUR, seeds=seeds, options=opts)
            if b is None
            else run_transport(m, a, b, seeds=seeds, options=opts)
        )
        err = np.array([r.max_error_m for r in res]) * 1000
        ok = np.array([r.reached and r.max_error_m < 0.01 for r in res])
        outcomes = sorted({r.outcome for r in res})
        label = f"{name} {a}→{b}" if b else f"{name} tour"
        print(
            f"{label:18s} on track and reached: {ok.sum():2d}/{len(res)}  max error median {np.median(err):6.1f} mm"
            f" (max {err.max():6.1f})  outcomes {','.join(outcomes)}"
        )
    print(f"wall {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
