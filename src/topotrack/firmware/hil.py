"""Hardware in the loop, simulated: the built firmware on a simulated ATmega8 (libsimavr) driving
topotrack's robot model.

Every millisecond the plant (``simulation.kernel.plant``) turns the robot's pose into the chip's
input voltages — the two line phototransistors on ADC3/ADC2 (reading r as 4r + 2 counts of the
10-bit ADC, which the firmware reads back as r), the odometry phototransistors on ADC1/ADC0 (1 V
on a dark sector, 4 V on a light one: a tick at each change), the bump switches' resistor ladder
on ADC4 — the chip runs 8000 cycles (1 ms at 8 MHz), and the plant reads its motor outputs
(OCR1A/OCR1B and the direction pins PD4/PD5, PB4/PB5; simavr does not model Timer1's PWM
waveform) and drives the motors with them. The chip's millisecond tick is placed
:data:`TICK_PHASE_CYCLES` into each slice; it starts the ADC's round, and the step follows it.
The firmware, not Python, closes the loop: nothing of the controller runs on the host.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import struct
import subprocess
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import FirmwareError
from ..kinematics import wrap_angle
from ..missions.legs import Robot, leg_seed, obstacles_on
from ..missions.options import MissionResult, Progress
from ..missions.runner import after_leg
from ..simulation.engine import result_of
from ..simulation.kernel import layout, plant
from ..simulation.kernel.geometry import G_UX, G_UY
from ..simulation.prepare import obstacle_rows, prepare
from .host import HEAD_FORMAT, SPEED_UNIT, host_compiler
from .project import source_dir
from .tables import DS_UNIT_M

if TYPE_CHECKING:
    from .tables import FirmwarePlan

__all__ = [
    "SIMAVR_HINT",
    "simavr_available",
    "CLOCK_HZ",
    "AVCC_MV",
    "TICK_PHASE_CYCLES",
    "line_millivolts",
    "switch_millivolts",
    "Chip",
    "run_hil",
]

SIMAVR_HINT = "apt-get install simavr libsimavr-dev libelf-dev"
CLOCK_HZ = 8_000_000
AVCC_MV = 5000
#: where in each 1 ms slice the chip's tick falls: just after the plant has set the slice's voltages
#: (the tick starts the ADC's round of conversions, 2080 cycles; the step follows)
TICK_PHASE_CYCLES = 100
_ODO_DARK_MV, _ODO_LIGHT_MV = 1000, 4000
_CPU_DONE, _CPU_CRASHED = 6, 7  # simavr's cpu_Done, cpu_Crashed
_HEAD = struct.Struct(HEAD_FORMAT)


def _adc_mv(counts: int) -> int:
    """The millivolts that simavr's ADC (counts = mV · 1023 / AVCC, truncated) reads as ``counts``."""
    return math.ceil(counts * AVCC_MV / 1023)


def line_millivolts(reading: int) -> int:
    """A line reading 0…255 as the ADC voltage the firmware reads back as it (``LineData``: counts >> 2)."""
    return _adc_mv(4 * reading + 2)


def switch_millivolts(mask: int) -> int:
    """The bump switches' ladder: 1024 m / (m + 63) counts for the closed-switch mask m (``PollSwitch``)."""
    return _adc_mv(round(1024 * mask / (mask + 63)))


def simavr_available() -> bool:
    """Can the simulated chip run here: the AVR toolchain, pkg-config and libsimavr?"""
    tools = ("avr-gcc", "avr-objcopy", "avr-size", "avr-nm", "make", "pkg-config")
    return all(shutil.which(t) for t in tools) and subprocess.run(["pkg-config", "--exists", "simavr"]).returncode == 0


