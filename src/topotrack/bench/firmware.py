"""``topotrack bench``'s firmware figures: the hardware-in-the-loop run against the simulator alone."""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..maps import load_map
from ..missions import MissionOptions
from ..robot import load_profile

# Imported inside the functions that use them: for start-up time, numba and scipy load only when those functions
# run.

__all__ = ["hil_speed"]


def hil_speed(seconds: float = 10.0) -> dict[str, Any]:
    """Wall time per simulated second of piping L → C (light faults) with the firmware on the simulated
    chip, and that ÷ the simulator driving the same plan alone (the baseline, same run); ``None``
    without the AVR toolchain and simavr."""
    keys = ("firmware_hil_s_per_s", "firmware_hil_vs_simulate", "firmware_flash_bytes", "firmware_mean_step_cycles")
    from ..firmware.hil import simavr_available

    if not simavr_available():
        return dict.fromkeys(keys)
    from ..firmware import FIRMWARE_SIM, build, generate
    from ..firmware.hil import run_hil
    from ..missions.legs import leg_seed
    from ..simulation import simulate

    opts = MissionOptions(sim=replace(FIRMWARE_SIM, max_time_s=seconds, record_every_s=None), faults="light")
    with tempfile.TemporaryDirectory() as d:
        fp = generate(load_map("piping"), "L", "C", opts, load_profile(), Path(d))
        info = build(Path(d))
        t0 = time.perf_counter()
        res, chip = run_hil(fp, Path(info["elf"]), 0)
        hil = (time.perf_counter() - t0) / res.time_s
    sim = opts.sim_config()
    t0 = time.perf_counter()
    alone = simulate(
        fp.plan,
        fp.path,
        seeds=[leg_seed(0, 0)],
        k_r=opts.k_r,
        faults=opts.faults,
        config=sim,
        profile=fp.profile,
        start_pose=fp.start_pose,
        delta_s_table=fp.delta_s_table,
    )
    base = (time.perf_counter() - t0) / float(alone.time_s[0])
    return dict(zip(keys, (hil, hil / base, info["flash_bytes"], chip["mean_step_cycles"])))
