"""The sensor-check firmware: the ASURO reports what its line, odometry and switch sensors read over
its IR link (``data/firmware/sensor_check.c``, built with ``ASURO_IR_SERIAL``), and the reading of
that log (:func:`parse_sensor_log`) that ``topotrack calibrate`` turns into a line calibration."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ProfileError
from ..outputs import atomic_folder
from .hil import Chip, line_millivolts, switch_millivolts
from .project import MANIFEST, project_output, source_dir
from .sources import ODO_HIGH, ODO_LOW

__all__ = [
    "SENSOR_CHECK_SOURCES",
    "LOG_COLUMNS",
    "PERIOD_MS",
    "BAUD",
    "SensorLog",
    "write_sensor_check",
    "parse_sensor_log",
    "simulate_sensor_check",
    "press_samples",
    "line_samples",
    "calibration_session",
]

#: the sensor check's sources, copied from the package data (and a tt_plan.h with the odometry thresholds)
SENSOR_CHECK_SOURCES = ("sensor_check.c", "asuro.c", "asuro.h")
#: the numbers of an ``S`` line, in order
LOG_COLUMNS = ("t_ms", "line_left", "line_right", "odo_left", "odo_right", "ticks_left", "ticks_right", "switches")
#: a line every PERIOD_MS [ms], at BAUD [bit/s] 8N1
PERIOD_MS, BAUD = 250, 2400
_LINE = re.compile(r"^S((?: -?\d+){8})\s*$")
_LIMITS = {
    "line_left": (0, 255),
    "line_right": (0, 255),
    "odo_left": (0, 1023),
    "odo_right": (0, 1023),
    "switches": (0, 63),
}


def _makefile() -> str:
    """The driving firmware's Makefile with the sensor check's sources and the IR link switched on."""
    text = (source_dir() / "Makefile").read_text()
    text = text.replace("SOURCES = main.c asuro.c tt_controller.c tt_plan.c", "SOURCES = sensor_check.c asuro.c")
    text = text.replace("HEADERS = asuro.h tt_controller.h tt_plan.h", "HEADERS = asuro.h tt_plan.h")
    text = text.replace("-Os -std=c99", "-DASURO_IR_SERIAL -Os -std=c99")
    if "sensor_check.c" not in text or "ASURO_IR_SERIAL" not in text:
        raise AssertionError("data/firmware/Makefile changed: update firmware.sensor_check._makefile")
    return "# The sensor check (topotrack firmware --sensor-check).\n" + text


def _readme() -> str:
    return f"""# topotrack sensor check

A firmware that drives nothing: every {PERIOD_MS} ms it sends one line over the ASURO's IR link
({BAUD} baud, 8N1) with what its sensors read —

    S <ms> <line left> <line right> <odometry left> <odometry right> <ticks left> <ticks right> <switches>

the two line readings (0 dark … 255 bright, as the driving firmware reads them), the odometry
phototransistors' raw readings (0 … 1023), the ticks counted since power-on (a wheel turned by hand counts
up, whichever way) and the closed bump switches (bit k is K(k+1)). The status LED is green, yellow while a
switch is held.

## Build and flash

```sh
sudo apt-get install gcc-avr avr-libc binutils-avr
make                      # topotrack.hex
```

Flash `topotrack.hex` over infrared with the ASURO flash tool. (`make flash` writes it through an ISP
programmer with avrdude, which **erases the ASURO's IR boot loader**: see the driving firmware's README.)

## Record a log

Put the IR transceiver in front of the robot and record its serial port at {BAUD} baud, 8N1, into a file,
e.g. `stty -F /dev/ttyUSB0 {BAUD} raw && cat /dev/ttyUSB0 > sensors.log` (or a terminal program's log).
Lines the IR link garbled are skipped when the log is read.

- **Line sensors** (Table 4.1 of the thesis): lay the robot across the line with the line under the middle
  between its sensors, then move it sideways in steps (e.g. −10, −8, …, +10 mm; positive: the robot left of
  the line). At each offset press a bump switch for about a second: each press marks one sample.
- **Odometry**: turn each wheel slowly by hand; the raw readings show your sticker's dark and light levels.

Then `topotrack calibrate sensors.log --offsets -10,-8,-6,-4,-2,0,2,4,6,8,10` fits the line calibration
from the presses (one offset per press, in order) into a robot profile, and reports the odometry levels
against the firmware's thresholds ({ODO_LOW} and {ODO_HIGH}).
"""


def write_sensor_check(out: Path, force: bool = False) -> list[Path]:
    """Write the sensor-check project into ``out``, whole or not at all (refused over files that are not
    ours, unless ``force``). Returns the files written."""
    files = {name: (source_dir() / name).read_bytes() for name in SENSOR_CHECK_SOURCES}
    files["tt_plan.h"] = (
        f"/* the sensor check's settings (topotrack firmware --sensor-check) */\n"
        f"#define TT_ODO_LOW {ODO_LOW}\n#define TT_ODO_HIGH {ODO_HIGH}\n"
    ).encode()
    files["Makefile"] = _makefile().encode()
    files["README.md"] = _readme().encode()
    files[MANIFEST] = (
        json.dumps({"kind": "sensor-check", "period_ms": PERIOD_MS, "baud": BAUD}, indent=2) + "\n"
    ).encode()
    with atomic_folder(project_output(out, force)) as stage:
        for name, data in files.items():
            (stage / name).write_bytes(data)
    return [out / name for name in files]


@dataclass(frozen=True)
class SensorLog:
    """A sensor check's log: ``rows`` (n, 8) in :data:`LOG_COLUMNS` order; ``skipped`` lines not read."""

    rows: np.ndarray
    skipped: int

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, LOG_COLUMNS.index(name)]