def _shim(cache: Path) -> Path:
    """The harness library (``data/firmware/host/hil.c`` linked with libsimavr), built once into ``cache``."""
    lib = cache / "libtthil.so"
    src = source_dir() / "host" / "hil.c"
    if lib.exists() and lib.stat().st_mtime >= src.stat().st_mtime:
        return lib
    cc = host_compiler()
    pkg = shutil.which("pkg-config")
    if cc is None or pkg is None:
        raise FirmwareError(f"a C compiler and pkg-config are needed for the simulated chip ({SIMAVR_HINT})")
    flags = subprocess.run([pkg, "--cflags", "--libs", "simavr"], capture_output=True, text=True)
    if flags.returncode != 0:
        raise FirmwareError(f"libsimavr not found ({SIMAVR_HINT})")
    cache.mkdir(parents=True, exist_ok=True)
    res = subprocess.run(
        [cc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(src), *flags.stdout.split(), "-lelf"],
        capture_output=True,
        text=True,
    )
    if res.returncode != 0:
        raise FirmwareError(f"the simulated chip's harness did not build ({SIMAVR_HINT}):\n{res.stderr[-1500:]}")
    return lib


#: the globals a driving firmware has (the harness reads them); a sensor check has only the tick's
DRIVING_SYMBOLS = frozenset({"tt_state", "tt_steps", "tt_overruns", "tt_busy_max", "tt_busy_sum", "asuro_ms"})


def _symbols(elf: Path, required: frozenset[str] = DRIVING_SYMBOLS) -> dict[str, int]:
    """Data-space addresses of the firmware's globals (avr-nm; RAM is at 0x800000 in the ELF)."""
    res = subprocess.run(["avr-nm", str(elf)], capture_output=True, text=True)
    if res.returncode != 0:
        raise FirmwareError(f"{elf}: avr-nm failed: {res.stderr.strip()}")
    out = {}
    for line in res.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3:
            out[parts[2]] = int(parts[0], 16) - 0x800000
    missing = required - set(out)
    if missing:
        raise FirmwareError(f"{elf}: not a topotrack firmware (no {', '.join(sorted(missing))})")
    return out


