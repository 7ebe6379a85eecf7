"""Write examples/sensors.log: what the sensor-check firmware sends on the simulated ATmega8 during an
owner's calibration session at Table 4.1's offsets (the README's ASURO quick start calibrates from it).

    .venv/bin/python tools/make_sensor_log.py [--out examples/sensors.log]   (needs avr-gcc and simavr)
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from topotrack.execution.calibration import TABLE_4_1_DM
from topotrack.firmware.project import build
from topotrack.firmware.sensor_check import calibration_session, simulate_sensor_check, write_sensor_check
from topotrack.outputs import atomic_text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).parents[1] / "examples" / "sensors.log")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        project = Path(tmp) / "check"
        write_sensor_check(project)
        info = build(project)
        inputs, ms = calibration_session(np.round(TABLE_4_1_DM).astype(int).tolist())
        text = simulate_sensor_check(Path(info["elf"]), inputs, ms, project / "hil")
    atomic_text(args.out, text)
    print(f"{args.out}: {len(text.splitlines())} lines")


if __name__ == "__main__":
    main()