def parse_sensor_log(text: str, source: str = "the log") -> SensorLog:
    """The ``S`` lines of a sensor-check log (comments, blank and garbled lines skipped and counted);
    :class:`~topotrack.errors.ProfileError` when there is none, or a value is out of its sensor's range."""
    rows, skipped = [], 0
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        m = _LINE.match(line)
        if not m:
            skipped += 1
            continue
        values = [int(v) for v in m.group(1).split()]
        for name, (lo, hi) in _LIMITS.items():
            v = values[LOG_COLUMNS.index(name)]
            if not lo <= v <= hi:
                raise ProfileError(
                    f"{source}: line {k}: {name} {v} is outside {lo}…{hi}: not a sensor-check log "
                    "line (or garbled by the IR link)"
                )
        rows.append(values)
    if not rows:
        raise ProfileError(f"{source}: no sensor-check lines ('S <ms> …', from topotrack firmware --sensor-check)")
    return SensorLog(np.array(rows, dtype=np.int64), skipped)


def press_samples(log: SensorLog) -> list[np.ndarray]:
    """The rows of each press of a bump switch (a run of lines with a switch closed), in order."""
    pressed = log.column("switches") != 0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], pressed.astype(int), [0]])))
    return [log.rows[a:b] for a, b in zip(edges[::2], edges[1::2])]


def line_samples(log: SensorLog, offsets_mm: list[float], source: str = "the log") -> tuple[list[float], list[float]]:
    """Table 4.1's samples from the presses: ΔS [mm] the press's offset (``offsets_mm``, one per press, in
    order) and ΔM the mean of left − right over the press."""
    presses = press_samples(log)
    if len(presses) != len(offsets_mm):
        raise ProfileError(
            f"{source}: {len(presses)} press(es) of a bump switch in the log, {len(offsets_mm)} "
            "offset(s) given: one offset per press, in order"
        )
    return list(offsets_mm), [float((p[:, 1] - p[:, 2]).mean()) for p in presses]


def calibration_session(delta_m: list[int], second_ms: int = 1000) -> tuple[Callable[[int], list[int]], int]:
    """An owner's calibration session as the chip's inputs: both wheels turned by hand for the first
    second, then the robot at offset k for a second each (line readings 128 ± ΔM/2, so left − right =
    ``delta_m[k]``), switch K3 held for half of it. Returns ``inputs(ms)`` (the five ADC inputs [mV]) and
    the session's length [ms]."""

    def inputs(ms: int) -> list[int]:
        k = ms // second_ms - 1
        odo = 4000 if ms < second_ms and (ms // 20) % 2 else 1000
        on = 0 <= k < len(delta_m)
        left, right = (128 + (delta_m[k] + 1) // 2, 128 - delta_m[k] // 2) if on else (128, 128)
        pressed = on and second_ms // 10 <= ms % second_ms < second_ms // 10 + second_ms // 2
        return [odo, odo, line_millivolts(right), line_millivolts(left), switch_millivolts(4 if pressed else 0)]

    return inputs, second_ms * (len(delta_m) + 2)


def simulate_sensor_check(elf: Path, inputs: Callable[[int], list[int]], ms: int, cache: Path) -> str:
    """Run the built sensor check ``elf`` on the simulated ATmega8 for ``ms`` milliseconds, the five ADC
    inputs [mV] (channels 0…4) of millisecond k being ``inputs(k)``; returns the lines it sent over the UART
    (a line still being sent at the end left out)."""

    chip = Chip(elf, cache, required=frozenset({"asuro_ms"}), uart=True)
    sent = bytearray()
    try:
        for k in range(ms):
            chip.run_ms(inputs(k))
            if k % 100 == 99:
                sent += chip.uart_read()
        sent += chip.uart_read()
    finally:
        chip.close()
    text = sent.decode("ascii", errors="replace")
    return text[: text.rfind("\n") + 1]