class Chip:
    """The firmware ``elf`` on a simulated ATmega8 at 8 MHz, stepped a millisecond at a time."""

    def __init__(self, elf: Path, cache: Path, required: frozenset[str] = DRIVING_SYMBOLS, uart: bool = False) -> None:
        """``required``: the firmware's globals the harness needs; ``uart``: catch what its UART sends
        from the start (:meth:`uart_read`)."""
        self._lib = ctypes.CDLL(str(_shim(cache)))
        self._lib.hil_open.restype = ctypes.c_void_p
        self._lib.hil_open.argtypes = [ctypes.c_char_p, ctypes.c_uint32, ctypes.c_uint32]
        self._lib.hil_step.argtypes = [
            ctypes.c_void_p,
            ctypes.POINTER(ctypes.c_uint32),
            ctypes.c_uint64,
            ctypes.c_uint16,
            ctypes.c_char_p,
            ctypes.c_uint16,
            ctypes.c_char_p,
        ]
        self._lib.hil_run.argtypes = [ctypes.c_void_p, ctypes.c_uint64]
        self._lib.hil_peek.argtypes = [ctypes.c_void_p, ctypes.c_uint16, ctypes.c_char_p, ctypes.c_uint16]
        self._lib.hil_cycle.restype = ctypes.c_uint64
        self._lib.hil_cycle.argtypes = [ctypes.c_void_p]
        self._lib.hil_close.argtypes = [ctypes.c_void_p]
        self._lib.hil_adc.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32]
        self._lib.hil_uart_capture.argtypes = [ctypes.c_void_p]
        self._lib.hil_uart_read.restype = ctypes.c_uint32
        self._lib.hil_uart_read.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_uint32]
        self.sym = _symbols(elf, required)
        self._h = self._lib.hil_open(str(elf).encode(), CLOCK_HZ, AVCC_MV)
        if not self._h:
            raise FirmwareError(f"{elf}: simavr could not load the firmware")
        if uart:
            self._lib.hil_uart_capture(self._h)
        self._mv = (ctypes.c_uint32 * 5)()
        self._state = ctypes.create_string_buffer(_HEAD.size)
        self._io = ctypes.create_string_buffer(4)
        self._align()

    def peek(self, name: str, size: int) -> bytes:
        buf = ctypes.create_string_buffer(size)
        self._lib.hil_peek(self._h, self.sym[name], buf, size)
        return buf.raw

    def _align(self) -> None:
        """Run the chip to its first tick, then on to TICK_PHASE_CYCLES before the second."""
        for _ in range(2 * CLOCK_HZ // 1000 // 16):
            self._lib.hil_run(self._h, 16)
            if self.peek("asuro_ms", 4) != b"\0\0\0\0":
                self._lib.hil_run(self._h, CLOCK_HZ // 1000 - TICK_PHASE_CYCLES - 16)
                return
        raise FirmwareError("the simulated chip's millisecond tick never came (is Timer2 set up?)")

    def step(self, millivolts: list[int]) -> tuple[tuple, bytes]:
        """One millisecond with the five ADC inputs (channels 0…4); returns the controller's outputs
        (HEAD_FORMAT) and (OCR1A, OCR1B, PORTB, PORTD)."""
        self._mv[:] = millivolts
        cpu = self._lib.hil_step(
            self._h, self._mv, CLOCK_HZ // 1000, self.sym["tt_state"], self._state, _HEAD.size, self._io
        )
        if cpu in (_CPU_DONE, _CPU_CRASHED):
            raise FirmwareError(f"the simulated chip stopped ({'crashed' if cpu == _CPU_CRASHED else 'done'})")
        return _HEAD.unpack(self._state.raw), self._io.raw

    def run_ms(self, millivolts: list[int]) -> None:
        """One millisecond with the five ADC inputs (channels 0…4), nothing read back."""
        for channel, mv in enumerate(millivolts):
            self._lib.hil_adc(self._h, channel, mv)
        self._lib.hil_run(self._h, CLOCK_HZ // 1000)

    def uart_read(self) -> bytes:
        """What the UART sent since the last call (with ``uart=True``)."""
        buf = ctypes.create_string_buffer(1 << 16)
        n = self._lib.hil_uart_read(self._h, buf, len(buf))
        return buf.raw[:n]

    def close(self) -> None:
        if self._h:
            self._lib.hil_close(self._h)
            self._h = None


def _duties(io: bytes) -> tuple[int, int]:
    """The signed PWM duties from OCR1A/OCR1B and the direction pins (forward PD4 / PB4, back PD5 / PB5;
    both or neither: the motor's terminals at one potential, 0 V)."""
    ocr_a, ocr_b, portb, portd = io
    fwd_l, rwd_l, fwd_r, rwd_r = portd >> 4 & 1, portd >> 5 & 1, portb >> 4 & 1, portb >> 5 & 1
    left = ocr_a if fwd_l and not rwd_l else -ocr_a if rwd_l and not fwd_l else 0
    right = ocr_b if fwd_r and not rwd_r else -ocr_b if rwd_r and not fwd_r else 0
    return left, right


def run_hil(
    fp: FirmwarePlan,
    elf: Path,
    seed: int,
    *,
    obstacles: dict[str, list[float]] | None = None,
    record_every_s: float = 0.05,
    cache: Path | None = None,
    progress: Progress | None = None,
) -> tuple[MissionResult, dict[str, Any]]:
    """Drive ``fp``'s mission with the firmware ``elf`` in the loop; the robot's faults and noise are
    ``fp.options``' and seed ``seed``'s (the first leg's stream of ``topotrack run`` with that seed).
    ``progress(leg, fraction)`` is called every 0.2 s of simulated time. Returns the mission (as
    ``topotrack run`` reports it) and the chip's figures (steps, overruns, the longest and mean step
    in cycles, from its inputs read to its outputs written, on the firmware's Timer0 stopwatch)."""
    opts = replace(fp.options, max_replans=0)  # the firmware stops at an obstacle; it does not re-plan
    cfg = replace(opts.sim_config(), record_every_s=record_every_s)
    profile = fp.profile
    pr = prepare(
        fp.plan,
        fp.path,
        seeds=[leg_seed(seed, 0)],
        k_r=opts.k_r,
        weights=[opts.weights],
        faults=[opts.faults],
        config=cfg,
        profile=profile,
        start_pose=fp.start_pose,
        delta_s_table=fp.delta_s_table,
    )
    obs = obstacles_on(fp.path, obstacles or {})
    tables = (obstacle_rows([[s for s, _ in obs]]), pr.ds_table, pr.cov_table)
    st = plant.new_state(pr.rp, pr.streams, tuple(pr.k_init[0]), pr.path)
    n_steps, every = pr.n_steps, int(pr.sp["record_every_steps"][0])
    rec = np.zeros(n_steps // every + 2, dtype=layout.RECORD)
    out = np.zeros(1, dtype=layout.RESULT)
    n_seg = len(fp.plan.segments)
    rotation = [s.kind == "rotate" for s in fp.plan.segments]
    chip = Chip(elf, cache or elf.parent / "hil")
    turns: list[float] = []
    k_rec, last_seg, outcome, stop_s = 0, 0, layout.OUTCOMES.index("timeout"), -1.0
    robot = st[0]  # the plant's state record, by field name (kernel.state.STATE)
    try:
        leg = f"{fp.route.nodes[0]} → {fp.route.nodes[-1]}"
        for step in range(n_steps):
            if progress is not None and step % 200 == 0:
                progress(leg, min(1.0, step * pr.dt_s / max(fp.plan.duration_s, 1e-9)))
            plant.sense(pr.sp, pr.rp, pr.path, pr.plan, tables, st)
            head, io = chip.step(_inputs(robot))
            vc_l, vc_r, ds, seg, duty_l, duty_r, state, done = head
            if seg != last_seg:
                if last_seg < n_seg and rotation[last_seg]:
                    turns.append(_turn_error(pr.path[0], robot))
                last_seg = seg
            alert = done == 2
            finishing = done == 1 and robot["motor_left_rad_s"] == 0.0 and robot["motor_right_rad_s"] == 0.0
            if (step % every == 0 or alert or finishing) and k_rec < rec.shape[0]:
                plant.log(
                    rec,
                    k_rec,
                    st,
                    (vc_l * SPEED_UNIT, vc_r * SPEED_UNIT),
                    ds * DS_UNIT_M,
                    state,
                    (float(duty_l), float(duty_r)),
                )
                k_rec += 1
            if alert:
                outcome, stop_s = state, float(robot["progress_m"])
                break
            if finishing:
                outcome = 0
                break
            left, right = _duties(io)
            plant.move(pr.sp, pr.rp, pr.path, pr.plan, tables, st, float(left), float(right))
        chip_figures = _chip_figures(chip)
    finally:
        chip.close()
    plant.end(out, pr.path, st, outcome, stop_s, len(turns))
    res = result_of(
        out,
        rec[None],
        np.array([k_rec]),
        np.array(turns, dtype=float).reshape(1, -1),
        pr.rp,
        [seed],
        pr.krs,
        profile,
        0.0,
    )
    result = MissionResult(seed=seed)
    robot = Robot(seed, fp.route.nodes[0], fp.start_pose, [fp.route], [], result)
    after_leg(fp.map, robot, (res, 0, fp.plan), fp.route, fp.path, obs, opts, profile, lambda r: (fp.route.goal, None))
    return result, chip_figures


def _inputs(robot) -> list[float]:
    """The chip's ADC inputs [mV] from the plant's state record: the two odometry phototransistors (a
    tick's stripe light or dark), the two line sensors, the switches' resistor ladder."""
    return [
        _ODO_LIGHT_MV if robot["tick_right"] & 1 else _ODO_DARK_MV,
        _ODO_LIGHT_MV if robot["tick_left"] & 1 else _ODO_DARK_MV,
        line_millivolts(int(robot["reading_right"])),
        line_millivolts(int(robot["reading_left"])),
        switch_millivolts(int(robot["bump_switches"])),
    ]


def _turn_error(geo: np.ndarray, robot) -> float:
    """A rotation's end error [rad]: the robot's heading against the track's under its sensors."""
    ks = int(robot["k_sensors"])
    return wrap_angle(robot["theta_rad"] - math.atan2(geo[ks, G_UY], geo[ks, G_UX]))


def _chip_figures(chip: Chip) -> dict[str, int]:
    """The firmware's Timer0 stopwatch: steps, overruns, the longest and mean step in cycles (64 a count)."""
    steps = int.from_bytes(chip.peek("tt_steps", 4), "little")
    return {
        "steps": steps,
        "overruns": int.from_bytes(chip.peek("tt_overruns", 2), "little"),
        "max_step_cycles": 64 * chip.peek("tt_busy_max", 1)[0],
        "mean_step_cycles": round(64 * int.from_bytes(chip.peek("tt_busy_sum", 4), "little") / max(steps, 1)),
    }
