"""The firmware's controller built for the host: the same C sources as on the chip, loaded with ctypes,
stepped with the sensor sequence the simulator recorded, to check that both controllers command
the same wheels (:func:`crosscheck`)."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import FirmwareError
from .project import source_dir
from .sources import plan_header, plan_source
from .tables import SPEED_UNIT_M_S

if TYPE_CHECKING:
    from ..simulation.result import SimResult
    from .tables import FirmwarePlan

__all__ = ["HEAD_FORMAT", "SPEED_UNIT", "host_compiler", "HostController", "Crosscheck", "crosscheck"]

#: the controller state's first fields (tt_controller.h): vc_l, vc_r [1e-7 m/s], ds [2^-20 m], seg, duty_l,
#: duty_r, state, outcome — the same bytes on the chip (packed) and on the host (naturally aligned)
HEAD_FORMAT = "<iiihhhBB"
SPEED_UNIT = SPEED_UNIT_M_S


def host_compiler() -> str | None:
    """The host's C compiler (``cc``, else ``gcc``), or ``None``."""
    return shutil.which("cc") or shutil.which("gcc")


class _Input(ctypes.Structure):
    _fields_ = [
        ("read_left", ctypes.c_uint8),
        ("read_right", ctypes.c_uint8),
        ("switches", ctypes.c_uint8),
        ("tick_left", ctypes.c_int32),
        ("tick_right", ctypes.c_int32),
    ]


class _Head(ctypes.Structure):
    _fields_ = [
        ("vc_l", ctypes.c_int32),
        ("vc_r", ctypes.c_int32),
        ("ds", ctypes.c_int32),
        ("seg", ctypes.c_int16),
        ("duty_l", ctypes.c_int16),
        ("duty_r", ctypes.c_int16),
        ("state", ctypes.c_uint8),
        ("outcome", ctypes.c_uint8),
    ]


class HostController:
    """The firmware's controller for ``fp``, compiled with the host's C compiler into a temporary folder
    (removed by :meth:`close`, or at the end of a ``with`` block)."""

    def __init__(self, fp: FirmwarePlan) -> None:
        cc = host_compiler()
        if cc is None:
            raise FirmwareError("no C compiler (cc) found: the host build of the firmware needs one")
        self._dir = tempfile.TemporaryDirectory(prefix="topotrack-host-")
        d = Path(self._dir.name)
        for name in ("tt_controller.c", "tt_controller.h"):
            shutil.copyfile(source_dir() / name, d / name)
        (d / "tt_plan.h").write_text(plan_header(fp), encoding="utf-8")
        (d / "tt_plan.c").write_text(plan_source(fp), encoding="utf-8")
        lib = d / "libtt.so"
        res = subprocess.run(
            [
                cc,
                "-O2",
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-shared",
                "-fPIC",
                "-o",
                str(lib),
                str(d / "tt_controller.c"),
                str(d / "tt_plan.c"),
            ],
            capture_output=True,
            text=True,
        )
        if res.returncode != 0:
            raise FirmwareError(f"the host build of the firmware failed:\n{res.stderr.strip()[-2000:]}")
        self._lib = ctypes.CDLL(str(lib))
        self._lib.tt_state_size.restype = ctypes.c_uint16
        self._state = ctypes.create_string_buffer(int(self._lib.tt_state_size()))
        self._head = _Head.from_buffer(self._state)
        self._in = _Input()
        self._lib.tt_init(self._state)

    def close(self) -> None:
        self._dir.cleanup()

    def __enter__(self) -> HostController:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def step(self, read_left: int, read_right: int, switches: int, tick_left: int, tick_right: int) -> _Head:
        """One millisecond: the controller's outputs after it (a view that the next step overwrites)."""
        self._in.read_left, self._in.read_right, self._in.switches = read_left, read_right, switches
        self._in.tick_left, self._in.tick_right = tick_left, tick_right
        self._lib.tt_step(self._state, ctypes.byref(self._in))
        return self._head


@dataclass(frozen=True)
class Crosscheck:
    """The host build against the simulator on one recorded run.

    Attributes:
        steps: controller steps compared.
        max_duty_diff: the largest |duty difference| [PWM steps] over both wheels.
        max_command_diff_m_s: the largest |commanded wheel speed difference| [m/s].
        state_mismatches: steps whose robot state (free, obstructed, lost, stalled) differs.
        first_mismatch: the first step whose duty differs by more than one step (-1: none).
    """

    steps: int
    max_duty_diff: int
    max_command_diff_m_s: float
    state_mismatches: int
    first_mismatch: int


def crosscheck(fp: FirmwarePlan, res: SimResult, k: int = 0) -> Crosscheck:
    """Feed robot ``k`` of ``res`` (a simulation of ``fp.plan`` recorded every step, with
    ``fp.delta_s_table``) to the host build, step by step, and compare the wheel commands: the
    duty each step's speed loops set (the simulator records it a step later) and the commanded speeds."""
    cols = res.columns(k)
    n = len(cols["t_s"])
    if n < 2 or abs(float(cols["t_s"][1] - cols["t_s"][0]) - 0.001) > 1e-9:
        raise ValueError("crosscheck needs a run recorded every step (SimConfig.record_every_s = dt_s)")
    inputs = np.column_stack(
        [cols["reading_left"], cols["reading_right"], cols["bump_switches"], cols["ticks_left"], cols["ticks_right"]]
    ).astype(np.int64)
    duty = np.zeros((n, 2), dtype=np.int64)
    vc = np.zeros((n, 2))
    state = np.zeros(n, dtype=np.int64)
    with HostController(fp) as ctl:
        for i in range(n):
            h = ctl.step(*(int(v) for v in inputs[i]))
            duty[i] = h.duty_l, h.duty_r
            vc[i] = h.vc_l * SPEED_UNIT, h.vc_r * SPEED_UNIT
            state[i] = h.state
    ref_duty = np.column_stack([cols["duty_left"], cols["duty_right"]])[1:]
    diff = np.abs(duty[:-1] - ref_duty).max(axis=1) if n > 1 else np.zeros(0)
    bad = np.flatnonzero(diff > 1)
    ref_vc = np.column_stack([cols["v_cmd_left_m_s"], cols["v_cmd_right_m_s"]])
    return Crosscheck(
        steps=n,
        max_duty_diff=int(diff.max(initial=0)),
        max_command_diff_m_s=float(np.abs(vc - ref_vc).max(initial=0.0)),
        state_mismatches=int((state != cols["state"].astype(np.int64)).sum()),
        first_mismatch=int(bad[0]) if len(bad) else -1,
    )
